#include "model/params.h"

namespace ejectid::model {

const std::array<ParamInfo, kNumParams>& ParamInfos() {
  static const std::array<ParamInfo, kNumParams> kInfos = {{
#define EJECTID_INFO(id, name, unit, lo, hi, what) {name, unit, lo, hi, what},
      EJECTID_MODEL_PARAMS(EJECTID_INFO)
#undef EJECTID_INFO
  }};
  return kInfos;
}

Param ParamFromName(std::string_view name) {
  const auto& infos = ParamInfos();
  for (int i = 0; i < kNumParams; ++i)
    if (infos[i].name == name) return static_cast<Param>(i);
  return kNumParams;
}

}  // namespace ejectid::model

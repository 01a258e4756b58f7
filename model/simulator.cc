#include "model/simulator_impl.h"

namespace ejectid::model {

ParamVector<double> NominalParams(const SeatDefinition& def, double wind_mps) {
  ParamVector<double> p = def.values;
  p[kWind] = wind_mps;
  return p;
}

template SimResult<double> Simulate<double>(const SeatDefinition&, const ParamVector<double>&, const Flight&,
                                            const std::vector<ExtraLoad<double>>&, const std::vector<double>&,
                                            const SimOptions&);

}  // namespace ejectid::model

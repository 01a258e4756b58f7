// The simulator instantiated for the fit's Jets (model/ instantiates double).
#include "identify/jet.h"
#include "model/simulator_impl.h"

namespace ejectid::model {
#define EJECTID_INSTANTIATE_SIMULATE(J)                                                          \
  template SimResult<J> Simulate<J>(const SeatDefinition&, const ParamVector<J>&, const Flight&, \
                                    const std::vector<ExtraLoad<J>>&, const std::vector<J>&,     \
                                    const SimOptions&);
EJECTID_INSTANTIATE_SIMULATE(identify::FitJet4)
EJECTID_INSTANTIATE_SIMULATE(identify::FitJet6)
EJECTID_INSTANTIATE_SIMULATE(identify::FitJet)
#undef EJECTID_INSTANTIATE_SIMULATE
}  // namespace ejectid::model

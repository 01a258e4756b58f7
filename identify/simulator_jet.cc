// The simulator instantiated for the fit's Jet (model/ instantiates double).
#include "identify/jet.h"
#include "model/simulator_impl.h"

namespace ejectid::model {
template SimResult<identify::FitJet> Simulate<identify::FitJet>(
    const SeatDefinition&, const ParamVector<identify::FitJet>&, const Flight&,
    const std::vector<ExtraLoad<identify::FitJet>>&, const std::vector<identify::FitJet>&, const SimOptions&);
}  // namespace ejectid::model

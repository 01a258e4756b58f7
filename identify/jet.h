#pragma once
// The fit's Jets: at most 8 directions per simulation pass. A fit's
// Jacobian takes one pass per 8 free directions, its columns shared evenly
// between the passes, and each pass runs on the narrowest Jet that holds
// its share (a 12-parameter fit: two passes of 6, not 8 and 4, since a
// Jet's cost grows with its width, not with the directions it carries).
// The passes run side by side on the machine's cores (FillJacobian in
// fit.cc): a 12-parameter fit is two passes on two cores.

#include <cstddef>

#include "ceres/jet.h"

namespace ejectid::identify {
inline constexpr std::size_t kJetWidth = 8;  // the widest pass
template <int N>
using FitJetOf = ceres::Jet<double, N>;
using FitJet = FitJetOf<kJetWidth>;
// The narrower passes' Jets (identify/simulator_jet.cc instantiates all three).
using FitJet4 = FitJetOf<4>;
using FitJet6 = FitJetOf<6>;

// How many Jet passes run at once: the cores this process may use, at most
// 4; EJECTID_THREADS (1-64) overrides it (1: one pass after another).
int JacobianThreads();
// Sets it for the rest of the process (benchmarks compare 1 and 2); 0: back
// to the default above.
void SetJacobianThreads(int n);
}  // namespace ejectid::identify

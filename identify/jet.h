#pragma once
// The fit's Jet: 8 directions per simulation pass. A fit's Jacobian takes
// one pass per 8 free directions, and the passes run side by side on the
// machine's cores (EvaluateOne in fit.cc): a 12-parameter fit is two
// passes of 8 on two cores, against one pass of 16 on one.

#include <cstddef>

#include "ceres/jet.h"

namespace ejectid::identify {
inline constexpr std::size_t kJetWidth = 8;
using FitJet = ceres::Jet<double, kJetWidth>;

// How many Jet passes run at once: the cores this process may use, at most
// 4; EJECTID_THREADS (1-64) overrides it (1: one pass after another).
int JacobianThreads();
// Sets it for the rest of the process (benchmarks compare 1 and 2); 0: back
// to the default above.
void SetJacobianThreads(int n);
}  // namespace ejectid::identify

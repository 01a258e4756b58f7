#pragma once
// The fit's Jet: 16 directions per simulation pass (a ~12-parameter fit is
// one pass; more free directions take several).

#include <cstddef>

#include "ceres/jet.h"

namespace ejectid::identify {
inline constexpr std::size_t kJetWidth = 16;
using FitJet = ceres::Jet<double, kJetWidth>;
}  // namespace ejectid::identify

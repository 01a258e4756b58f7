#pragma once
// Injury criteria from the simulated loads, beyond peak g.

#include <vector>

namespace ejectid::model {

// Dynamic Response Index (spinal model: a spring-mass-damper driven by the
// head-to-foot acceleration, omega_n = 52.9 rad/s, zeta = 0.224; MIL-S-9479 /
// Stech & Payne): DRI(t) = omega_n^2 delta(t) / g, delta'' + 2 zeta omega_n
// delta' + omega_n^2 delta = n_z(t) g. `nz_g` sampled at `t_s` (increasing);
// integrated by RK4 sub-steps of <= 0.2 ms, the input linear between samples.
std::vector<double> DynamicResponseIndex(const std::vector<double>& t_s, const std::vector<double>& nz_g);

}  // namespace ejectid::model

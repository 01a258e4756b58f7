#pragma once
// A forward run in double with dense output: what `ejectid simulate`, the
// renderer and the reports use.

#include <filesystem>
#include <string>
#include <vector>

#include "model/simulator.h"

namespace ejectid::model {

struct DenseRun {
  SimResult<double> sim;
  std::vector<double> dri;  // per sample
};

// Samples every `dt_s` from 0 to t_end_s, with loads and the DRI.
DenseRun RunDense(const SeatDefinition& def, const ParamVector<double>& p, const Flight& flight,
                  const std::vector<ExtraLoad<double>>& extra, double t_end_s, double dt_s = 1e-3,
                  double step_s = kDefaultStep_s);

// Euler angles of R_WS (yaw about +z, pitch, roll about x_es), deg.
struct EulerDeg {
  double phi, theta, psi;
};
EulerDeg EulerFromRotation(const Mat3<double>& R_WS);

}  // namespace ejectid::model

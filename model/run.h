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

// trajectory.csv: t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,
// vz_mps,nx_g,nz_g,fin_distance_m,dri. Positions of point C (phase IV: the
// pilot, whose attitude is not modelled: those columns are empty).
void WriteTrajectoryCsv(const DenseRun& run, const std::filesystem::path& file);
// events.csv: event,t_s.
void WriteEventsCsv(const SimResult<double>& sim, const std::filesystem::path& file);

}  // namespace ejectid::model

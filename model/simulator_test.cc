#include "model/simulator.h"

#include <gtest/gtest.h>

#include "model/run.h"

namespace ejectid::model {
namespace {

double EventTime(const SimResult<double>& sim, const std::string& name) {
  for (const auto& e : sim.events)
    if (e.name == name) return e.t_s;
  return -1;
}

// The paper's 0-0 case (section 4.3a): v_z about 18 m/s when stage 1 ends
// and 30 m/s when stage 2 ends; n_z ~13 g (stage 1), ~17 g (stage 2); n_x
// 5-6 g; apex 50-60 m. Within 10 %.
TEST(Simulator, ReproducesThePapersZeroZeroCase) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const DenseRun run = RunDense(def, NominalParams(def, 0.0), Flight{}, {}, 8.0, 1e-3);
  ASSERT_EQ(run.sim.status, SimStatus::kOk) << run.sim.message;
  const double t1 = EventTime(run.sim, kEventStage1Out), t2 = EventTime(run.sim, kEventStage2Out);
  ASSERT_GT(t1, 0);
  ASSERT_GT(t2, t1);
  double vz1 = 0, vz2 = 0, nz1 = 0, nz2 = 0, nx = 0, apex = 0;
  for (const auto& s : run.sim.samples) {
    if (std::abs(s.t_s - t1) < 5e-4) vz1 = s.v_WG(2);
    if (std::abs(s.t_s - t2) < 5e-4) vz2 = s.v_WG(2);
    if (s.phase == Phase::kDescent) continue;
    (s.t_s < t1 ? nz1 : nz2) = std::max(s.t_s < t1 ? nz1 : nz2, s.nz_g);
    nx = std::max(nx, s.nx_g);
  }
  for (const auto& s : run.sim.samples) apex = std::max(apex, s.p_WC(2));
  EXPECT_NEAR(vz1, 18.0, 1.8);
  EXPECT_NEAR(vz2, 30.0, 3.0);
  EXPECT_NEAR(nz1, 13.0, 1.3);
  EXPECT_NEAR(nz2, 17.0, 1.7);
  EXPECT_GE(nx, 5.0 * 0.9);
  EXPECT_LE(nx, 6.0 * 1.1);
  EXPECT_GE(apex, 50.0 * 0.9);
  EXPECT_LE(apex, 60.0 * 1.1);
}

}  // namespace
}  // namespace ejectid::model

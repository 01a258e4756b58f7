"""Physics checks of the oracle simulator (run: /usr/bin/python3 -m unittest test_seatsim)."""

import math
import os
import sys
import unittest

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import seatsim as ss  # noqa: E402

SEAT = os.path.join(HERE, "..", "..", "model", "seats", "k36dm.yaml")


def make(params=None, **kw):
    doc, p = ss.load_seat(SEAT)
    p.update(params or {})
    return ss.Config(ss.Seat(doc, p), **kw)


def inert():
    """Constant-mass seat: no charges burn, the headrest stays."""
    return {"m_stage1_kg": 0.0, "m_stage2_kg": 0.0, "t_hr_s": 99.0}


class PhaseII(unittest.TestCase):
    def test_energy_conserved_without_applied_forces(self):
        sim = ss.Sim(make(inert()), thrust=False, aero=False, chutes=False)
        sim.I1_total = sim.I2_total = 1.0
        y0 = [0.7, 6.0, 0.1, 3.0, 0.0, 0.0, 0.0]   # s, sd, eps, epsd, ...
        sol = solve_ivp(lambda t, y: sim.planar_accel(t, y, 2), (0, 0.3), y0,
                        rtol=1e-11, atol=1e-12, dense_output=True)
        E = [sim.energy(t, sol.sol(t), 2) for t in np.linspace(0, 0.3, 31)]
        self.assertLess(np.ptp(E) / abs(E[0]), 1e-8)
        # eps really moves and couples into s
        self.assertGreater(abs(sol.y[2, -1] - 0.1), 0.5)

    def test_energy_conserved_without_gravity(self):
        sim = ss.Sim(make(inert()), gravity=False, thrust=False, aero=False, chutes=False)
        sim.I1_total = sim.I2_total = 1.0
        y0 = [0.7, 6.0, -0.3, -4.0, 0.0, 0.0, 0.0]
        sol = solve_ivp(lambda t, y: sim.planar_accel(t, y, 2), (0, 0.5), y0,
                        rtol=1e-11, atol=1e-12, dense_output=True)
        E = [sim.energy(t, sol.sol(t), 2) for t in np.linspace(0, 0.5, 51)]
        self.assertLess(np.ptp(E) / abs(E[0]), 1e-8)

    def test_locked_pivot_reduces_to_phase_I(self):
        # with a huge pitch inertia the rotation cannot start: phase II = phase I
        cfg = make({"I_y_kgm2": 1e9})
        sim = ss.Sim(cfg)
        sim.I1_total, sim.I2_total = sim._impulse_total_I(), sim._impulse_total_II()
        y0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        kw = dict(rtol=1e-10, atol=1e-12, max_step=1e-3)
        s1 = solve_ivp(lambda t, y: sim.planar_accel(t, y, 1), (0, 0.12), y0, **kw)
        s2 = solve_ivp(lambda t, y: sim.planar_accel(t, y, 2), (0, 0.12), y0, **kw)
        self.assertAlmostEqual(s1.y[0, -1], s2.y[0, -1], places=7)
        self.assertAlmostEqual(s1.y[1, -1], s2.y[1, -1], places=6)
        self.assertLess(abs(s2.y[2, -1]), 1e-6)

    def test_phase_II_accel_matches_newton_for_the_cm(self):
        # m a_cm = F + N n (N from rails): check the along-rail part directly
        sim = ss.Sim(make())
        sim.I1_total, sim.I2_total = sim._impulse_total_I(), sim._impulse_total_II()
        y = np.array([0.8, 14.0, 0.05, 1.5, 0.0, 500.0, 0.0])
        dy = sim.planar_accel(0.11, y, 2)
        theta, R = sim.planar_kin(y[0], y[2])
        m, r_b, J = sim.mass_props(0.11, y[0], y[5], y[6])
        r = R @ r_b
        d = np.array([r[2], 0, -r[0]])
        a_cm = dy[1] * sim.e_r + dy[3] * d - y[3] ** 2 * r
        vC = sim.v_ap + y[1] * sim.e_r
        *_, forces, couple, V = sim.loads(0.11, R, vC, np.array([0, y[3], 0]), 0, y[0],
                                          0, y[5], 0, 2)
        F = sum(f for f, _ in forces)
        self.assertAlmostEqual(m * a_cm @ sim.e_r, F @ sim.e_r, delta=1e-6 * abs(F @ sim.e_r))
        # angular momentum about the cm: Iy epsdd = moment of applied + rail reaction
        N = m * a_cm @ sim.n_r - F @ sim.n_r
        Mcm = couple[1] + sum(np.cross(R @ pb - r, f)[1] for f, pb in forces)
        Mcm += np.cross(-r, N * sim.n_r)[1]
        self.assertAlmostEqual(J[1, 1] * dy[3], Mcm, delta=1e-6 * max(1.0, abs(Mcm)))


class FreeFlight(unittest.TestCase):
    def test_torque_free_tumble_conserves_energy_and_momentum(self):
        sim = ss.Sim(make(inert()), gravity=False, thrust=False, aero=False, chutes=False)
        sim.I1_total = sim.I2_total = 1.0
        y0 = np.zeros(16)
        y0[3:6] = [1.0, 0.5, 20.0]
        y0[6:10] = ss.mat_to_quat(ss.rot_y_pitch(0.3))
        y0[10:13] = [2.0, -3.0, 1.0]
        sol = solve_ivp(sim.free_rhs, (0, 1.0), y0, rtol=1e-11, atol=1e-12, dense_output=True)
        E, H = [], []
        for t in np.linspace(0, 1.0, 21):
            y = sol.sol(t)
            E.append(sim.energy(t, y, 3))
            R = ss.quat_to_mat(y[6:10] / np.linalg.norm(y[6:10]))
            m, r, J = sim.mass_props(t, 0, 0, 0)
            H.append(R @ (J @ y[10:13]))
        self.assertLess(np.ptp(E) / E[0], 1e-8)
        self.assertLess(np.max(np.ptp(np.array(H), axis=0)), 1e-7)

    def test_ballistic_cm(self):
        sim = ss.Sim(make(inert()), thrust=False, aero=False, chutes=False)
        sim.I1_total = sim.I2_total = 1.0
        y0 = np.zeros(16)
        y0[3:6] = [2.0, 0.0, 15.0]
        y0[6:10] = [1, 0, 0, 0]
        y0[10:13] = [0.0, 4.0, 0.0]
        sol = solve_ivp(sim.free_rhs, (0, 1.0), y0, rtol=1e-11, atol=1e-12)
        y = sol.y[:, -1]
        m, r_b, J = sim.mass_props(1.0, 0, 0, 0)
        R = ss.quat_to_mat(y[6:10] / np.linalg.norm(y[6:10]))
        cm = y[0:3] + R @ r_b
        cm0 = r_b
        expect = cm0 + np.array([2.0, 0, 15.0]) + np.cross([0, 4.0, 0], r_b) + [0, 0, -0.5 * ss.G0]
        np.testing.assert_allclose(cm, expect, atol=1e-7)

    def test_quaternion_roundtrip(self):
        for th in (-3.0, -1.0, 0.0, 0.4, 2.9):
            R = ss.rot_y_pitch(th)
            np.testing.assert_allclose(ss.quat_to_mat(ss.mat_to_quat(R)), R, atol=1e-12)


class WholeRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.nom = ss.simulate(make(), t_end=0.6)

    def test_exit_speed_and_order_of_events(self):
        ev = self.nom.events_log
        self.assertLess(ev["t_phase2"], ev["t_release"])
        self.assertLess(ev["t_release"], ev["t_exit"])
        self.assertGreater(ev["exit_speed"], 13.6)   # the seat's specification
        self.assertLess(ev["exit_pitch_rate_dps"], 0.0)   # forward (face-down) rotation

    def test_continuous_across_rail_exit(self):
        te = self.nom.events_log["t_exit"]
        a = self.nom.sample([te - 1e-6, te + 1e-6])
        np.testing.assert_allclose(a[0, :4], a[1, :4], atol=1e-4)

    def test_rail_friction_slows_exit(self):
        fr = ss.simulate(make(effects={"rail_mu": 0.08}), t_end=0.2)
        self.assertLess(fr.events_log["exit_speed"], self.nom.events_log["exit_speed"] - 0.2)

    def test_aero_tables_hit_nodes(self):
        cfg = make()
        for kind in ("catmull", "linear", "spline"):
            at = ss.AeroTables(cfg.seat, kind)
            for i, a in enumerate(at.alpha_grid):
                self.assertAlmostEqual(at.coeffs(a, 0.0)["C_A"], cfg.seat.tab["C_A"][i], places=9)
            for i, b in enumerate(at.beta_grid):
                self.assertAlmostEqual(at.coeffs(0.0, b)["C_y"], cfg.seat.tab["C_y"][i], places=9)


class Pose(unittest.TestCase):
    """sample_pose, what a film of the run is drawn from."""

    @classmethod
    def setUpClass(cls):
        cls.sim = ss.simulate(make(effects={"roll_Nms": 20.0}), t_end=1.2)
        cls.ts = np.arange(0.0, 1.2, 0.001)
        cls.pose = cls.sim.sample_pose(cls.ts)

    def test_position_and_pitch_are_samples(self):
        np.testing.assert_allclose(self.pose[:, :4], self.sim.sample(self.ts)[:, :4], atol=1e-12)

    def test_quaternion_gives_the_pitch(self):
        for r in self.pose[::5]:
            xe = ss.quat_to_mat(r[6:])[:, 0]
            self.assertAlmostEqual(math.remainder(math.atan2(xe[2], xe[0]) - r[3], 2 * math.pi), 0.0, places=9)

    def test_quaternion_continuous_through_the_vertical(self):
        self.assertLess(self.pose[:, 3].min(), -math.pi / 2)   # pitches through -90 deg
        self.assertGreater(np.abs(self.pose[:, 4]).max(), 1.0)   # and rolls
        # 1 ms apart: no sign flip (a flip is a step of ~2)
        self.assertLess(np.abs(np.diff(self.pose[:, 6:], axis=0)).max(), 0.02)

if __name__ == "__main__":
    unittest.main()

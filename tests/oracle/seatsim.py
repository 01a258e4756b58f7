"""Independent ejection-seat simulator (test oracle for ejectid).

Written from the paper (Kowaleczko et al., shared/seed), shared/notes/physics.md
and shared/spec/case-format.md only.  Seat numbers come from the seat
definition file (model/seats/k36dm.yaml format); every form the paper leaves
open is a named choice in FORMS, so that records can be drawn with forms the
fitted model does not share.

Frames (as the spec):  world x forward (aircraft nose), y left, z up, origin at
C0.  Seat axes x_es forward along the seat base, y_es left, z_es up the back,
origin at C (lower rollers).  The paper's axes (x forward, y right, z down) are
converted where its data are read: v_mine = D v_paper, D = diag(1, -1, -1).

Phases
  I   translation along the rails (rotation locked by the upper rollers)
  II  travel along the rails on the lower rollers with rotation eps about them
      (Lagrange equations derived in docs of `planar_accel`)
  III free flight, full 6-DOF rigid body about the current centre of mass
  IV  seat-man separation: omitted (records end at 1.5 s; t_sep is 1.6 s).
"""

import math
import copy

import numpy as np
import yaml
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline, PchipInterpolator

G0 = 9.80665
D_PAPER = np.array([1.0, -1.0, -1.0])
T_II_KNOTS = np.array([0.0, 0.05, 0.15, 0.35, 0.65, 1.0])
CATAPULT_STROKE_M = 1.3   # from the seat file's own t_I source note

# --------------------------------------------------------------------------
# model-form choices: the first value of each is the oracle's "nominal"
# --------------------------------------------------------------------------
FORMS = {
    # T_I rise: "step" (full force at ignition), "ramp" (linear rise over
    # catapult_rise_s), "exp" (first-order rise, time constant catapult_rise_s/3)
    "catapult_rise": ["step", "ramp", "exp"],
    # when T_I stops: at t_I ("time"), when C leaves the rails ("rail"), or
    # when the telescoping tube's stroke (1.3 m of travel) ends, at t_I latest
    "catapult_end": ["time", "rail", "stroke"],
    # T_II between its knots
    "rocket_interp": ["linear", "pchip", "cubic"],
    # knot times: as the seat file, or each interior knot moved by up to
    # +-0.04 of the burn (drawn per seed)
    "rocket_knots": ["nominal", "jitter"],
    # charge mass loss: linear in time over the burn, in proportion to the
    # travel (catapult: of its stroke; rocket: time), in proportion to impulse
    "mass_loss": ["time", "travel", "impulse"],
    # stabilising parachutes' inflation: drag area linear in air path,
    # smoothstep in air path, square of air path, linear in time
    "chute_law": ["path_linear", "path_smooth", "path_square", "time_linear"],
    # release lag after the rods let go at l_p (s): 0 or drawn in [0.005, 0.03]
    "chute_lag": ["zero", "drawn"],
    # aero table interpolation
    "aero_interp": ["catmull", "linear", "spline"],
    # small smooth shape perturbation of the tables beyond scale/offset
    "aero_shape": ["none", "perturbed"],
    # where the table moments are referred: the current centre of mass, the
    # launch centre of mass (fixed in the seat), or 5 cm up the back from it
    "moment_ref": ["cm", "launch_cm", "offset"],
    # air density: ISA troposphere, constant sea level, exponential (8.5 km)
    "density": ["isa", "const", "exp"],
    # T_II line of action through the current centre of mass, or through the
    # centre of mass at rocket ignition (a point fixed in the seat)
    "rocket_line": ["current_cm", "ignition_cm"],
}
NOMINAL_FORMS = {k: v[0] for k, v in FORMS.items()}


def load_seat(path):
    with open(path) as f:
        doc = yaml.safe_load(f)
    p = {k: float(v["value"]) for k, v in doc["parameters"].items()}
    return doc, p


class Seat:
    """Seat numbers (declared or perturbed) plus aero tables."""

    def __init__(self, doc, params):
        self.doc = doc
        self.p = dict(params)
        a = doc["aero"]
        self.alpha_start = float(a["alpha_deg"]["start"])
        self.alpha_step = float(a["alpha_deg"]["step"])
        self.beta_start = float(a["beta_deg"]["start"])
        self.beta_step = float(a["beta_deg"]["step"])
        self.tab = {k: np.array(a[k], float) for k in ("C_A", "C_N", "C_m", "C_y", "C_l", "C_n")}


# --------------------------------------------------------------------------
# aero tables
# --------------------------------------------------------------------------
def _catmull(p0, p1, p2, p3, u):
    return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u
                  + (-p0 + 3 * p1 - 3 * p2 + p3) * u ** 3)


class AeroTables:
    def __init__(self, seat, interp="catmull", shape=None):
        self.interp = interp
        self.seat = seat
        self.shape = shape or {}   # name -> list of (k, amp, phase)
        s = seat
        n = len(s.tab["C_A"])
        self.alpha_grid = s.alpha_start + s.alpha_step * np.arange(n)
        nb = len(s.tab["C_y"])
        self.beta_grid = s.beta_start + s.beta_step * np.arange(nb)
        self._spl = {}
        if interp == "spline":
            for k in ("C_A", "C_N", "C_m"):
                xs = np.append(self.alpha_grid, self.alpha_grid[0] + 360.0)
                ys = np.append(s.tab[k], s.tab[k][0])
                self._spl[k] = CubicSpline(xs, ys, bc_type="periodic")
            for k in ("C_y", "C_l", "C_n"):
                self._spl[k] = CubicSpline(self.beta_grid, s.tab[k], bc_type="natural")

    def _periodic(self, name, alpha_deg):
        s = self.seat
        y = s.tab[name]
        n = len(y)
        u_all = (alpha_deg - s.alpha_start) / s.alpha_step
        i = math.floor(u_all)
        u = u_all - i
        if self.interp == "linear":
            return (1 - u) * y[i % n] + u * y[(i + 1) % n]
        if self.interp == "spline":
            a = (alpha_deg - s.alpha_start) % 360.0 + s.alpha_start
            return float(self._spl[name](a))
        return _catmull(y[(i - 1) % n], y[i % n], y[(i + 1) % n], y[(i + 2) % n], u)

    def _held(self, name, beta_deg):
        s = self.seat
        y = s.tab[name]
        n = len(y)
        b = min(max(beta_deg, self.beta_grid[0]), self.beta_grid[-1])
        if self.interp == "spline":
            return float(self._spl[name](b))
        u_all = (b - s.beta_start) / s.beta_step
        i = min(max(math.floor(u_all), 0), n - 2)
        u = u_all - i
        if self.interp == "linear":
            return (1 - u) * y[i] + u * y[i + 1]
        ym = lambda j: y[min(max(j, 0), n - 1)]
        return _catmull(ym(i - 1), ym(i), ym(i + 1), ym(i + 2), u)

    def _pert(self, name, ang_deg):
        v = 0.0
        for k, amp, ph in self.shape.get(name, []):
            v += amp * math.sin(k * math.radians(ang_deg) + ph)
        return v

    def coeffs(self, alpha_deg, beta_deg):
        p = self.seat.p
        c = {}
        for k in ("C_A", "C_N", "C_m"):
            c[k] = self._periodic(k, alpha_deg) + self._pert(k, alpha_deg)
        for k in ("C_y", "C_l", "C_n"):
            c[k] = self._held(k, beta_deg) + self._pert(k, beta_deg)
        c["C_A"] = p.get("CA_scale", 1.0) * c["C_A"] + p.get("CA_offset", 0.0)
        c["C_N"] = p.get("CN_scale", 1.0) * c["C_N"] + p.get("CN_offset", 0.0)
        c["C_m"] = p.get("Cm_scale", 1.0) * c["C_m"] + p.get("Cm_offset", 0.0)
        return c


# --------------------------------------------------------------------------
# atmosphere
# --------------------------------------------------------------------------
def density(h, law="isa", T0=288.15, p0=101325.0):
    rho0 = p0 / (287.05 * T0)
    if law == "const":
        return rho0
    if law == "exp":
        return rho0 * math.exp(-h / 8500.0)
    T = T0 - 0.0065 * h
    return p0 * (T / T0) ** 5.2559 / (287.05 * T)


# --------------------------------------------------------------------------
# small vector helpers (x-z plane vectors are 3-vectors with y = 0)
# --------------------------------------------------------------------------
def rot_y_pitch(theta):
    """Body->world rotation for a seat pitched theta (nose up) in the x-z plane."""
    c, s = math.cos(theta), math.sin(theta)
    # columns: x_es = (c,0,s), y_es = (0,1,0), z_es = (-s,0,c)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def quat_to_mat(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def mat_to_quat(R):
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def quat_dot(q, w_body):
    w, x, y, z = q
    p, qq, r = w_body
    return 0.5 * np.array([-x * p - y * qq - z * r,
                           w * p + y * r - z * qq,
                           w * qq + z * p - x * r,
                           w * r + x * qq - y * p])


def smoothstep(u):
    u = min(max(u, 0.0), 1.0)
    return u * u * (3 - 2 * u)


def half_sine_pulse(t, t0, dur, impulse):
    """Force (or moment) of a half-sine pulse of total `impulse` over [t0, t0+dur]."""
    if t < t0 or t > t0 + dur:
        return 0.0
    return impulse * math.pi / (2 * dur) * math.sin(math.pi * (t - t0) / dur)


# --------------------------------------------------------------------------
# the simulator
# --------------------------------------------------------------------------
class Config:
    """Everything one run needs.  `seat` carries the TRUE seat numbers."""

    def __init__(self, seat, forms=None, form_params=None, effects=None,
                 flight=None, atmosphere=None, aero_shape=None):
        self.seat = seat
        self.forms = dict(NOMINAL_FORMS)
        self.forms.update(forms or {})
        self.fp = {"catapult_rise_s": 0.015, "chute_lag_s": 0.0,
                   "chute_fill_time_s": 0.8, "knots": list(T_II_KNOTS)}
        self.fp.update(form_params or {})
        # effects (0 = absent)
        self.eff = {"headrest_pitch_Nms": 0.0, "headrest_force_Ns": 0.0,
                    "headrest_pulse_s": 0.02,
                    "roll_Nms": 0.0, "roll_t_s": None, "roll_pulse_s": 0.02,
                    "wind_mps": 0.0, "thrust2_offset_m": 0.0,
                    "rail_mu": 0.0, "chute_delay_s": 0.0,
                    "extra_pilot_kg": 0.0}
        self.eff.update(effects or {})
        self.flight = {"speed_mps": 0.0, "alpha_deg": 0.0, "pitch_deg": 0.0,
                       "bank_deg": 0.0, "altitude_m": 2.6}
        self.flight.update(flight or {})
        self.atm = {"temperature_K": 288.15, "pressure_Pa": 101325.0}
        self.atm.update(atmosphere or {})
        self.aero = AeroTables(seat, self.forms["aero_interp"], aero_shape)


class Sim:
    def __init__(self, cfg, gravity=True, thrust=True, aero=True, chutes=True):
        self.cfg = cfg
        self.p = cfg.seat.p
        self.gravity, self.thrust, self.aero_on, self.chutes_on = gravity, thrust, aero, chutes
        p = self.p
        if abs(cfg.flight["bank_deg"]) > 1e-9:
            raise ValueError("oracle: banked ejection not implemented (planar rails phases)")
        self.theta0 = math.radians(cfg.flight["pitch_deg"] + p["phi_es_deg"])
        self.e_r = np.array([-math.sin(self.theta0), 0.0, math.cos(self.theta0)])  # rails, world
        self.n_r = np.array([math.cos(self.theta0), 0.0, math.sin(self.theta0)])   # perpendicular
        gam = math.radians(cfg.flight["pitch_deg"] - cfg.flight["alpha_deg"])
        V = cfg.flight["speed_mps"]
        self.v_ap = np.array([V * math.cos(gam), 0.0, V * math.sin(gam)])
        self.wind = np.array([-(cfg.eff["wind_mps"]), 0.0, 0.0])  # headwind: air moves to -x
        self._launch_props()
        # event times filled during the run
        self.t_exit = None
        self.t_release = None
        self.t_I_end = None
        self.t_ign_cm = None

    # ---------------- mass properties ----------------
    def _launch_props(self):
        p = self.p
        m0 = p["m_pilot_kg"] + p["m_seat_kg"]
        r0 = np.array([p["x_mc_m"], 0.0, p["z_mc_m"]])
        Jp = np.array([[p["I_x_kgm2"], 0.0, p["I_xz_kgm2"]],
                       [0.0, p["I_y_kgm2"], 0.0],
                       [p["I_xz_kgm2"], 0.0, p["I_z_kgm2"]]])
        # paper: products enter as -I_xz in the tensor (eq. 23), axes z down.
        J_paper = np.array([[p["I_x_kgm2"], 0.0, -p["I_xz_kgm2"]],
                            [0.0, p["I_y_kgm2"], 0.0],
                            [-p["I_xz_kgm2"], 0.0, p["I_z_kgm2"]]])
        D = np.diag(D_PAPER)
        J0 = D @ J_paper @ D
        del Jp
        # everything about C
        self.m0 = m0
        self.r0 = r0
        self.J0_C = J0 + m0 * (r0 @ r0 * np.eye(3) - np.outer(r0, r0))
        self.pt = {
            "s1": (p["m_stage1_kg"], np.array([p["x_stage1_m"], 0.0, p["z_stage1_m"]])),
            "s2": (p["m_stage2_kg"], np.array([p["x_stage2_m"], 0.0, p["z_stage2_m"]])),
            "hr": (p["m_headrest_kg"], np.array([p["x_headrest_m"], 0.0, p["z_headrest_m"]])),
        }
        dm = self.cfg.eff["extra_pilot_kg"]
        self.extra = (dm, np.array([p["x_pilot_m"], 0.0, p["z_pilot_m"]]), p["k_pilot_m"])
        # parachute rods: fixed in the structure, placed from the DECLARED
        # launch centre of mass (seat file geometry), stored relative to C
        decl = self.cfg.declared_r0 if hasattr(self.cfg, "declared_r0") else r0
        h = np.array([p["h_p_x_m"], p["h_p_y_m"], p["h_p_z_m"]]) * D_PAPER
        self.rods = [decl + h, decl + h * np.array([1, -1, 1])]
        self.launch_r_ref = decl.copy()

    def burnt_fractions(self, t, s, I1, I2):
        p = self.p
        law = self.cfg.forms["mass_loss"]
        tI, tII = p["t_I_s"], p["t_II_s"]
        if law == "time":
            f1 = min(max(t / tI, 0.0), 1.0)
        elif law == "travel":
            f1 = min(max(s / CATAPULT_STROKE_M, 0.0), 1.0)
            if t >= tI or (self.t_I_end is not None and t >= self.t_I_end):
                f1 = 1.0
        else:
            f1 = min(I1 / max(self.I1_total, 1e-9), 1.0)
        if law == "impulse":
            f2 = min(I2 / max(self.I2_total, 1e-9), 1.0)
        else:
            f2 = min(max((t - tI) / tII, 0.0), 1.0)
        return f1, f2

    def mass_props(self, t, s, I1, I2):
        """(m, r_cm from C in body axes, J about that cm in body axes)."""
        f1, f2 = self.burnt_fractions(t, s, I1, I2)
        return self.mass_props_f(f1, f2, t >= self.p["t_hr_s"])

    def mass_props_f(self, f1, f2, headrest_gone):
        m = self.m0
        mr = self.m0 * self.r0
        J = self.J0_C.copy()

        def remove(mass, r):
            nonlocal m, mr, J
            m -= mass
            mr = mr - mass * r
            J = J - mass * (r @ r * np.eye(3) - np.outer(r, r))

        remove(self.pt["s1"][0] * f1, self.pt["s1"][1])
        remove(self.pt["s2"][0] * f2, self.pt["s2"][1])
        if headrest_gone:
            remove(*self.pt["hr"])
        dm, rp, k = self.extra
        if dm:
            m += dm
            mr = mr + dm * rp
            J = J + dm * (rp @ rp * np.eye(3) - np.outer(rp, rp)) + dm * k * k * np.eye(3)
        r = mr / m
        Jc = J - m * (r @ r * np.eye(3) - np.outer(r, r))
        return m, r, Jc

    # ---------------- forces ----------------
    def T_I(self, t, s):
        p = self.p
        if not self.thrust:
            return 0.0
        end = self.t_I_end if self.t_I_end is not None else p["t_I_s"]
        if t >= end or t >= p["t_I_s"]:
            return 0.0
        rise = self.cfg.forms["catapult_rise"]
        tr = self.cfg.fp["catapult_rise_s"]
        if rise == "ramp":
            shape = min(t / tr, 1.0)
        elif rise == "exp":
            shape = 1.0 - math.exp(-3.0 * t / tr)
        else:
            shape = 1.0
        return p["T_I_N"] * shape

    def T_II(self, t):
        p = self.p
        if not self.thrust:
            return 0.0
        u = (t - p["t_I_s"]) / p["t_II_s"]
        if u < 0.0 or u > 1.0:
            return 0.0
        vals = [p["T_II_%d_N" % i] for i in range(6)]
        knots = self.cfg.fp["knots"]
        kind = self.cfg.forms["rocket_interp"]
        if kind == "linear":
            return float(np.interp(u, knots, vals))
        if not hasattr(self, "_t2f"):
            if kind == "pchip":
                self._t2f = PchipInterpolator(knots, vals)
            else:
                self._t2f = CubicSpline(knots, vals, bc_type="natural")
        return max(float(self._t2f(u)), 0.0)

    def chute_fraction(self, t, path):
        if not self.chutes_on or self.t_release is None:
            return 0.0
        t0 = self.t_release + self.cfg.fp["chute_lag_s"] + self.cfg.eff["chute_delay_s"]
        if t < t0:
            return 0.0
        law = self.cfg.forms["chute_law"]
        fill = self.p["chute_fill_m"]
        if law == "path_linear":
            return min(path / fill, 1.0)
        if law == "path_smooth":
            return smoothstep(path / fill)
        if law == "path_square":
            return min(path / fill, 1.0) ** 2
        return min((t - t0) / self.cfg.fp["chute_fill_time_s"], 1.0)

    def rho(self, zC):
        return density(self.cfg.flight["altitude_m"] + zC, self.cfg.forms["density"],
                       self.cfg.atm["temperature_K"], self.cfg.atm["pressure_Pa"])

    def loads(self, t, R, vC, omega_b, zC, s, path, I1, I2, phase):
        """Applied loads, as a list of (force world, application point body from C)
        plus a pure couple (body axes).  Also returns mass props and air speed."""
        p = self.p
        m, r, J = self.mass_props(t, s, I1, I2)
        forces = []
        couple = np.zeros(3)
        omega_w = R @ omega_b
        rho = self.rho(zC)
        if self.gravity:
            forces.append((np.array([0.0, 0.0, -m * G0]), r))
        # catapult: along the rails, line through C
        TI = self.T_I(t, s)
        if TI:
            forces.append((TI * self.e_r, np.zeros(3)))
        # rocket: body direction, line through the cm (current or at ignition)
        TII = self.T_II(t)
        if TII:
            ph = math.radians(p["phi_II_deg"])
            d_b = np.array([math.sin(ph), 0.0, math.cos(ph)])
            if self.cfg.forms["rocket_line"] == "ignition_cm" and self.t_ign_cm is not None:
                pt = self.t_ign_cm
            else:
                pt = r
            forces.append((TII * (R @ d_b), pt))
            # concealed: line of action offset by e (m); positive = forward of
            # the cm along x_es, which (thrust up the back) gives a nose-up moment
            e = self.cfg.eff["thrust2_offset_m"]
            if e:
                couple += np.cross(np.array([e, 0.0, 0.0]), TII * d_b)
        # aerodynamics at the moment reference point
        mr = self.cfg.forms["moment_ref"]
        if mr == "cm":
            rref = r
        elif mr == "launch_cm":
            rref = self.launch_r_ref
        else:
            rref = self.launch_r_ref + np.array([0.0, 0.0, 0.05])
        v_air_ref = vC + np.cross(omega_w, R @ rref) - self.wind
        Vb = R.T @ v_air_ref
        V = float(np.linalg.norm(Vb))
        if self.aero_on and V > 1e-6:
            alpha = math.degrees(math.atan2(-Vb[2], Vb[0]))
            beta = math.degrees(math.asin(max(-1.0, min(1.0, -Vb[1] / V))))
            c = self.cfg.aero.coeffs(alpha, beta)
            qS = 0.5 * rho * V * V * p["S_es_m2"]
            d = p["d_es_m"]
            Fb = np.array([-c["C_A"] * qS, -c["C_y"] * qS, c["C_N"] * qS])
            Mb = np.array([c["C_l"] * qS * d, -c["C_m"] * qS * d, -c["C_n"] * qS * d])
            forces.append((R @ Fb, rref))
            couple += Mb
        if self.aero_on:
            qy = omega_b[1]
            couple[1] += -p["C_D"] * rho * qy * abs(qy) / 64.0 * p["w_es_m"] * p["d_es_m"] ** 4
        # stabilising parachutes
        f = self.chute_fraction(t, path)
        if f > 0.0:
            for rod in self.rods:
                vp = vC + np.cross(omega_w, R @ rod) - self.wind
                Vp = float(np.linalg.norm(vp))
                if Vp > 1e-9:
                    Fp = -f * p["C_xp"] * 0.5 * rho * Vp * p["S_p_m2"] * vp
                    forces.append((Fp, rod))
        # concealed impulses
        e = self.cfg.eff
        if e["headrest_pitch_Nms"] or e["headrest_force_Ns"]:
            Fh = half_sine_pulse(t, p["t_hr_s"], e["headrest_pulse_s"], e["headrest_force_Ns"])
            Mh = half_sine_pulse(t, p["t_hr_s"], e["headrest_pulse_s"], e["headrest_pitch_Nms"])
            if Fh:
                # reaction of pushing the headrest up the back: down z_es at its seat
                forces.append((R @ np.array([0.0, 0.0, -Fh]), self.pt["hr"][1]))
            couple[1] += -Mh    # nose-up positive in the effect, body y is left
        if e["roll_Nms"] and phase == 3:
            # a blow off the plane of symmetry as the seat leaves the rails
            # (default) or at a given time
            t0 = e["roll_t_s"] if e["roll_t_s"] is not None else self.t_exit
            couple[0] += half_sine_pulse(t, t0, e["roll_pulse_s"], e["roll_Nms"])
        return m, r, J, forces, couple, V

    # ---------------- phases I and II ----------------
    def planar_kin(self, s, eps):
        theta = self.theta0 - eps
        return theta, rot_y_pitch(theta)

    def planar_accel(self, t, y, phase):
        """Phases I/II.  Generalised coordinates s (travel of C along the rails)
        and eps (forward rotation about C; pitch = theta0 - eps).

        CM from C in world: r(eps), d = dr/deps = (r_z, 0, -r_x), dd/deps = -r.
        T = m/2 (sd^2 + 2 sd epsd e_r.d + epsd^2 R^2) + Iy/2 epsd^2, so
          m sdd + m (e_r.d) epsdd - m (e_r.r) epsd^2 = Q_s
          m (e_r.d) sdd + (Iy + m R^2) epsdd       = Q_eps
        with Q_s = sum F.e_r, Q_eps = sum (p x F)_y + couple_y (body y = world y).
        Phase I: eps locked (upper rollers): sdd = Q_s / m.
        Rail friction (concealed): mu |N| at each roller in contact, against sd.
        """
        s, sd, eps, epsd, path, I1, I2 = y
        theta, R = self.planar_kin(s, eps)
        omega_b = np.array([0.0, epsd, 0.0])
        pC = s * self.e_r
        vC = self.v_ap + sd * self.e_r
        m, r_b, J, forces, couple, V = self.loads(t, R, vC, omega_b, pC[2], s, path, I1, I2, phase)
        r = R @ r_b
        d = np.array([r[2], 0.0, -r[0]])
        Qs = 0.0
        Qe = couple[1]
        Fn = 0.0
        Fsum = np.zeros(3)
        for F, pb in forces:
            pw = R @ pb
            Qs += F @ self.e_r
            Qe += np.cross(pw, F)[1]
            Fn += F @ self.n_r
            Fsum += F
        Iy = J[1, 1]
        ed = self.e_r @ d
        er = self.e_r @ r
        mu = self.cfg.eff["rail_mu"]
        sgn = math.tanh(sd / 0.05)
        if phase == 1:
            b = self.p["rail_length_m"] - self.p["l1_m"]
            fr = 0.0
            for _ in range(3):
                sdd = (Qs + fr) / m
                # no rotation: eps row gives the upper-roller reaction
                N_up = (m * ed * sdd - Qe) / b
                N_lo = -Fn - N_up
                fr = -mu * (abs(N_up) + abs(N_lo)) * sgn
            sdd = (Qs + fr) / m
            epsdd = 0.0
        else:
            fr = 0.0
            M = np.array([[m, m * ed], [m * ed, Iy + m * r @ r]])
            for _ in range(3):
                rhs = np.array([Qs + fr + m * er * epsd ** 2, Qe])
                sdd, epsdd = np.linalg.solve(M, rhs)
                a_cm = sdd * self.e_r + epsdd * d - epsd ** 2 * r
                N_lo = m * (a_cm @ self.n_r) - Fn
                fr = -mu * abs(N_lo) * sgn
        self._last_fr = fr
        return np.array([sd, sdd, epsd, epsdd, V, self.T_I(t, s), self.T_II(t)])

    def planar_state_out(self, y):
        s, sd, eps, epsd = y[:4]
        theta = self.theta0 - eps
        pC = s * self.e_r + 0.0
        vC = self.v_ap + sd * self.e_r
        return pC, vC, theta, -epsd

    # ---------------- phase III ----------------
    def free_rhs(self, t, y):
        pC, vC, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
        path, I1, I2 = y[13], y[14], y[15]
        q = q / np.linalg.norm(q)
        R = quat_to_mat(q)
        s = (pC - self.v_ap * t) @ self.e_r
        m, r_b, J, forces, couple, V = self.loads(t, R, vC, w, pC[2], s, path, I1, I2, 3)
        F = np.zeros(3)
        M = couple.copy()
        for Fw, pb in forces:
            F += Fw
            M += np.cross(pb - r_b, R.T @ Fw)
        wdot = np.linalg.solve(J, M - np.cross(w, J @ w))
        r_w = R @ r_b
        w_w = R @ w
        a_C = F / m - np.cross(R @ wdot, r_w) - np.cross(w_w, np.cross(w_w, r_w))
        out = np.zeros(16)
        out[0:3] = vC
        out[3:6] = a_C
        out[6:10] = quat_dot(q, w)
        out[10:13] = wdot
        out[13] = V
        out[14] = self.T_I(t, s)
        out[15] = self.T_II(t)
        return out

    # ---------------- driver ----------------
    def run(self, t_end=1.5, max_step=1e-3, rtol=1e-8, atol=1e-9):
        p = self.p
        # totals for mass loss in proportion to impulse (nominal burns)
        self.I1_total = self._impulse_total_I()
        self.I2_total = self._impulse_total_II()
        segs = []  # (t0, t1, sol, kind)
        # breakpoints known in advance
        knots = self.cfg.fp["knots"]
        bps = sorted(set([p["t_I_s"]] + [p["t_I_s"] + k * p["t_II_s"] for k in knots]
                         + [p["t_hr_s"], p["t_hr_s"] + self.cfg.eff["headrest_pulse_s"]]))
        if self.cfg.eff["roll_t_s"] is not None:
            bps += [self.cfg.eff["roll_t_s"], self.cfg.eff["roll_t_s"] + self.cfg.eff["roll_pulse_s"]]
        if self.cfg.forms["catapult_rise"] == "ramp":
            bps.append(self.cfg.fp["catapult_rise_s"])
        t = 0.0
        y = np.zeros(7)
        phase = 1
        self.events_log = {}
        while t < t_end - 1e-12:
            extra = []
            if self.t_release is not None:
                extra = [self.t_release + self.cfg.fp["chute_lag_s"] + self.cfg.eff["chute_delay_s"]]
            if self.t_exit is not None and self.cfg.eff["roll_t_s"] is None:
                extra += [self.t_exit + self.cfg.eff["roll_pulse_s"]]
            nxt = min([b for b in bps + extra if b > t + 1e-12] + [t_end])
            if phase in (1, 2):
                evs = []
                lim = p["l1_m"] if phase == 1 else p["rail_length_m"]

                def ev_phase(tt, yy, lim=lim):
                    return yy[0] - lim
                ev_phase.terminal = True
                ev_phase.direction = 1
                evs.append(ev_phase)
                if self.t_release is None:
                    def ev_rel(tt, yy):
                        return yy[0] - p["l_p_m"]
                    ev_rel.terminal = True
                    ev_rel.direction = 1
                    evs.append(ev_rel)
                if self.t_I_end is None and self.cfg.forms["catapult_end"] == "stroke":
                    def ev_stroke(tt, yy):
                        return yy[0] - CATAPULT_STROKE_M
                    ev_stroke.terminal = True
                    ev_stroke.direction = 1
                    evs.append(ev_stroke)
                sol = solve_ivp(lambda tt, yy: self.planar_accel(tt, yy, phase), (t, nxt), y,
                                method="RK45", events=evs, dense_output=True,
                                max_step=max_step, rtol=rtol, atol=atol)
                segs.append((t, sol.t[-1], sol, phase))
                t = sol.t[-1]
                y = sol.y[:, -1].copy()
                if sol.status == 1:
                    # which event?
                    hit = [i for i, te in enumerate(sol.t_events) if len(te)]
                    for i in hit:
                        f = evs[i]
                        if f is ev_phase:
                            if phase == 1:
                                phase = 2
                                self.events_log["t_phase2"] = t
                            else:
                                self.t_exit = t
                                self.events_log["t_exit"] = t
                                if self.cfg.forms["catapult_end"] == "rail" and self.t_I_end is None:
                                    self.t_I_end = t
                                pC, vC, theta, thd = self.planar_state_out(y)
                                self.events_log["exit_speed"] = float(np.linalg.norm(vC - self.v_ap))
                                self.events_log["exit_pitch_rate_dps"] = math.degrees(thd)
                                self.events_log["exit_pitch_deg"] = math.degrees(theta)
                                R = rot_y_pitch(theta)
                                yf = np.zeros(16)
                                yf[0:3] = pC
                                yf[3:6] = vC
                                yf[6:10] = mat_to_quat(R)
                                yf[10:13] = [0.0, -thd, 0.0]
                                yf[13:16] = y[4:7]
                                y = yf
                                phase = 3
                        elif f.__name__ == "ev_rel":
                            self.t_release = t
                            self.events_log["t_release"] = t
                        elif f.__name__ == "ev_stroke":
                            self.t_I_end = t
                            self.events_log["t_stroke_end"] = t
            else:
                evs = []
                if self.t_I_end is None and self.cfg.forms["catapult_end"] == "stroke" \
                        and t < p["t_I_s"]:
                    def ev_stroke3(tt, yy):
                        return (yy[0:3] - self.v_ap * tt) @ self.e_r - CATAPULT_STROKE_M
                    ev_stroke3.terminal = True
                    ev_stroke3.direction = 1
                    evs.append(ev_stroke3)
                sol = solve_ivp(self.free_rhs, (t, nxt), y, method="RK45", events=evs or None,
                                dense_output=True, max_step=max_step, rtol=rtol, atol=atol)
                segs.append((t, sol.t[-1], sol, 3))
                t = sol.t[-1]
                y = sol.y[:, -1].copy()
                y[6:10] /= np.linalg.norm(y[6:10])
                if sol.status == 1:
                    self.t_I_end = t
                    self.events_log["t_stroke_end"] = t
            if t >= p["t_I_s"] - 1e-12 and self.t_ign_cm is None:
                m, r, J = self.mass_props_f(1.0, 0.0, False)
                self.t_ign_cm = r.copy()
            if sol.status < 0:
                raise RuntimeError(sol.message)
        self.segs = segs
        return self

    def rail_friction_share(self):
        """Friction impulse on the rails over T_I's impulse there (the share of
        the catapult force the rollers took)."""
        fr_imp = ti_imp = 0.0
        for (t0, t1, sol, kind) in self.segs:
            if kind not in (1, 2) or t1 <= t0:
                continue
            ts = np.linspace(t0, t1, 201)
            f = []
            ti = []
            for t in ts:
                y = sol.sol(t)
                self.planar_accel(t, y, kind)
                f.append(-self._last_fr)
                ti.append(self.T_I(t, y[0]))
            fr_imp += np.trapz(f, ts) if not hasattr(np, "trapezoid") else np.trapezoid(f, ts)
            ti_imp += np.trapz(ti, ts) if not hasattr(np, "trapezoid") else np.trapezoid(ti, ts)
        return fr_imp / ti_imp if ti_imp else 0.0

    def _impulse_total_I(self):
        p = self.p
        tI = p["t_I_s"]
        ts = np.linspace(0, tI, 2001)
        save = self.t_I_end
        self.t_I_end = None
        v = np.array([self.T_I(t, 0.0) if t < tI else 0.0 for t in ts])
        self.t_I_end = save
        return float(np.trapezoid(v, ts)) if hasattr(np, "trapezoid") else float(np.trapz(v, ts))

    def _impulse_total_II(self):
        p = self.p
        ts = np.linspace(p["t_I_s"], p["t_I_s"] + p["t_II_s"], 2001)
        v = np.array([self.T_II(t) for t in ts])
        return float(np.trapezoid(v, ts)) if hasattr(np, "trapezoid") else float(np.trapz(v, ts))

    # ---------------- output ----------------
    def _state_at(self, t):
        """The run's state vector at time t and its segment's kind."""
        for (t0, t1, sol, kind) in self.segs:
            if t0 - 1e-12 <= t <= t1 + 1e-12:
                return sol.sol(min(max(t, t0), t1)), kind
        raise ValueError("time %g outside the run" % t)

    def sample(self, ts):
        """x, y, z of C, pitch theta (rad, unwrapped; projection of x_es on x-z),
        roll (rad, about x_es, for information) at times ts."""
        ts = np.asarray(ts, float)
        out = np.zeros((len(ts), 5))
        for i, t in enumerate(ts):
            y, kind = self._state_at(t)
            if kind in (1, 2):
                pC, vC, theta, thd = self.planar_state_out(y)
                out[i] = [pC[0], pC[1], pC[2], theta, 0.0]
            else:
                R = quat_to_mat(y[6:10] / np.linalg.norm(y[6:10]))
                xe = R[:, 0]
                theta = math.atan2(xe[2], xe[0])
                roll = math.atan2(R[2, 1], R[1, 1])   # y_es out of the horizontal
                out[i] = [y[0], y[1], y[2], theta, roll]
        out[:, 3] = np.unwrap(out[:, 3])
        return out

    def sample_pose(self, ts):
        """x, y, z of C, projected pitch theta (rad, unwrapped, as `sample`),
        roll and yaw (rad), and the attitude quaternion (w, x, y, z; body to
        world, each sample on the last one's side) at times ts. The angles
        are R = Rz(yaw) Ry(-Euler pitch) Rx(roll) with the Euler pitch from
        theta and yaw, for reading; they are singular where x_es points at
        the camera (yaw +-90 deg). The quaternion is the pose a film
        renderer draws the seat in."""
        ts = np.asarray(ts, float)
        out = np.zeros((len(ts), 10))
        last_yaw, last_q = 0.0, np.array([1.0, 0.0, 0.0, 0.0])
        for i, t in enumerate(ts):
            y, kind = self._state_at(t)
            if kind in (1, 2):
                pC, vC, theta, thd = self.planar_state_out(y)
                q = mat_to_quat(rot_y_pitch(theta))
                out[i, :6] = [pC[0], pC[1], pC[2], theta, 0.0, 0.0]
            else:
                q = y[6:10] / np.linalg.norm(y[6:10])
                R = quat_to_mat(q)
                th = math.atan2(R[2, 0], R[0, 0])
                # of the two yaws that give R with the projected pitch th, the
                # one nearer the last sample's (no 180 deg flip as the seat
                # pitches through the vertical)
                ya = math.atan2(R[1, 0] * (1.0 if R[0, 0] >= 0 else -1.0), abs(R[0, 0]))
                if abs(math.remainder(ya + math.pi - last_yaw, 2 * math.pi)) < abs(
                        math.remainder(ya - last_yaw, 2 * math.pi)):
                    ya = math.remainder(ya + math.pi, 2 * math.pi)
                last_yaw = ya
                the = math.atan2(math.sin(th) * math.cos(ya), math.cos(th))
                Rx = (np.array([[math.cos(ya), -math.sin(ya), 0], [math.sin(ya), math.cos(ya), 0], [0, 0, 1]])
                      @ rot_y_pitch(the)).T @ R
                out[i, :6] = [y[0], y[1], y[2], th, math.atan2(Rx[2, 1], Rx[2, 2]), ya]
            last_q = q if np.dot(q, last_q) >= 0 else -q
            out[i, 6:] = last_q
        for k in (3, 4, 5):
            out[:, k] = np.unwrap(out[:, k])
        return out

    def energy(self, t, y, phase):
        """Kinetic + gravitational potential energy (aircraft frame) for tests."""
        if phase in (1, 2):
            s, sd, eps, epsd = y[:4]
            theta, R = self.planar_kin(s, eps)
            m, r_b, J = self.mass_props(t, s, y[5], y[6])
            r = R @ r_b
            d = np.array([r[2], 0.0, -r[0]])
            v = sd * self.e_r + epsd * d
            zc = (s * self.e_r + r)[2]
            return 0.5 * m * v @ v + 0.5 * J[1, 1] * epsd ** 2 + m * G0 * zc * self.gravity
        pC, vC, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
        R = quat_to_mat(q / np.linalg.norm(q))
        m, r_b, J = self.mass_props(t, 0.0, y[14], y[15])
        vcm = vC + np.cross(R @ w, R @ r_b)
        zc = (pC + R @ r_b)[2]
        return 0.5 * m * vcm @ vcm + 0.5 * w @ J @ w + m * G0 * zc * self.gravity


def simulate(cfg, t_end=1.5, **kw):
    return Sim(cfg, **kw).run(t_end)

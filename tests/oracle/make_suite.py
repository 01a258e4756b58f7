#!/usr/bin/python3
"""Write a suite of digitised records from the oracle's physics.

  make_suite.py OUT --seed S --nulls N --effects ID[,ID...] [--form random |
                --form NAME=VALUE ...] [--no-seat-errors] [--seat-sd] [--correlated]

Per record OUT/<name>/:
  case/case.yaml      ejectid-case/1 (seat: seat.yaml, film 500 fps, survey, targets)
  case/seat.yaml      the NOMINAL declared seat (what the range believes); with
                      --seat-sd its toleranced values carry `sd` (below)
  digitised.csv       ejectid-digitised/1, C and pitch, 1.5 s, honest sigmas
  truth/truth.json    forms drawn, true seat numbers, effect id and value
  truth/traj.csv      C and the seat's pose (pitch, roll, yaw, quaternion) every 1 ms of
                      film time, noise-free, and truth/events.json: what
                      film/render_suite.py renders a record's film from
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import seatsim as ss  # noqa: E402

SEAT = os.path.join(HERE, "..", "..", "model", "seats", "k36dm.yaml")
FPS = 500.0
T_REC = 1.5
# the pose is written this far past the record: a film runs some frames past
# it (render_film.py: 8 at 500 fps), and a renderer holds the last pose beyond
T_FILM_AFTER = 0.04
SIG_XZ = 0.010
SIG_TH = 0.30

# effect id (the library's, from `ejectid effects`) -> (oracle setting, truth value, unit, words)
EFFECTS = {
    "headrest_impulse": ({"headrest_pitch_Nms": 60.0, "headrest_force_Ns": 100.0},
                         60.0, "N m s",
                         "headrest charge: 60 N m s nose-up and 100 N s down the back over 20 ms at t_hr"),
    "roll_impulse": ({"roll_Nms": 20.0}, 20.0, "N m s",
                     "roll impulse 20 N m s about x_es over 20 ms from rail exit"),
    "undeclared_wind": ({"wind_mps": 3.0}, 3.0, "m/s", "3 m/s headwind, case declares 0"),
    "thrust2_offset": ({"thrust2_offset_m": 0.010}, 0.010, "m",
                       "T_II line of action 10 mm forward of the cm (nose-up moment)"),
    "rail_friction": ({"rail_mu": 0.08}, 0.08, "-",
                      "Coulomb friction mu 0.08 at every roller in contact"),
    "time_scale": ({}, 0.01, "-", "camera ran at 505 fps, case says 500 (recorded t = 1.01 true t; "
                   "true/declared fps = 1.01)"),
    "chute_delay": ({"chute_delay_s": 0.15}, 0.15, "s", "stabilising parachutes 0.15 s late"),
    "mass": ({"extra_pilot_kg": 15.0}, 15.0, "kg", "pilot 15 kg heavier than declared, at his own cm"),
    "time_offset": ({}, 0.004, "s", "ignition frame 2 frames off (recorded t = true t + 4 ms)"),
}


# the library's parameter for each id (`ejectid effects`), to compare magnitudes
LIB_PARAM = {"headrest_impulse": "eff_hr_pitch_impulse_Nms", "roll_impulse": "eff_roll_impulse_Nms",
             "undeclared_wind": "wind_mps", "thrust2_offset": "eff_T2_offset_m",
             "rail_friction": "eff_rail_friction (share of T_I; truth: rail_friction_share_of_T_I)",
             "time_scale": "film_time_scale", "chute_delay": "eff_chute_delay_s",
             "mass": "eff_mass_kg", "time_offset": "film_time_offset_s"}


# The truth in the library parameter's own terms, where the two differ: the
# oracle pushes the headrest's reaction down the back at the headrest, the
# library's impulse acts at the centre of mass, so the nose-up angular impulse
# about the centre of mass (just before the headrest leaves) is the oracle's
# couple plus the push times its lever, x_cm - x_headrest. A time scale is the
# library's factor on the film's times. Otherwise the value.
def library_equivalent(effect, cfg):
    if not effect:
        return None
    value = EFFECTS[effect][1]
    if effect == "time_scale":  # the library's t_model = film_time_scale * t_film
        value = 1.0 / (1.0 + value)
    if effect == "headrest_impulse":
        sim = ss.Sim(cfg)
        _, r_cm, _ = sim.mass_props_f(1.0, 1.0, False)
        lever = float(r_cm[0] - sim.pt["hr"][1][0])
        value = cfg.eff["headrest_pitch_Nms"] + lever * cfg.eff["headrest_force_Ns"]
    return float(value)


def draw_forms(rng, fixed, random_forms):
    forms = dict(ss.NOMINAL_FORMS)
    if random_forms:
        for k, opts in ss.FORMS.items():
            forms[k] = opts[rng.integers(len(opts))]
    forms.update(fixed)
    fp = {"catapult_rise_s": float(rng.uniform(0.008, 0.025)),
          "chute_lag_s": 0.0,
          "chute_fill_time_s": float(rng.uniform(0.5, 1.0)),
          "knots": list(ss.T_II_KNOTS)}
    if forms["chute_lag"] == "drawn":
        fp["chute_lag_s"] = float(rng.uniform(0.005, 0.03))
    if forms["rocket_knots"] == "jitter":
        k = np.array(ss.T_II_KNOTS)
        k[1:-1] += rng.uniform(-0.04, 0.04, 4)
        k[1] = max(k[1], 0.01)
        fp["knots"] = [float(v) for v in np.sort(k)]
    shape = None
    if forms["aero_shape"] == "perturbed":
        shape = {}
        for name, amp in (("C_A", 0.03), ("C_N", 0.03), ("C_m", 0.008),
                          ("C_y", 0.02), ("C_l", 0.003), ("C_n", 0.003)):
            shape[name] = [(k, float(rng.normal(0, amp / k)), float(rng.uniform(0, 2 * math.pi)))
                           for k in (1, 2, 3)]
    return forms, fp, shape


def seat_errors(rng, p, on):
    true = dict(p)
    err = {}
    if not on:
        return true, err
    for k in ("m_pilot_kg", "m_seat_kg"):
        f = float(rng.uniform(-0.02, 0.02))
        true[k] = p[k] * (1 + f)
        err[k] = {"declared": p[k], "true": true[k], "rel": f}
    for k in ("x_mc_m", "z_mc_m"):
        d = float(rng.uniform(-0.01, 0.01))
        true[k] = p[k] + d
        err[k] = {"declared": p[k], "true": true[k], "abs": d}
    for k in ("I_x_kgm2", "I_y_kgm2", "I_z_kgm2"):
        f = float(rng.uniform(-0.05, 0.05))
        true[k] = p[k] * (1 + f)
        err[k] = {"declared": p[k], "true": true[k], "rel": f}
    return true, err


# The seat values the errors above perturb, as a range would state them: the
# declared value with the sd of the error's distribution (uniform over the
# tolerance: half-width / sqrt(3)).
def seat_tolerances(p):
    tol = {}
    for k in ("m_pilot_kg", "m_seat_kg"):
        tol[k] = 0.02 * p[k] / math.sqrt(3)
    for k in ("x_mc_m", "z_mc_m"):
        tol[k] = 0.01 / math.sqrt(3)
    for k in ("I_x_kgm2", "I_y_kgm2", "I_z_kgm2"):
        tol[k] = 0.05 * p[k] / math.sqrt(3)
    return tol


def write_seat(path, p, with_sd):
    if not with_sd:
        shutil.copyfile(SEAT, path)
        return
    with open(SEAT) as f:
        doc = yaml.safe_load(f)
    for k, sd in seat_tolerances(p).items():
        entry = doc["parameters"][k]
        entry["sd"] = float("%.6g" % sd)
        entry["source"] = entry["source"] + "; sd: the range's stated tolerance"
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)


def camera_px(x, z):
    # camera 40 m to the pilot's left (+y), looking -y at (4, 12); world +x to image left
    fx = fy = 1450.0
    cx, cy = 640.0, 360.0
    D = 40.0
    return cx - fx * (x - 4.0) / D, cy - fy * (z - 12.0) / D


def case_yaml(name):
    survey = []
    for nm, x, z in (("P1", -6.0, 0.0), ("P2", 14.0, 0.0), ("P3", -6.0, 30.0), ("P4", 14.0, 30.0)):
        u, v = camera_px(x, z)
        survey.append({"name": nm, "x_m": x, "z_m": z, "radius_m": 0.35,
                       "u_px": round(u, 1), "v_px": round(v, 1)})
    return {
        "format": "ejectid-case/1",
        "id": name,
        "seat": "seat.yaml",
        "film": {"file": "film.mkv", "fps": FPS, "ignition_frame": 0.0},
        "camera": {"fx": 1450.0, "fy": 1450.0, "cx": 640.0, "cy": 360.0},
        "survey": survey,
        "targets": [
            {"name": "head", "x_es_m": 0.10, "y_es_m": 0.30, "z_es_m": 0.95, "radius_m": 0.06},
            {"name": "base", "x_es_m": 0.35, "y_es_m": 0.30, "z_es_m": 0.05, "radius_m": 0.06},
        ],
        "flight": {"speed_mps": 0.0, "alpha_deg": 0.0, "pitch_deg": 0.0, "bank_deg": 0.0,
                   "altitude_m": 2.6, "wind_mps": 0.0},
    }


def ou_noise(rng, n, dt, tau, sigma):
    a = math.exp(-dt / tau)
    e = np.zeros(n)
    e[0] = rng.normal(0, sigma)
    for i in range(1, n):
        e[i] = a * e[i - 1] + rng.normal(0, sigma * math.sqrt(1 - a * a))
    return e


def make_record(out, name, seed, effect, fixed_forms, random_forms, errors_on, correlated,
                seat_sd=False):
    rng = np.random.default_rng(seed)
    doc, p = ss.load_seat(SEAT)
    forms, fp, shape = draw_forms(rng, fixed_forms, random_forms)
    ptrue, err = seat_errors(rng, p, errors_on)
    eff = dict(EFFECTS[effect][0]) if effect else {}
    cfg = ss.Config(ss.Seat(doc, ptrue), forms=forms, form_params=fp, effects=eff,
                    aero_shape=shape)
    cfg.declared_r0 = np.array([p["x_mc_m"], 0.0, p["z_mc_m"]])
    sim = ss.simulate(cfg, t_end=T_REC + T_FILM_AFTER + 0.01)
    library_value = library_equivalent(effect, cfg)
    n = int(round(T_REC * FPS)) + 1
    t_rec = np.arange(n) / FPS
    samp = sim.sample(np.clip(true_time(effect, t_rec), 0.0, None))
    x, z, th = samp[:, 0], samp[:, 2], np.degrees(samp[:, 3])
    nx = rng.normal(0, SIG_XZ, n)
    nz = rng.normal(0, SIG_XZ, n)
    nt = rng.normal(0, SIG_TH, n)
    sx, st = SIG_XZ, SIG_TH
    if correlated:
        nx += ou_noise(rng, n, 1 / FPS, 0.2, 0.005)
        nz += ou_noise(rng, n, 1 / FPS, 0.2, 0.005)
        nt += ou_noise(rng, n, 1 / FPS, 0.2, 0.15)
        sx = math.hypot(SIG_XZ, 0.005)
        st = math.hypot(SIG_TH, 0.15)
    rdir = os.path.join(out, name)
    for sub in ("case", "truth"):
        os.makedirs(os.path.join(rdir, sub), exist_ok=True)
    with open(os.path.join(rdir, "case", "case.yaml"), "w") as f:
        yaml.safe_dump(case_yaml(name), f, sort_keys=False)
    write_seat(os.path.join(rdir, "case", "seat.yaml"), p, seat_sd)
    with open(os.path.join(rdir, "digitised.csv"), "w") as f:
        f.write("# ejectid-digitised/1\n# case: %s\n" % name)
        f.write("t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status\n")
        for i in range(n):
            f.write("%.4f,%.5f,%.5f,%.3f,%.4f,%.4f,%.3f,ok\n" % (
                t_rec[i], x[i] + nx[i], z[i] + nz[i], th[i] + nt[i], sx, sx, st))
    try:
        rev = subprocess.run(["git", "-C", HERE, "rev-parse", "HEAD"], capture_output=True,
                             text=True).stdout.strip()
    except OSError:
        rev = ""
    truth = {
        "format": "ejectid-oracle-truth/1",
        "name": name, "seed": seed, "oracle_commit": rev,
        "effect": None if not effect else {
            "id": effect, "value": EFFECTS[effect][1], "unit": EFFECTS[effect][2],
            "library_parameter": LIB_PARAM[effect], "library_value": library_value,
            "oracle_setting": EFFECTS[effect][0], "words": EFFECTS[effect][3]},
        "forms": forms, "form_params": fp,
        "aero_shape": shape, "seat_errors": err,
        "noise": {"white_xz_m": SIG_XZ, "white_theta_deg": SIG_TH, "correlated": bool(correlated)},
        "events": sim.events_log,
        "rail_friction_share_of_T_I": sim.rail_friction_share() if effect == "rail_friction" else 0.0,
        "true_trajectory_every_10ms": [
            [float(a), float(b), float(c)] for a, b, c in
            zip(t_rec[::5], x[::5], th[::5])],
    }
    with open(os.path.join(rdir, "truth", "truth.json"), "w") as f:
        json.dump(truth, f, indent=1, default=float)
    write_pose(os.path.join(rdir, "truth"), sim, cfg, effect)
    return truth


# The run's clock from the film's, and back: what a time-scale or
# time-offset effect does to the recorded times.
def true_time(effect, t_film):
    if effect == "time_scale":
        return t_film / (1 + EFFECTS[effect][1])
    if effect == "time_offset":
        return t_film - EFFECTS[effect][1]
    return t_film


def film_time(effect, t_true):
    if effect == "time_scale":
        return t_true * (1 + EFFECTS[effect][1])
    if effect == "time_offset":
        return t_true + EFFECTS[effect][1]
    return t_true


# truth/traj.csv (C and the seat's pose every 1 ms of film time, noise-free)
# and truth/events.json (when the catapult gases, flame, parachutes and
# headrest show, in film time): what tests/oracle/film/render_film.py draws.
def write_pose(tdir, sim, cfg, effect):
    t_film = np.arange(int(round((T_REC + T_FILM_AFTER) * 1000)) + 1) / 1000.0
    pose = sim.sample_pose(np.clip(true_time(effect, t_film), 0.0, None))
    with open(os.path.join(tdir, "traj.csv"), "w") as f:
        f.write("t_s,x_m,y_m,z_m,theta_deg,roll_deg,yaw_deg,qw,qx,qy,qz\n")
        for t, r in zip(t_film, pose):
            f.write("%.4f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f,%.9f,%.9f,%.9f,%.9f\n" % (
                t, r[0], r[1], r[2], math.degrees(r[3]), math.degrees(r[4]), math.degrees(r[5]), *r[6:]))
    p = sim.p
    ev = {"rocket_on": p["t_I_s"], "rocket_off": p["t_I_s"] + p["t_II_s"], "headrest_jettison": p["t_hr_s"]}
    if "t_exit" in sim.events_log:
        ev["rail_exit"] = sim.events_log["t_exit"]
    if sim.t_release is not None:
        ev["drogues_deploy"] = sim.t_release + cfg.fp["chute_lag_s"] + cfg.eff["chute_delay_s"]
    ev = {k: film_time(effect, float(v)) for k, v in ev.items()}
    with open(os.path.join(tdir, "events.json"), "w") as f:
        json.dump(ev, f, indent=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--nulls", type=int, default=3)
    ap.add_argument("--effects", default=",".join(EFFECTS))
    ap.add_argument("--form", action="append", default=[],
                    help="'random' (draw every form per record) or NAME=VALUE (fix one)")
    ap.add_argument("--no-seat-errors", action="store_true")
    ap.add_argument("--seat-sd", action="store_true",
                    help="state the seat errors' tolerances in seat.yaml as {value, sd}")
    ap.add_argument("--correlated", action="store_true")
    a = ap.parse_args(argv)
    random_forms = "random" in a.form
    fixed = {}
    for f in a.form:
        if f == "random":
            continue
        k, v = f.split("=", 1)
        if k not in ss.FORMS or v not in ss.FORMS[k]:
            ap.error("unknown form %s (choices: %s)" % (f, ss.FORMS.get(k)))
        fixed[k] = v
    effects = [e for e in a.effects.split(",") if e]
    for e in effects:
        if e not in EFFECTS:
            ap.error("unknown effect %s" % e)
    jobs = [("null-%02d" % i, None) for i in range(a.nulls)] + [(e, e) for e in effects]
    os.makedirs(a.out, exist_ok=True)
    for i, (name, eff) in enumerate(jobs):
        seed = a.seed * 1000 + i
        tr = make_record(a.out, name, seed, eff, fixed, random_forms,
                         not a.no_seat_errors, a.correlated, a.seat_sd)
        print("%-18s seed %d forms %s" % (name, seed,
              ",".join("%s=%s" % kv for kv in tr["forms"].items() if ss.NOMINAL_FORMS[kv[0]] != kv[1])))


if __name__ == "__main__":
    main()

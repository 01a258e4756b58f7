#!/usr/bin/python3
"""Compare the oracle with `ejectid simulate` (black box) on the same seat numbers.

  compare.py [--ejectid PATH] [--variants]

1. nominal oracle vs ejectid simulate (0-0, k36dm.yaml): x, z, pitch at 0.1 s
   steps to 1.5 s and the rail-exit state;
2. with --variants: every form variant of the oracle against the oracle's
   nominal (max |difference| over 0-1.5 s and at 1.5 s), "the differences
   the fit must absorb".
Prints markdown.
"""

import argparse
import csv
import io
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import seatsim as ss  # noqa: E402
import make_suite as ms  # noqa: E402

SEAT = os.path.join(HERE, "..", "..", "model", "seats", "k36dm.yaml")
TS = np.round(np.arange(0.0, 1.5001, 0.1), 3)


def oracle(forms=None, fp=None, shape=None, effects=None, ts=TS):
    doc, p = ss.load_seat(SEAT)
    cfg = ss.Config(ss.Seat(doc, p), forms=forms, form_params=fp, effects=effects,
                    aero_shape=shape)
    sim = ss.simulate(cfg, t_end=float(ts[-1]) + 0.01)
    s = sim.sample(ts)
    return {"t": ts, "x": s[:, 0], "z": s[:, 2], "th": np.degrees(s[:, 3])}, sim.events_log


def ejectid_sim(ejectid, workdir):
    """Runs the tool's simulate (black box) on the seat file and a 0-0 case like
    the records'; returns (trajectory columns, events)."""
    import yaml
    case = os.path.join(workdir, "case")
    os.makedirs(case, exist_ok=True)
    with open(os.path.join(case, "case.yaml"), "w") as f:
        yaml.safe_dump(ms.case_yaml("compare"), f, sort_keys=False)
    import shutil
    shutil.copyfile(SEAT, os.path.join(case, "seat.yaml"))
    out = os.path.join(workdir, "ejectid_sim")
    cmd = [ejectid, "simulate", "--case", case, "--seat", SEAT, "--t-end", "1.6",
           "--dt", "0.001", "--out", out, "--force"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("ejectid simulate failed: %s\n%s" % (" ".join(cmd), r.stderr))
    cols = read_csv(os.path.join(out, "trajectory.csv"))
    ev = {}
    for line in open(os.path.join(out, "events.csv")).read().split()[1:]:
        k, v = line.split(",")
        ev[k] = float(v)
    return cols, ev


def read_csv(path):
    rows = [l for l in open(path) if not l.startswith("#")]
    rd = csv.DictReader(io.StringIO("".join(rows)))
    cols = {}
    for row in rd:
        for k, v in row.items():
            try:
                cols.setdefault(k, []).append(float(v))
            except (TypeError, ValueError):
                cols.setdefault(k, []).append(float("nan"))
    return {k: np.array(v) for k, v in cols.items()}


def interp(cols, tkey, key, ts):
    return np.interp(ts, cols[tkey], cols[key])


def table_vs(ref, other, title):
    lines = ["#### " + title, "", "| t s | dx m | dz m | dpitch deg |", "|---|---|---|---|"]
    for i, t in enumerate(ref["t"]):
        lines.append("| %.1f | %+.3f | %+.3f | %+.2f |" % (
            t, other["x"][i] - ref["x"][i], other["z"][i] - ref["z"][i], other["th"][i] - ref["th"][i]))
    return "\n".join(lines)


def variants():
    """(label, forms, form_params, shape) for one variant of each form at a time."""
    rng = np.random.default_rng(7)
    out = []
    for k, opts in ss.FORMS.items():
        for v in opts[1:]:
            forms = dict(ss.NOMINAL_FORMS)
            forms[k] = v
            f2, fp, shape = ms.draw_forms(rng, forms, False)
            if k != "catapult_rise":
                fp["catapult_rise_s"] = 0.015
            out.append(("%s=%s" % (k, v), forms, fp, shape))
    return out


def variant_table(ts_fine):
    nom, ev0 = oracle(ts=ts_fine)
    lines = ["| variant | max abs dx m | max abs dz m | max abs dpitch deg | dpitch at 1.5 s | exit t ms | exit speed m/s | exit pitch rate deg/s |",
             "|---|---|---|---|---|---|---|---|",
             "| nominal | 0 | 0 | 0 | 0 | %.1f | %.2f | %.1f |" % (
                 1e3 * ev0["t_exit"], ev0["exit_speed"], ev0["exit_pitch_rate_dps"])]
    for label, forms, fp, shape in variants():
        o, ev = oracle(forms, fp, shape, ts=ts_fine)
        dx = np.max(np.abs(o["x"] - nom["x"]))
        dz = np.max(np.abs(o["z"] - nom["z"]))
        dt = np.max(np.abs(o["th"] - nom["th"]))
        extra = ""
        if "catapult_rise_s" in fp and label.startswith("catapult_rise"):
            extra = " (rise %.0f ms)" % (1e3 * fp["catapult_rise_s"])
        if label.startswith("chute_lag"):
            extra = " (lag %.0f ms)" % (1e3 * fp["chute_lag_s"])
        if label.startswith("chute_law=time"):
            extra = " (fill %.2f s)" % fp["chute_fill_time_s"]
        lines.append("| %s%s | %.3f | %.3f | %.2f | %+.2f | %.1f | %.2f | %.1f |" % (
            label, extra, dx, dz, dt, o["th"][-1] - nom["th"][-1], 1e3 * ev["t_exit"],
            ev["exit_speed"], ev["exit_pitch_rate_dps"]))
        print(lines[-1], flush=True)
    # seat-value errors at their tolerance limits
    doc, p = ss.load_seat(SEAT)
    for k, d in (("m_pilot_kg", 0.02), ("m_seat_kg", 0.02), ("x_mc_m", 0.01), ("z_mc_m", 0.01),
                 ("I_y_kgm2", 0.05)):
        p2 = dict(p)
        p2[k] = p[k] * (1 + d) if k.endswith("kg") or k.startswith("I_") else p[k] + d
        cfg = ss.Config(ss.Seat(doc, p2))
        cfg.declared_r0 = np.array([p["x_mc_m"], 0.0, p["z_mc_m"]])
        sim = ss.simulate(cfg, t_end=float(ts_fine[-1]) + 0.01)
        s = sim.sample(ts_fine)
        ev = sim.events_log
        o = {"x": s[:, 0], "z": s[:, 2], "th": np.degrees(s[:, 3])}
        lines.append("| seat %s %s | %.3f | %.3f | %.2f | %+.2f | %.1f | %.2f | %.1f |" % (
            k, ("+%g %%" % (100 * d)) if (k.endswith("kg") or k.startswith("I_")) else "+1 cm",
            np.max(np.abs(o["x"] - nom["x"])), np.max(np.abs(o["z"] - nom["z"])),
            np.max(np.abs(o["th"] - nom["th"])), o["th"][-1] - nom["th"][-1],
            1e3 * ev["t_exit"], ev["exit_speed"], ev["exit_pitch_rate_dps"]))
        print(lines[-1], flush=True)
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--ejectid", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "ejectid"))
    ap.add_argument("--variants", action="store_true")
    a = ap.parse_args(argv)
    nom, ev = oracle()
    print("### Oracle nominal, 0-0, k36dm.yaml\n")
    print("rail exit: t %.1f ms, speed %.2f m/s, pitch %.2f deg, pitch rate %.1f deg/s; "
          "phase II from %.1f ms; parachutes released %.1f ms\n" % (
              1e3 * ev["t_exit"], ev["exit_speed"], ev["exit_pitch_deg"],
              ev["exit_pitch_rate_dps"], 1e3 * ev["t_phase2"], 1e3 * ev["t_release"]))
    if a.ejectid:
        tmp = tempfile.mkdtemp(prefix="oracle_compare_")
        cols, eev = ejectid_sim(a.ejectid, tmp)
        tk = "t_s"
        te = eev["rail_exit"]
        tt = cols["t_s"]
        i = int(np.searchsorted(tt, te))
        # exit state from the tool's samples: linear extrapolation of the last
        # two samples before exit (its vx, vz columns at the sample before)
        vx = np.interp(te, tt, cols["vx_mps"])
        vz = np.interp(te, tt, cols["vz_mps"])
        th = cols["theta_deg"]
        qd = (th[i - 1] - th[i - 2]) / (tt[i - 1] - tt[i - 2])
        qa = (th[i + 2] - th[i + 1]) / (tt[i + 2] - tt[i + 1])
        print("ejectid simulate events: " + ", ".join("%s %.6f" % kv for kv in eev.items()))
        print("\nrail exit: oracle t %.4f s, speed %.3f m/s, pitch rate %.1f deg/s | ejectid t %.4f s, "
              "speed %.3f m/s, pitch rate %.1f deg/s (just before) / %.1f (just after)\n" % (
                  ev["t_exit"], ev["exit_speed"], ev["exit_pitch_rate_dps"], te,
                  math.hypot(vx, vz), qd, qa))
        other = {"t": TS, "x": interp(cols, tk, "x_m", TS), "z": interp(cols, tk, "z_m", TS),
                 "th": interp(cols, tk, "theta_deg", TS)}
        print("| t s | oracle x | ejectid x | oracle z | ejectid z | oracle pitch | ejectid pitch | dx | dz | dpitch |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for i, t in enumerate(TS):
            print("| %.1f | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f | %+.3f | %+.3f | %+.2f |" % (
                t, nom["x"][i], other["x"][i], nom["z"][i], other["z"][i], nom["th"][i],
                other["th"][i], other["x"][i] - nom["x"][i], other["z"][i] - nom["z"][i],
                other["th"][i] - nom["th"][i]))
        print()
    if a.variants:
        print("### Form variants against the oracle's nominal (0-1.5 s, 2 ms grid)\n")
        variant_table(np.round(np.arange(0, 1.5001, 0.002), 4))


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""A plausible 0-0 ejection trajectory for render_film.py.

    make_traj.py OUT.csv [--ejectid PATH] [--t-end 1.6] [--fallback]

First choice: the black box `ejectid simulate --altitude 2.6 --out DIR`
(its trajectory.csv has t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,...);
its rows are copied as t_s,x_m,y_m,z_m,theta_deg,roll_deg,yaw_deg and its
events.csv becomes events.json beside OUT.csv (rail exit, rocket burn) so
the renderer knows when to draw the catapult gases and the rocket flame.

Fallback (no ejectid, or --fallback): a simple path, not the project's
model: rails 1.045 m tilted 16 deg aft, constant acceleration to 15 m/s
exit; then a rocket 0.16-0.56 s along the seat's back (z_es) giving ~38
m/s^2 net; gravity and a quadratic drag; the seat pitches forward (theta
decreasing) from the rail exit at a rate that builds to ~-75 deg/s.
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np


def wrap(a):
    return (a + 180.0) % 360.0 - 180.0


def fallback(t_end, dt=0.001):
    phi = math.radians(16.0)
    L, v_exit = 1.045, 15.0
    a_rail = v_exit ** 2 / (2 * L)
    t_rail = v_exit / a_rail
    g = 9.80665
    rows = []
    ez_rest = np.array([-math.sin(phi), math.cos(phi)])
    x = np.zeros(2)
    v = np.zeros(2)
    th = 16.0
    q = 0.0  # pitch rate, deg/s
    t = 0.0
    while t <= t_end + 1e-9:
        rows.append((t, x[0], x[1], th))
        if t < t_rail:
            s = 0.5 * a_rail * (t + dt) ** 2
            x = ez_rest * min(s, L)
            v = ez_rest * a_rail * (t + dt)
        else:
            thr = math.radians(th)
            ez = np.array([-math.sin(thr), math.cos(thr)])
            acc = np.array([0.0, -g])
            if 0.16 <= t <= 0.56:
                acc += ez * 42.0
            sp = np.linalg.norm(v)
            acc -= 0.0045 * sp * v
            v = v + acc * dt
            x = x + v * dt
            q += (-75.0 - q) * dt / 0.15
            th += q * dt
        t += dt
    ev = {"rail_exit": t_rail, "rocket_on": 0.16, "rocket_off": 0.56, "drogues_deploy": 0.15,
          "headrest_jettison": 1.0, "source": "make_traj.py fallback"}
    return rows, ev


def from_ejectid(exe, t_end):
    d = tempfile.mkdtemp(prefix="mk_traj_")
    try:
        cmd = [exe, "simulate", "--altitude", "2.6", "--t-end", f"{t_end}", "--dt", "0.001",
               "--out", os.path.join(d, "sim")]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"ejectid simulate failed ({r.returncode}): {r.stderr.strip()}", file=sys.stderr)
            return None, None
        rows = []
        with open(os.path.join(d, "sim", "trajectory.csv")) as fh:
            for rec in csv.DictReader(fh):
                if rec.get("theta_deg", "") == "":
                    continue
                phi, psi = float(rec.get("phi_deg") or 0), float(rec.get("psi_deg") or 0)
                # ejectid's phi/psi are ZYX Euler angles whose pitch is kept in
                # [-90, 90]: past vertical they read (180, 180). With the
                # unwrapped projected pitch of theta_deg the same attitude is
                # (phi - 180, psi - 180).
                if abs(wrap(phi)) > 90 and abs(wrap(psi)) > 90:
                    phi, psi = wrap(phi - 180), wrap(psi - 180)
                rows.append((float(rec["t_s"]), float(rec["x_m"]), float(rec["z_m"]), float(rec["theta_deg"]),
                             float(rec.get("y_m") or 0), phi, psi))
        ev = {"source": " ".join(cmd)}
        raw = {}
        evf = os.path.join(d, "sim", "events.csv")
        if os.path.exists(evf):
            with open(evf) as fh:
                for rec in csv.DictReader(fh):
                    raw[rec["event"]] = float(rec["t_s"])
        ev["ejectid_events"] = raw

        def pick(*keys):
            for k, v in raw.items():
                if all(s in k.lower() for s in keys):
                    return v
            return None
        ev["rail_exit"] = raw.get("rail_exit") or pick("rail") or 0.14
        # the second stage (the rocket) burns from the first stage's burnout
        # to its own
        ev["rocket_on"] = raw.get("stage1_burnout") or ev["rail_exit"] + 0.02
        ev["rocket_off"] = raw.get("stage2_burnout") or ev["rocket_on"] + 0.4
        for k_in, k_out in (("parachutes_deploy", "drogues_deploy"), ("headrest_jettison", "headrest_jettison")):
            if k_in in raw:
                ev[k_out] = raw[k_in]
        return rows, ev
    finally:
        shutil.rmtree(d, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--ejectid", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "build", "ejectid"))
    ap.add_argument("--t-end", type=float, default=1.6)
    ap.add_argument("--fallback", action="store_true")
    a = ap.parse_args()
    rows = ev = None
    if not a.fallback and os.access(a.ejectid, os.X_OK):
        rows, ev = from_ejectid(a.ejectid, a.t_end)
    if rows is None:
        print("using the fallback ballistic-plus-rotation path", file=sys.stderr)
        rows, ev = fallback(a.t_end)
        rows = [r + (0.0, 0.0, 0.0) for r in rows]
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as fh:
        fh.write("t_s,x_m,z_m,theta_deg,y_m,roll_deg,yaw_deg\n")
        for r in rows:
            fh.write(f"{r[0]:.4f},{r[1]:.5f},{r[2]:.5f},{r[3]:.4f},{r[4]:.5f},{r[5]:.4f},{r[6]:.4f}\n")
    with open(os.path.join(os.path.dirname(os.path.abspath(a.out)), "events.json"), "w") as fh:
        json.dump(ev, fh, indent=1)
    zs = [r[2] for r in rows]
    print(f"wrote {a.out}: {len(rows)} rows, t {rows[0][0]}..{rows[-1][0]} s, z max {max(zs):.1f} m, "
          f"x {min(r[1] for r in rows):.1f}..{max(r[1] for r in rows):.1f} m, "
          f"theta {rows[-1][3]:.0f} deg at the end; events {ev}")


if __name__ == "__main__":
    main()

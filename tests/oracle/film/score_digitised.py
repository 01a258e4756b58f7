#!/usr/bin/python3
"""Score a digitised trajectory (ejectid-digitised/1 CSV) against a film's truth.

    score_digitised.py TRUTH_DIR DIGITISED.csv [--json OUT.json] [--aims range-b]

TRUTH_DIR is the `truth/` folder render_film.py writes beside the case.
Each digitised row is matched to the frame whose mid-exposure time is
nearest (t = (frame - ignition_frame) / fps; a row more than 0.3 frame
from every frame is 'unmatched'). Reported:

  - C RMS error in x and z (m), pitch RMS (deg; differences wrapped to
    +-180, and the number of rows whose raw difference is off by a turn),
    bias and worst of each;
  - fraction of the frames with the seat's targets in view (at least two
    seat targets visible in the truth) that were measured;
  - normalised error std per channel: std((meas - truth) / sigma);
  - frames more than 1 m off (|C error|);
  - per-target pixel errors when the CSV carries <target>_u_px/_v_px
    columns (a reader may add them; the spec allows extra columns).

With --aims range-b it says pass/fail on the aims for that style: C within
1 cm RMS (each of x, z), pitch within 0.3 deg RMS, >= 95 % frames measured,
normalised error std 1 +- 0.3 (each channel), no frame > 1 m off.
Exit status 0 when the aims pass (or none were asked), 1 when they fail,
2 on bad input.
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

AIMS = {
    "range-b": dict(rms_x_m=0.01, rms_z_m=0.01, rms_theta_deg=0.3, measured_frac=0.95,
                    nstd_lo=0.7, nstd_hi=1.3, max_far=0),
}
AIMS["range-c"] = AIMS["range-b"]


def read_csv_comments(path):
    with open(path) as fh:
        lines = [l for l in fh if l.strip() and not l.lstrip().startswith("#")]
    return list(csv.DictReader(lines))


def fnum(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("truth_dir")
    ap.add_argument("digitised")
    ap.add_argument("--json", default=None)
    ap.add_argument("--aims", default=None, choices=sorted(AIMS))
    ap.add_argument("--min-visible", type=int, default=2,
                    help="seat targets that must be visible for a frame to count as 'in view'")
    a = ap.parse_args()

    try:
        with open(os.path.join(a.truth_dir, "render.json")) as fh:
            info = json.load(fh)
        truth = read_csv_comments(os.path.join(a.truth_dir, "trajectory.csv"))
        tgt = read_csv_comments(os.path.join(a.truth_dir, "targets.csv"))
        dig = read_csv_comments(a.digitised)
    except (OSError, ValueError) as e:
        print(f"score_digitised: {e}", file=sys.stderr)
        return 2
    fps, ign = float(info["fps"]), float(info["ignition_frame"])
    tf = {int(r["frame"]): r for r in truth}
    in_view = {f for f, r in tf.items() if int(r["n_seat_targets_visible"]) >= a.min_visible}
    tpx = {}
    for r in tgt:
        if r["kind"] == "seat":
            tpx[(int(r["frame"]), r["target"])] = (float(r["u_px"]), float(r["v_px"]), int(r["visible"]))

    need = ["t_s", "x_m", "z_m", "theta_deg"]
    if dig and any(k not in dig[0] for k in need):
        print(f"score_digitised: {a.digitised}: needs columns {need}, has {list(dig[0])}", file=sys.stderr)
        return 2
    rows, unmatched, dup = [], 0, 0
    seen = set()
    for r in dig:
        t = fnum(r["t_s"])
        fr = int(round(t * fps + ign))
        if fr not in tf or abs((fr - ign) / fps - t) > 0.3 / fps:
            unmatched += 1
            continue
        if fr in seen:
            dup += 1
            continue
        seen.add(fr)
        T = tf[fr]
        dx = fnum(r["x_m"]) - float(T["x_m"])
        dz = fnum(r["z_m"]) - float(T["z_m"])
        draw = fnum(r["theta_deg"]) - float(T["theta_deg"])
        dth = (draw + 180.0) % 360.0 - 180.0
        rows.append(dict(frame=fr, dx=dx, dz=dz, dth=dth, turn=abs(draw) > 180.0,
                         sx=fnum(r.get("sigma_x_m")), sz=fnum(r.get("sigma_z_m")),
                         sth=fnum(r.get("sigma_theta_deg")), status=r.get("status", ""), raw=r,
                         in_view=fr in in_view))
    res = dict(truth_dir=os.path.abspath(a.truth_dir), digitised=os.path.abspath(a.digitised),
               rows=len(dig), matched=len(rows), unmatched=unmatched, duplicates=dup,
               frames=len(tf), frames_in_view=len(in_view))
    measured_in_view = sum(1 for r in rows if r["in_view"])
    res["measured_frac"] = measured_in_view / len(in_view) if in_view else float("nan")
    res["measured_outside_view"] = sum(1 for r in rows if not r["in_view"])
    res["status"] = {}
    for r in rows:
        res["status"][r["status"]] = res["status"].get(r["status"], 0) + 1
    if rows:
        dx = np.array([r["dx"] for r in rows])
        dz = np.array([r["dz"] for r in rows])
        dth = np.array([r["dth"] for r in rows])

        def stats(d):
            d = d[np.isfinite(d)]
            if not len(d):
                return dict(rms=float("nan"), bias=float("nan"), worst=float("nan"), n=0)
            return dict(rms=float(np.sqrt(np.mean(d * d))), bias=float(np.mean(d)),
                        worst=float(np.max(np.abs(d))), n=int(len(d)))

        res["x_m"], res["z_m"], res["theta_deg"] = stats(dx), stats(dz), stats(dth)
        res["theta_off_by_turns"] = int(sum(r["turn"] for r in rows))
        dC = np.hypot(dx, dz)
        far = [r["frame"] for r, d in zip(rows, dC) if not d <= 1.0]
        res["frames_over_1m"] = len(far)
        res["frames_over_1m_list"] = far[:50]
        nstd = {}
        for key, dk, sk in (("x_m", "dx", "sx"), ("z_m", "dz", "sz"), ("theta_deg", "dth", "sth")):
            e = np.array([r[dk] / r[sk] for r in rows if r[sk] > 0 and math.isfinite(r[sk])])
            nstd[key] = dict(std=float(np.std(e)) if len(e) > 1 else float("nan"),
                             mean=float(np.mean(e)) if len(e) else float("nan"), n=int(len(e)),
                             frac_within_2=float(np.mean(np.abs(e) < 2)) if len(e) else float("nan"))
        res["normalised"] = nstd
        # per-target pixels, if the digitiser wrote them
        px = {}
        cols = rows[0]["raw"].keys()
        names = sorted({k[1] for k in tpx})
        for n in names:
            for cu, cv in ((f"{n}_u_px", f"{n}_v_px"), (f"u_{n}_px", f"v_{n}_px"), (f"{n}_u", f"{n}_v")):
                if cu in cols and cv in cols:
                    e = []
                    for r in rows:
                        tr = tpx.get((r["frame"], n))
                        mu, mv = fnum(r["raw"][cu]), fnum(r["raw"][cv])
                        if tr and math.isfinite(mu) and math.isfinite(mv):
                            e.append((mu - tr[0], mv - tr[1]))
                    if e:
                        e = np.array(e)
                        px[n] = dict(n=len(e), rms_u=float(np.sqrt(np.mean(e[:, 0] ** 2))),
                                     rms_v=float(np.sqrt(np.mean(e[:, 1] ** 2))),
                                     bias_u=float(e[:, 0].mean()), bias_v=float(e[:, 1].mean()))
                    break
        if px:
            res["target_pixels"] = px
    # report
    print(f"digitised rows {res['rows']}: matched {res['matched']}, unmatched {unmatched}, duplicates {dup}")
    print(f"frames {res['frames']}, with >= {a.min_visible} seat targets in view {res['frames_in_view']}; "
          f"measured {measured_in_view} of them ({100 * res['measured_frac']:.1f} %), "
          f"{res['measured_outside_view']} outside; status {res['status']}")
    if rows:
        for k, unit in (("x_m", "m"), ("z_m", "m"), ("theta_deg", "deg")):
            s = res[k]
            ns = res["normalised"][k]
            print(f"  {k:10s} RMS {s['rms']:.4f} {unit}  bias {s['bias']:+.4f}  worst {s['worst']:.4f}   "
                  f"normalised std {ns['std']:.2f} (mean {ns['mean']:+.2f}, n {ns['n']})")
        print(f"  frames > 1 m off: {res['frames_over_1m']}  pitch off by a turn: {res['theta_off_by_turns']}")
        for n, p in res.get("target_pixels", {}).items():
            print(f"  target {n}: pixel RMS u {p['rms_u']:.3f} v {p['rms_v']:.3f} px "
                  f"(bias {p['bias_u']:+.3f}, {p['bias_v']:+.3f}; n {p['n']})")
    rc = 0
    if a.aims:
        A = AIMS[a.aims]
        checks = []
        ok = bool(rows)
        def chk(name, cond, val):
            checks.append(dict(aim=name, ok=bool(cond), value=val))
        if rows:
            chk("C x RMS <= 1 cm", res["x_m"]["rms"] <= A["rms_x_m"], res["x_m"]["rms"])
            chk("C z RMS <= 1 cm", res["z_m"]["rms"] <= A["rms_z_m"], res["z_m"]["rms"])
            chk("pitch RMS <= 0.3 deg", res["theta_deg"]["rms"] <= A["rms_theta_deg"], res["theta_deg"]["rms"])
            for k in ("x_m", "z_m", "theta_deg"):
                s = res["normalised"][k]["std"]
                chk(f"normalised std {k} in [0.7, 1.3]", A["nstd_lo"] <= s <= A["nstd_hi"], s)
            chk("no frame > 1 m off", res["frames_over_1m"] <= A["max_far"], res["frames_over_1m"])
        chk(">= 95 % of in-view frames measured", res["measured_frac"] >= A["measured_frac"], res["measured_frac"])
        res["aims"] = checks
        for c in checks:
            print(f"  [{'pass' if c['ok'] else 'FAIL'}] {c['aim']}: {c['value']:.4g}")
        rc = 0 if ok and all(c["ok"] for c in checks) else 1
        print("aims " + ("met" if rc == 0 else "NOT met"))
    if a.json:
        for r in rows:
            r.pop("raw", None)
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1, default=float)
    return rc


if __name__ == "__main__":
    sys.exit(main())

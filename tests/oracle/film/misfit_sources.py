#!/usr/bin/python3
"""Where a filmed record's misfit comes from: the model, or the film.

  misfit_sources.py FILMED_SUITE [--fit nominal] [--json OUT]

For each record of a suite that film/render_suite.py filmed and
../run_suite.py identified (OUT/<r>/truth/trajectory.csv, the render's truth
per frame; OUT/<r>/identify/residuals.csv, ejectid's), per channel x, z and
pitch, RMS over the samples the fit used:

  model   the fit's simulated C and pitch minus the truth (mean removed: the
          fit's film offsets take a constant): what the model, forms freed,
          could not follow of the oracle's physics (its form error, and the
          concealed effect where there is one)
  film    the digitised C and pitch minus the truth: the digitiser's error
  slow    the RMS of the film's error over 0.1 s blocks (block means, the
          overall mean removed): the part that does not average out within
          a mismatch window, which first differences do not see
  stated  the median sigma of digitised.csv (the digitiser's own statement)
  used    the median sigma the fit whitened by (stated times its noise scale)
  resid   the fit's residual (digitised minus simulated)

x and z in mm, pitch in degrees.
"""
import argparse
import csv
import json
import os
import sys

import numpy as np

CHANNELS = ("x_m", "z_m", "theta_deg")
UNIT = {"x_m": 1e3, "z_m": 1e3, "theta_deg": 1.0}


def rms(a):
    a = np.asarray(a, float)
    return float(np.sqrt(np.mean(a * a))) if len(a) else float("nan")


def sources(rdir, fit="nominal", block_s=0.1):
    truth = {}
    with open(os.path.join(rdir, "truth", "trajectory.csv")) as f:
        for r in csv.DictReader(f):
            truth[round(float(r["t_s"]), 4)] = {c: float(r[c]) for c in CHANNELS}
    stated = {c: [] for c in CHANNELS}
    dig = os.path.join(rdir, "identify", "digitised.csv")
    with open(dig) as f:
        rows = [line for line in f if not line.startswith("#")]
    for r in csv.DictReader(rows):
        if r.get("status") == "ok":
            stated["x_m"].append(float(r["sigma_x_m"]))
            stated["z_m"].append(float(r["sigma_z_m"]))
            stated["theta_deg"].append(float(r["sigma_theta_deg"]))
    cols = {c: {"t": [], "model": [], "film": [], "resid": [], "used": []} for c in CHANNELS}
    with open(os.path.join(rdir, "identify", "residuals.csv")) as f:
        for r in csv.DictReader(f):
            if r["fit"] != fit:
                continue
            t = round(float(r["t_s"]), 4)
            if t not in truth:
                continue
            c = r["channel"]
            tv = truth[t][c]
            d = cols[c]
            d["t"].append(t)
            d["model"].append(float(r["simulated"]) - tv)
            d["film"].append(float(r["measured"]) - tv)
            d["resid"].append(float(r["residual"]))
            std = float(r["standardised"])
            if std != 0:
                d["used"].append(abs(float(r["residual"]) / std))
    out = {}
    for c in CHANNELS:
        d = {k: np.asarray(v, float) for k, v in cols[c].items()}
        if not len(d["t"]):
            continue
        film = d["film"] - d["film"].mean()
        blocks = np.floor((d["t"] - d["t"].min()) / block_s)
        means = [film[blocks == b].mean() for b in np.unique(blocks)]
        out[c] = {"model": rms(d["model"] - d["model"].mean()), "film": rms(d["film"]), "slow": rms(means),
                  "stated": float(np.median(stated[c])) if stated[c] else float("nan"),
                  "used": float(np.median(d["used"])) if len(d["used"]) else float("nan"),
                  "resid": rms(d["resid"]), "n": int(len(d["t"]))}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("suite")
    ap.add_argument("--fit", default="nominal", help="residuals.csv's fit column (nominal or final)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    names = sorted(d for d in os.listdir(a.suite)
                   if os.path.exists(os.path.join(a.suite, d, "identify", "residuals.csv"))
                   and os.path.exists(os.path.join(a.suite, d, "truth", "trajectory.csv")))
    if not names:
        ap.error("%s: no record with identify/residuals.csv and truth/trajectory.csv" % a.suite)
    keys = ("model", "film", "slow", "stated", "used", "resid")
    print("| record | " + " | ".join("%s %s" % (c.split("_")[0], k) for c in CHANNELS for k in keys) + " |")
    print("|---|" + "---|" * (len(CHANNELS) * len(keys)))
    allr = {}
    for n in names:
        s = sources(os.path.join(a.suite, n), a.fit)
        allr[n] = s
        cells = []
        for c in CHANNELS:
            for k in keys:
                v = s.get(c, {}).get(k, float("nan")) * UNIT[c]
                cells.append("%.2f" % v)
        print("| %s | %s |" % (n, " | ".join(cells)))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(allr, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Fit a stored record from the oracle's film and hold its nominal fit to a misfit.

  fit_recorded.py EJECTID DATA_DIR OUT_DIR --max-xz-mm X --max-pitch-deg T

DATA_DIR holds case.yaml, seat.yaml and digitised.csv (ejectid's digitiser
on a film of the oracle's physics, film/render_suite.py) and the record's
truth.json. Runs `ejectid identify DATA_DIR --digitised DATA_DIR/digitised.csv
--free-forms --no-diagnose` and exits 1 unless the fit converged and left x
and z within X mm RMS and pitch within T deg RMS of the record.
"""
import argparse
import json
import os
import subprocess
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ejectid")
    ap.add_argument("data")
    ap.add_argument("out")
    ap.add_argument("--max-xz-mm", type=float, required=True)
    ap.add_argument("--max-pitch-deg", type=float, required=True)
    a = ap.parse_args(argv)
    cmd = [a.ejectid, "identify", a.data, "--digitised", os.path.join(a.data, "digitised.csv"),
           "--out", a.out, "--force", "--free-forms", "--no-diagnose"]
    rc = subprocess.run(cmd).returncode
    if rc != 0:
        print("ejectid identify exited %d" % rc)
        return 1
    with open(os.path.join(a.out, "report.json")) as f:
        rep = json.load(f)
    fit, rms = rep["fit"], rep["films"][0]["rms"]
    print("fit: %s (%d iterations); RMS x %.2f mm, z %.2f mm, pitch %.3f deg" % (
        fit["message"], fit["iterations"], 1e3 * rms["x_m"], 1e3 * rms["z_m"], rms["theta_deg"]))
    ok = fit.get("converged") is True and 1e3 * max(rms["x_m"], rms["z_m"]) <= a.max_xz_mm \
        and rms["theta_deg"] <= a.max_pitch_deg
    print("PASS" if ok else "FAIL: converged, x and z <= %g mm and pitch <= %g deg asked" % (
        a.max_xz_mm, a.max_pitch_deg))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

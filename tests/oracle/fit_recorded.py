#!/usr/bin/python3
"""Fit a stored record from the oracle's film and hold its fit to a misfit or a naming.

  fit_recorded.py EJECTID DATA_DIR OUT_DIR --max-xz-mm X --max-pitch-deg T
  fit_recorded.py EJECTID DATA_DIR OUT_DIR --names EFFECT

DATA_DIR holds case.yaml, seat.yaml and digitised.csv (ejectid's digitiser
on a film of the oracle's physics, film/render_suite.py) and the record's
truth.json. Runs `ejectid identify DATA_DIR --digitised DATA_DIR/digitised.csv
--free-forms`, with --no-diagnose unless --names is given, and exits 1
unless the fit converged and left x and z within X mm RMS and pitch within
T deg RMS of the record, or unless the diagnosis named EFFECT and no other
("none": named none).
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
    ap.add_argument("--max-xz-mm", type=float)
    ap.add_argument("--max-pitch-deg", type=float)
    ap.add_argument("--names")
    a = ap.parse_args(argv)
    if (a.names is None) == (a.max_xz_mm is None or a.max_pitch_deg is None):
        ap.error("give either --max-xz-mm and --max-pitch-deg, or --names")
    cmd = [a.ejectid, "identify", a.data, "--digitised", os.path.join(a.data, "digitised.csv"),
           "--out", a.out, "--force", "--free-forms"] + (["--no-diagnose"] if a.names is None else [])
    rc = subprocess.run(cmd).returncode
    if rc != 0:
        print("ejectid identify exited %d" % rc)
        return 1
    with open(os.path.join(a.out, "report.json")) as f:
        rep = json.load(f)
    if a.names is not None:
        named = [e["id"] for e in rep["diagnosis"].get("effects_added", [])]
        print("diagnosis: %s, named %s\n%s" % (rep["diagnosis"]["outcome"], named or "none",
                                               rep["diagnosis"]["verdict"]))
        ok = named == ([] if a.names == "none" else [a.names])
        print("PASS" if ok else "FAIL: %s named, and no other, asked" % a.names)
        return 0 if ok else 1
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

#!/usr/bin/python3
"""Film every record of an oracle suite: the oracle's physics, another range's camera.

  render_suite.py SUITE OUT [--style range-b] [--jobs 2] [--records a,b,...] [--set KEY=JSON ...]

SUITE is what ../make_suite.py wrote. For each record SUITE/<r>/ with
truth/traj.csv (the oracle's noise-free pose every 1 ms of film time) this
renders OUT/<r>/case/film.avi with render_film.py, so that the film carries
the record's physics, forms, seat errors and concealed effect, and writes:

  OUT/<r>/case/case.yaml  render_film.py's (film, camera, survey, targets),
                          with the record's seat (seat: seat.yaml) and flight
  OUT/<r>/case/seat.yaml  the record's declared seat, as on the digitised level
  OUT/<r>/truth/          render_film.py's truth (trajectory.csv, targets.csv,
                          camera.json, render.json) and the record's truth.json

There is no digitised.csv: `run_suite.py OUT` then has `ejectid identify`
digitise each film itself. The film's seed is the record's (truth.json).
About 70 s a record on one core at range-b's 1024 x 1280.
"""
import argparse
import concurrent.futures as cf
import json
import os
import shutil
import subprocess
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))


def film_one(suite, out, name, style, sets):
    src = os.path.join(suite, name)
    dst = os.path.join(out, name)
    with open(os.path.join(src, "truth", "truth.json")) as f:
        truth = json.load(f)
    tdir = os.path.join(dst, "traj")
    os.makedirs(tdir, exist_ok=True)
    for fn in ("traj.csv", "events.json"):
        shutil.copy(os.path.join(src, "truth", fn), tdir)
    cmd = [sys.executable, os.path.join(HERE, "render_film.py"), os.path.join(tdir, "traj.csv"),
           os.path.join(dst, "case"), "--style", style, "--seed", str(truth["seed"]), "--id", name,
           "--force"]
    for kv in sets:
        cmd += ["--set", kv]
    with open(os.path.join(dst, "render.log"), "w") as log:
        rc = subprocess.run(["nice", "-n", "10"] + cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        return name, "render_film.py failed (%s)" % os.path.join(dst, "render.log")
    with open(os.path.join(src, "case", "case.yaml")) as f:
        record_case = yaml.safe_load(f)
    case_path = os.path.join(dst, "case", "case.yaml")
    with open(case_path) as f:
        case = yaml.safe_load(f)
    case["seat"] = record_case["seat"]
    case["flight"] = record_case["flight"]
    with open(case_path + ".tmp", "w") as f:
        yaml.safe_dump(case, f, sort_keys=False)
    os.replace(case_path + ".tmp", case_path)
    shutil.copy(os.path.join(src, "case", record_case["seat"]), os.path.join(dst, "case"))
    shutil.copy(os.path.join(src, "truth", "truth.json"), os.path.join(dst, "truth"))
    return name, None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("suite")
    ap.add_argument("out")
    ap.add_argument("--style", default="range-b")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--records", default="", help="comma-separated record names (default: all)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                    help="handed to render_film.py (a style parameter)")
    a = ap.parse_args(argv)
    names = sorted(d for d in os.listdir(a.suite)
                   if os.path.exists(os.path.join(a.suite, d, "truth", "traj.csv")))
    if a.records:
        want = a.records.split(",")
        missing = [w for w in want if w not in names]
        if missing:
            ap.error("no record with truth/traj.csv in %s: %s" % (a.suite, ", ".join(missing)))
        names = want
    if not names:
        ap.error("%s: no record has truth/traj.csv (made by a make_suite.py that writes it)" % a.suite)
    os.makedirs(a.out, exist_ok=True)
    failed = 0
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for name, err in ex.map(lambda n: film_one(a.suite, a.out, n, a.style, a.set), names):
            print("%-18s %s" % (name, err or "filmed"), flush=True)
            failed += err is not None
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

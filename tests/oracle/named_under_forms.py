#!/usr/bin/python3
"""One oracle record with every open form drawn at random and the seat errors
stated, identified with `--free-forms`: exit 0 when the diagnosis names the
concealed effect and its fitted size is within 2 sigma or 20 % of the truth
(in the library parameter's terms, make_suite.library_equivalent); with
`--effect none` (a null record), when it names no effect other than a form
term (run_suite.FORM_LIKE).

  named_under_forms.py EJECTID OUT_DIR --seed RECORD_SEED --effect ID|none

A record of a suite `make_suite.py --seed S --nulls N` is RECORD_SEED
S * 1000 + its index (the nulls first, then the effects in EFFECTS' order).
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import make_suite as ms  # noqa: E402
import run_suite as rs  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ejectid")
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--effect", required=True, choices=sorted(ms.EFFECTS) + ["none"])
    a = ap.parse_args()
    effect = None if a.effect == "none" else a.effect
    truth = ms.make_record(a.out, a.effect, a.seed, effect, {}, True, True, False, seat_sd=True)
    rdir = os.path.join(a.out, a.effect)
    rc = subprocess.run([a.ejectid, "identify", os.path.join(rdir, "case"), "--digitised",
                         os.path.join(rdir, "digitised.csv"), "--out", os.path.join(rdir, "identify"),
                         "--force", "--free-forms"]).returncode
    if rc != 0:
        print("identify exited %d" % rc)
        return 1
    rep = json.load(open(os.path.join(rdir, "identify", "report.json")))
    added = rep["diagnosis"]["effects_added"]
    row = {"truth": a.effect, "truth_value": rs.truth_value(truth),
           "named_params": {e["id"]: e.get("parameters", []) for e in added}}
    print("forms:", truth["forms"])
    print("verdict:", rep["diagnosis"]["verdict"])
    if effect is None:
        physics = [e["id"] for e in added if e["id"] not in rs.FORM_LIKE]
        print("FAIL: a null record names %s" % physics if physics else "no effect named")
        return 1 if physics else 0
    if a.effect not in row["named_params"]:
        print("FAIL: %s not named (named: %s)" % (a.effect, [e["id"] for e in added]))
        return 1
    p = row["named_params"][a.effect][0]
    ok = rs.magnitude_ok(row)
    print("%s: %s = %.4g +- %.2g, truth %.4g: %s" % (a.effect, p["name"], p["value"], p.get("sigma", 0),
                                                     row["truth_value"], "within" if ok else "FAIL: outside"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

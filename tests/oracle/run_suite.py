#!/usr/bin/python3
"""Run `ejectid identify` on every record of an oracle suite and score the diagnosis.

  run_suite.py SUITE [--ejectid PATH] [--jobs 2] [--rerun] [--extra "ARGS"]

Per record: nice -n 10 ejectid identify SUITE/<r>/case --digitised SUITE/<r>/digitised.csv
--out SUITE/<r>/identify (without --digitised where the record is a film, made by
film/render_suite.py: identify digitises it); then reads identify/report.json and
truth/truth.json.
Writes SUITE/scores.json and SUITE/scores.md and prints the table.
"""

import argparse
import concurrent.futures as cf
import csv
import math
import json
import os
import shlex
import subprocess
import sys
import time

EJECTID = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "ejectid")
# effect ids a diagnosis may add that only stand for a model form (not a
# physical effect concealed in the run); filled from `ejectid effects` wording
# (they stand for a declared number or a form being off, not for physics the
# model lacks): a null record naming only these still "ends in form terms"
FORM_LIKE = {"chute_spread", "chute_drag", "thrust2_scale", "pitch_moment", "cm_offset", "side_asymmetry"}


# The truth in the terms of the library's first parameter of the effect:
# truth.json's `library_value` where the two implementations define it apart
# (the headrest's impulse about the centre of mass), the rail friction as the
# share of T_I it took, otherwise the effect's value.
def truth_value(truth):
    e = truth["effect"]
    if not e:
        return None
    if e["id"] == "rail_friction":
        return truth.get("rail_friction_share_of_T_I", e["value"])
    v = e.get("library_value")
    if v is None and e["id"] == "time_scale":  # records written before library_value
        v = 1.0 / (1.0 + e["value"])
    return e["value"] if v is None else v


# The aim for a named effect: its fitted magnitude within 2 sigma or
# 20 % of the truth (magnitudes: the two implementations' signs of a roll or
# a time scale differ). None when the truth was not named.
# A factor (nominal 1) is compared by its departure from 1.
FACTOR_PARAMS = {"film_time_scale"}


def magnitude_ok(row):
    params = row["named_params"].get(row["truth"]) if row["truth"] else None
    if not params:
        return None
    nominal = 1.0 if params[0]["name"] in FACTOR_PARAMS else 0.0
    fitted = abs(params[0]["value"] - nominal)
    truth = abs(row["truth_value"] - nominal)
    return abs(fitted - truth) <= max(2 * (params[0].get("sigma") or 0.0), 0.2 * truth)


# How far the record's seat turned out of the plane of the film by 1.5 s: the
# largest angle (deg) between its lateral axis y_es and the world's y, from
# the attitude quaternion of truth/traj.csv (make_suite.py writes it); from
# the largest |roll| or |yaw| where a trajectory has no quaternion (Euler
# angles, singular where the seat pitches through -90 deg); None for a
# record without either.
def out_of_plane_deg(rdir):
    p = os.path.join(rdir, "truth", "traj.csv")
    if not os.path.exists(p):
        p = os.path.join(rdir, "traj", "traj.csv")  # a filmed record's copy
    if not os.path.exists(p):
        return None
    worst = 0.0
    with open(p) as f:
        for row in csv.DictReader(f):
            if float(row["t_s"]) > 1.5:
                break
            if "qw" in row:
                qx, qz = float(row["qx"]), float(row["qz"])
                cos_y = max(-1.0, min(1.0, 1.0 - 2.0 * (qx * qx + qz * qz)))  # R_WS[1][1]
                worst = max(worst, math.degrees(math.acos(cos_y)))
            else:
                worst = max(worst, abs(float(row["roll_deg"])), abs(float(row["yaw_deg"])))
    return worst


TURNED_DEG = 5.0  # a null turned out of the plane by more than this is scored apart


def run_one(ejectid, rdir, extra, rerun):
    out = os.path.join(rdir, "identify")
    rep = os.path.join(out, "report.json")
    if os.path.exists(rep) and not rerun:
        return rdir, None, 0.0
    # a filmed record (film/render_suite.py) has no digitised.csv: identify digitises its film
    dig = os.path.join(rdir, "digitised.csv")
    cmd = ["nice", "-n", "10", ejectid, "identify", os.path.join(rdir, "case"),
           "--out", out, "--force"] + (["--digitised", dig] if os.path.exists(dig) else []) + extra
    t0 = time.time()
    with open(os.path.join(rdir, "identify.log"), "w") as log:
        env = dict(os.environ, EJECTID_THREADS=os.environ.get("EJECTID_THREADS", "1"))
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
    dt = time.time() - t0
    with open(os.path.join(rdir, "identify_time_s.txt"), "w") as f:
        f.write("%.1f %d\n" % (dt, rc))
    return rdir, rc, dt


def library_bounds(ejectid):
    """Parameter bounds from `ejectid effects` (lines `name unit [lo, hi]`)."""
    import re
    try:
        txt = subprocess.run([ejectid, "effects"], capture_output=True, text=True).stdout
    except OSError:
        return {}
    b = {}
    for m in re.finditer(r"^\s+(\S+)\s+.*\[(\S+), (\S+)\]\s*$", txt, re.M):
        b[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return b


BOUNDS = {}


def at_bounds(params):
    hits = []
    for p in params:
        lo, hi = p.get("lower"), p.get("upper")
        if lo is None and p.get("name") in BOUNDS:
            lo, hi = BOUNDS[p["name"]]
        if p.get("at_bound"):
            hits.append(p["name"])
        elif lo is not None and hi is not None:
            span = hi - lo
            if abs(p["value"] - lo) < 1e-3 * span or abs(hi - p["value"]) < 1e-3 * span:
                hits.append(p["name"])
    return hits


# What films like the suite's show of each effect: the median over the
# suite's null records of the first-order smallest size each is named at
# (report.json's candidates[].detectable.smallest_named), in the effect's
# first parameter. An effect record's own fit has taken up part of its
# effect (its size there is larger), so reach is judged on the nulls'.
def smallest_on_nulls(rows, reports):
    # A median beyond the parameter's range: no first-order size (a roll is
    # seen at second order only), not judged.
    sizes, params = {}, {}
    for r in rows:
        if r["truth"] is None and r["record"] in reports:
            for c in reports[r["record"]].get("diagnosis", {}).get("candidates", []):
                if c.get("detectable"):
                    sizes.setdefault(c["id"], []).append(c["detectable"]["smallest_named"])
                    params[c["id"]] = c["detectable"]["parameter"]
    out = {}
    for k, v in sizes.items():
        median = sorted(v)[len(v) // 2]
        lo, hi = BOUNDS.get(params[k], (-float("inf"), float("inf")))
        if median <= max(abs(lo), abs(hi)):
            out[k] = median
    return out


def truth_size(row):
    nominal = 1.0 if row["truth"] == "time_scale" else 0.0
    return abs(row["truth_value"] - nominal)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("suite")
    ap.add_argument("--ejectid", default=EJECTID)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--rerun", action="store_true")
    ap.add_argument("--extra", default="")
    ap.add_argument("--score-only", action="store_true", help="score the reports present, run nothing")
    a = ap.parse_args(argv)
    BOUNDS.update(library_bounds(a.ejectid))
    recs = sorted(d for d in os.listdir(a.suite)
                  if os.path.isdir(os.path.join(a.suite, d, "case")))
    extra = shlex.split(a.extra)
    with cf.ThreadPoolExecutor(max_workers=min(a.jobs, 2)) as ex:
        futs = [] if a.score_only else [
            ex.submit(run_one, a.ejectid, os.path.join(a.suite, r), extra, a.rerun) for r in recs]
        for f in cf.as_completed(futs):
            rdir, rc, dt = f.result()
            if rc is not None:
                print("ran %-20s rc %d %.0f s" % (os.path.basename(rdir), rc, dt), flush=True)
    rows = []
    reports = {}
    for r in recs:
        rdir = os.path.join(a.suite, r)
        truth = json.load(open(os.path.join(rdir, "truth", "truth.json")))
        rep_p = os.path.join(rdir, "identify", "report.json")
        row = {"record": r, "truth": truth["effect"]["id"] if truth["effect"] else None,
               "truth_value": truth_value(truth)}
        try:
            tline = open(os.path.join(rdir, "identify_time_s.txt")).read().split()
            row["time_s"], row["rc"] = float(tline[0]), int(tline[1])
        except OSError:
            row["time_s"], row["rc"] = None, None
        if not os.path.exists(rep_p):
            row["error"] = "no report.json"
            rows.append(row)
            continue
        rep = json.load(open(rep_p))
        fit = rep.get("fit", {})
        dg = rep.get("diagnosis", {})
        added = dg.get("effects_added", [])
        row["named"] = [e["id"] for e in added]
        row["named_params"] = {e["id"]: e.get("parameters", []) for e in added}
        row["verdict"] = dg.get("verdict", "")
        row["outcome"] = dg.get("outcome")
        cands = sorted(dg.get("candidates", []), key=lambda c: -c.get("score", 0.0))
        ids = [c["id"] for c in cands]
        if row["truth"] in ids:
            c = cands[ids.index(row["truth"])]
            row["truth_rank"] = ids.index(row["truth"]) + 1
            row["truth_decision"] = c.get("decision")
            row["truth_reason"] = c.get("reason")
        row["magnitude_ok"] = magnitude_ok(row)
        reports[r] = rep
        own = next((c for c in cands if c["id"] == row["truth"]), None)
        if own and own.get("detectable"):
            row["truth_smallest_named_own"] = own["detectable"]["smallest_named"]
        row["rms_after"] = next((e.get("rms_after") for e in added if e["id"] == row["truth"]), None)
        row["mismatch"] = dg.get("mismatch", [])
        row["rms"] = fit.get("rms")
        row["converged"] = fit.get("converged")
        row["at_bounds"] = at_bounds(fit.get("parameters", []))
        row["fit_parameters"] = {p["name"]: p["value"] for p in fit.get("parameters", [])}
        row["forms"] = {k: v for k, v in truth["forms"].items()}
        row["out_of_plane_deg"] = out_of_plane_deg(rdir)
        rows.append(row)
    # what the nulls say each effect is named from, and whether each truth reaches it
    reach_at = smallest_on_nulls(rows, reports)
    for row in rows:
        if row["truth"] and row.get("truth_value") is not None and row["truth"] in reach_at:
            row["truth_smallest_named"] = reach_at[row["truth"]]
            row["truth_within_reach"] = truth_size(row) >= reach_at[row["truth"]]
    # scores
    nulls = [r for r in rows if r["truth"] is None and "named" in r]
    effs = [r for r in rows if r["truth"] is not None and "named" in r]
    phys_named = lambda r: [n for n in r["named"] if n not in FORM_LIKE]
    s = {}
    s["nulls"] = len(nulls)
    s["nulls_naming_any_pct"] = 100.0 * sum(bool(phys_named(r)) for r in nulls) / max(len(nulls), 1)
    ok = lambda r: r.get("outcome") == "adequate" or bool(r["named"] and not phys_named(r))
    s["nulls_adequate_or_form_terms_only"] = sum(ok(r) for r in nulls)
    s["nulls_unexplained"] = sum(r.get("outcome") == "unexplained" for r in nulls)
    turned = [r for r in nulls if (r.get("out_of_plane_deg") or 0.0) > TURNED_DEG]
    s["nulls_turned_out_of_plane"] = len(turned)
    s["nulls_turned_adequate_or_form_terms_only"] = sum(ok(r) for r in turned)
    s["nulls_planar_adequate_or_form_terms_only"] = sum(ok(r) for r in nulls if r not in turned)
    s["at_bounds_count"] = {}
    for r in rows:
        for n in r.get("at_bounds", []):
            s["at_bounds_count"][n] = s["at_bounds_count"].get(n, 0) + 1
    s["nominal_not_converged"] = sum(r.get("converged") is False for r in rows)
    s["effects"] = len(effs)
    s["effects_named_right_pct"] = 100.0 * sum(r["truth"] in r["named"] for r in effs) / max(len(effs), 1)
    s["effects_named_right_magnitude_ok"] = sum(r.get("magnitude_ok") is True for r in effs)
    reach = [r for r in effs if r.get("truth_within_reach") is True]
    s["effects_within_reach"] = len(reach)
    s["effects_within_reach_named_right"] = sum(r["truth"] in r["named"] for r in reach)
    s["effects_out_of_reach"] = sum(r.get("truth_within_reach") is False for r in effs)
    s["effects_out_of_reach_named_right"] = sum(
        r["truth"] in r["named"] for r in effs if r.get("truth_within_reach") is False)
    s["smallest_named_on_nulls"] = reach_at
    s["effects_named_first_right"] = sum(bool(r["named"]) and r["named"][0] == r["truth"] for r in effs)
    times = [r["time_s"] for r in rows if r.get("time_s")]
    s["time_per_case_s"] = sum(times) / len(times) if times else None
    out = {"scores": s, "rows": rows}
    json.dump(out, open(os.path.join(a.suite, "scores.json"), "w"), indent=1)
    lines = ["| record | truth | outcome | named | fitted (named effect) | truth's rank, decision | at bounds | "
             "out of plane, deg | time s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "named" not in r:
            lines.append("| %s | %s | (%s) | | | | | | %s |" % (r["record"], r["truth"], r.get("error"), r.get("time_s")))
            continue
        fitted = ""
        if r["truth"] in r["named_params"]:
            fitted = ", ".join("%s %.4g+-%.2g" % (p["name"], p["value"], p.get("sigma", 0))
                               for p in r["named_params"][r["truth"]])
            fitted += " (truth %s)" % r["truth_value"]
        elif r["named"]:
            fitted = "; ".join("%s: " % k + ", ".join("%s %.4g" % (p["name"], p["value"]) for p in v)
                               for k, v in r["named_params"].items())
        rk = "%s, %s" % (r.get("truth_rank"), r.get("truth_decision")) if r["truth"] else "-"
        oop = r.get("out_of_plane_deg")
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %.0f |" % (
            r["record"], r["truth"] or "-", r.get("outcome"), ",".join(r["named"]) or "-", fitted, rk,
            ",".join(r["at_bounds"]) or "-", "-" if oop is None else "%.0f" % oop, r["time_s"] or 0))
    lines.append("")
    lines.append("scores: " + json.dumps(s))
    txt = "\n".join(lines)
    open(os.path.join(a.suite, "scores.md"), "w").write(txt + "\n")
    print(txt)
    for r in rows:
        if "verdict" in r:
            print("%s: %s" % (r["record"], r["verdict"]))


if __name__ == "__main__":
    main()

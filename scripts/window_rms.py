#!/usr/bin/env python3
"""The issue's residual aim for run folders of `ejectid identify`: the RMS of
the standardised residual over the nominal fit's mismatch windows
(report.json's diagnosis.mismatch), for the nominal fit and for the fit the
diagnosis ended with (the fallback's load when it was used, else `final`).
1 is the noise.

    scripts/window_rms.py RUN_DIR [RUN_DIR ...]
"""
import csv
import json
import math
import sys


def window_rms(run):
    diagnosis = json.load(open(f"{run}/report.json"))["diagnosis"]
    rows = {}
    for row in csv.DictReader(open(f"{run}/residuals.csv")):
        rows.setdefault(row["fit"], []).append((float(row["t_s"]), row["channel"], float(row["standardised"])))
    last = "with_fallback_load" if "with_fallback_load" in rows else "final"

    def rms(fit):
        total, n = 0.0, 0
        for t, channel, z in rows[fit]:
            if any(w["channel"] == channel and w["t_start_s"] <= t <= w["t_end_s"] for w in diagnosis["mismatch"]):
                total += z * z
                n += 1
        return (math.sqrt(total / n) if n else float("nan")), n

    before, n = rms("nominal")
    after, _ = rms(last)
    return n, before, after, last


def main(runs):
    if not runs:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    for run in runs:
        try:
            n, before, after, last = window_rms(run)
        except (OSError, KeyError, ValueError) as e:
            print(f"{run}: cannot read its report.json or residuals.csv: {e}", file=sys.stderr)
            return 2
        print(f"{run}: {n} samples in the windows, standardised RMS {before:.2f} -> {after:.2f} ({last})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

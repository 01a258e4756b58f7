#!/usr/bin/python3
"""Check that a rendered film agrees with its truth (the renderer's self-test).

    check_truth.py CASE_DIR [--every 10] [--frames N]

For every N-th frame and every visible target in ../truth/targets.csv, starts
OpenCV's cornerSubPix (a quadrant target's centre is an X-corner) one pixel
off the true centre and reports, per target, the mean and RMS of (found -
truth) in pixels. This is a detector independent of the renderer's drawing
code; agreement to ~0.1 px says the truth pixels are where the film shows
the targets (the motion blur, optics, Bayer and JPEG included).
"""
import argparse
import csv
import os

import cv2
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case_dir")
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--frames", type=int, default=None)
    a = ap.parse_args()
    truth = os.path.join(os.path.dirname(os.path.abspath(a.case_dir)), "truth")
    by = {}
    for r in csv.DictReader(open(os.path.join(truth, "targets.csv"))):
        by.setdefault(int(r["frame"]), []).append(r)
    film = None
    for line in open(os.path.join(a.case_dir, "case.yaml")):
        if line.strip().startswith("file:"):
            film = line.split(":", 1)[1].strip()
    cap = cv2.VideoCapture(os.path.join(a.case_dir, film))
    rng = np.random.default_rng(0)
    errs = {}
    i = -1
    while True:
        ok, f = cap.read()
        i += 1
        if not ok or (a.frames and i >= a.frames):
            break
        if i % a.every:
            continue
        g = cv2.GaussianBlur(cv2.cvtColor(f, cv2.COLOR_BGR2GRAY).astype(np.float32), (0, 0), 1.0)
        for r in by.get(i, []):
            if r["visible"] != "1":
                continue
            u, v = float(r["u_px"]), float(r["v_px"])
            p = np.array([[[u + rng.uniform(-1, 1), v + rng.uniform(-1, 1)]]], np.float32)
            w = max(2, int(float(r["radius_px"]) * 0.6))
            cv2.cornerSubPix(g, p, (w, w), (-1, -1), (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-3))
            errs.setdefault(r["target"], []).append(p[0, 0] - [u, v])
    print(f"{i} frames read; every {a.every}th checked")
    for k, e in sorted(errs.items()):
        e = np.array(e)
        print(f"  {k:8s} n {len(e):4d}  mean ({e[:, 0].mean():+.3f}, {e[:, 1].mean():+.3f}) px  "
              f"rms ({np.sqrt((e[:, 0] ** 2).mean()):.3f}, {np.sqrt((e[:, 1] ** 2).mean()):.3f}) px  "
              f"worst {np.abs(e).max():.2f} px")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Check this renderer's geometry against the project's renderer (black box).

    ejectid render --out DIR --duration 0.3 --clean
    cross_check_project.py DIR

This reads DIR/case/case.yaml (the targets and survey), DIR/truth/film.json
(the camera), DIR/truth/trajectory.csv and DIR/truth/targets.csv, all of
them *outputs* of `ejectid render`. It projects every target with this
renderer's own camera and seat-axes code and reports the largest pixel
difference from the project's truth. A difference near 0 means that both
implementations read the spec's frames, signs and camera model the same
way, so a digitiser failure on these films is not a convention mismatch.
"""
import csv
import json
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import render_film as rf  # noqa: E402


def main():
    d = sys.argv[1]
    cam_j = json.load(open(os.path.join(d, "truth", "film.json")))["camera"]
    R = np.array(cam_j["R_KW_colmajor"]).reshape(3, 3).T
    dist = list(cam_j.get("dist") or []) + [0.0] * 5
    cam = rf.Camera(0, 0, cam_j["fx"], cam_j["fy"], cam_j["cx"], cam_j["cy"], dist[:5], R, np.array(cam_j["p_WK"]))
    seat, survey = {}, {}
    for line in open(os.path.join(d, "case", "case.yaml")):
        kv = dict(re.findall(r'(\w+): "?([^,}"]+)"?', line))
        if "x_es_m" in kv:
            seat[kv["name"]] = tuple(float(kv[k]) for k in ("x_es_m", "y_es_m", "z_es_m"))
        elif "x_m" in kv and "name" in kv:
            survey[kv["name"]] = (float(kv["x_m"]), float(kv["z_m"]))
    traj = list(csv.DictReader(open(os.path.join(d, "truth", "trajectory.csv"))))
    worst = {"seat": 0.0, "survey": 0.0}
    n = 0
    for r in csv.DictReader(open(os.path.join(d, "truth", "targets.csv"))):
        T = traj[int(r["frame"])]
        if r["target"] in seat:
            Rs = rf.rot_seat(float(T["theta_deg"]), 0.0, 0.0)
            C = np.array([float(T["x_m"]), float(T.get("y_m") or 0.0), float(T["z_m"])])
            uv, _ = cam.project(C + Rs @ np.array(seat[r["target"]]))
            kind = "seat"
        elif r["target"] in survey:
            x, z = survey[r["target"]]
            uv, _ = cam.project(np.array([x, 0.0, z]))
            kind = "survey"
        else:
            continue
        worst[kind] = max(worst[kind], float(np.abs(uv - [float(r["u_px"]), float(r["v_px"])]).max()))
        n += 1
    print(f"{n} target positions compared; largest difference: seat {worst['seat']:.2e} px, "
          f"survey {worst['survey']:.2e} px")
    return 0 if max(worst.values()) < 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())

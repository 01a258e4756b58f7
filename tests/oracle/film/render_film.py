#!/usr/bin/python3
"""An independent test-range film renderer for ejectid (oracle data).

Written from the case format (/work/shared/spec/case-format.md) and the
physics notes only, not from the project's renderer or digitiser, so that
its films look like another range's film.

    render_film.py TRAJ.csv OUT_CASE_DIR [--style range-b|range-c] [--seed S]
                   [--frames N] [--film-name NAME]

TRAJ.csv: t_s,x_m,z_m,theta_deg (point C and pitch, world frame W of the
spec); optional y_m, roll_deg (or phi_deg), yaw_deg (or psi_deg). Extra
columns are ignored; rows whose pose is empty are dropped.

Writes OUT_CASE_DIR/case.yaml and the film, and OUT_CASE_DIR/../truth/:
trajectory.csv, targets.csv, survey.csv, camera.json, render.json and a
copy of the input trajectory. See README.md for the columns.

Geometry. World W: x forward (flight direction), z up, y to the pilot's
left, origin C0. The camera stands at y = +D looking towards -y, so world
+x runs to the image's left. OpenCV camera axes: x right, y down, z along
the view. Projection: pinhole plus OpenCV's (k1, k2, p1, p2, k3) model.
Seat axes: x_es forward along the seat base, z_es up the seat back,
y_es = z_es x x_es (the pilot's left); R_WS = Rz(yaw) Ry(-theta_e) Rx(roll),
where theta_e is chosen so that the projection of x_es on the x-z plane
makes the angle theta (the spec's pitch) with +x.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time

import cv2
import numpy as np

# ----------------------------------------------------------------------------
# styles

SEAT_TARGETS_B = [  # name, x_es, y_es, z_es, radius (the spec's example layout)
    ("head", 0.08, 0.31, 0.95, 0.17),
    ("base", 0.35, 0.31, 0.10, 0.17),
]
SEAT_TARGETS_C = SEAT_TARGETS_B + [
    ("side_hi", 0.10, 0.31, 0.58, 0.08),
    ("side_lo", -0.06, 0.31, 0.20, 0.08),
]

STYLES = {
    "range-b": dict(
        size=(1024, 1280),  # width, height: portrait
        f_px=2050.0, distance_m=60.0, dist=(-0.04, 0.016, 0.0, 0.0, 0.0),
        cam_height_m=1.8, fps=500.0, ignition_frame=12, quality=85,
        shutter_s=1.0e-3, subframes=5, optics_sigma_px=0.55,
        vignette=0.22, full_well=2200.0, read_noise=0.0030, exposure=1.0,
        flicker=0.006, bayer=True,
        n_survey=6, survey_radius_m=0.35, plate_m=1.05,
        plate_rgb=(226, 222, 205), mast_rgb=(92, 92, 96),
        seat_targets=SEAT_TARGETS_B,
        seat_rgb=(178, 180, 183), seat_dark_rgb=(120, 122, 126), suit_rgb=(96, 102, 70),
        helmet_rgb=(226, 226, 214), white_rgb=(244, 244, 240), black_rgb=(18, 18, 20),
        sky_horizon=(205, 216, 228), sky_zenith=(88, 138, 204), clouds=0.55,
        grass_rgb=(92, 118, 60), concrete_rgb=(168, 165, 158), trees_rgb=(42, 62, 40),
        fuselage_rgb=(140, 150, 156), fuselage2_rgb=(104, 116, 122),
        sun=(-0.35, 0.55, 0.76), ambient=0.42, sun_k=0.85,
        target_tilt_deg=2.0, flash=True, smoke=True, rig="range-b",
        fit_trajectory=True,  # move the camera back until the whole flight is in frame
    ),
    "range-c": dict(
        size=(1024, 1280),
        f_px=1400.0, distance_m=40.0, dist=(-0.085, 0.030, 0.0, 0.0, 0.0),
        cam_height_m=2.5, fps=500.0, ignition_frame=9, quality=80,
        shutter_s=0.6e-3, subframes=4, optics_sigma_px=0.7,
        vignette=0.32, full_well=1400.0, read_noise=0.0045, exposure=0.9,
        flicker=0.01, bayer=True,
        n_survey=5, survey_radius_m=0.30, plate_m=0.9,
        plate_rgb=(232, 128, 40), mast_rgb=(60, 58, 52),
        seat_targets=SEAT_TARGETS_C,
        seat_rgb=(196, 172, 92), seat_dark_rgb=(130, 112, 60), suit_rgb=(200, 112, 44),
        helmet_rgb=(210, 210, 210), white_rgb=(246, 246, 246), black_rgb=(10, 10, 10),
        sky_horizon=(222, 214, 200), sky_zenith=(150, 160, 176), clouds=0.9,
        grass_rgb=(176, 152, 110), concrete_rgb=(140, 138, 134), trees_rgb=(110, 96, 82),
        fuselage_rgb=(186, 190, 192), fuselage2_rgb=(160, 166, 170),
        sun=(0.45, 0.40, 0.80), ambient=0.55, sun_k=0.6,
        target_tilt_deg=4.0, flash=False, smoke=True, rig="range-c",
        fit_trajectory=True,  # move the camera back until the whole flight is in frame
    ),
}

ALTITUDE_M = 2.6  # height of C0 above the runway (cockpit height)
PHI_ES_DEG = 16.0  # k36dm seat installation angle: theta at rest


def lin(rgb):
    """sRGB 0-255 (r, g, b) -> linear BGR float."""
    c = np.asarray(rgb[::-1], np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def to_srgb8(x):
    x = np.clip(x, 0.0, 1.0)
    y = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.clip(y * 255.0 + 0.5, 0, 255).astype(np.uint8)


# ----------------------------------------------------------------------------
# camera


class Camera:
    def __init__(self, W, H, fx, fy, cx, cy, dist, R, pos):
        self.W, self.H = W, H
        self.fx, self.fy, self.cx, self.cy = fx, fy, cx, cy
        self.dist = np.array(dist, np.float64)
        self.R = np.array(R, np.float64)  # world -> camera rotation (rows = cam axes)
        self.pos = np.array(pos, np.float64)  # camera centre in world

    def to_cam(self, P):
        return (np.asarray(P, np.float64) - self.pos) @ self.R.T

    def project(self, P):
        """World points (..., 3) -> pixels (..., 2) and depth (...)."""
        Pc = self.to_cam(P)
        z = Pc[..., 2]
        x, y = Pc[..., 0] / z, Pc[..., 1] / z
        k1, k2, p1, p2, k3 = self.dist
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], -1), z

    def rays(self, u, v):
        """Pixel coords (flat arrays) -> unit world ray directions (N, 3)."""
        pts = np.stack([u, v], -1).astype(np.float64).reshape(-1, 1, 2)
        K = np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]])
        und = cv2.undistortPointsIter(pts, K, self.dist, None, None,
                                      (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-10))
        und = und.reshape(-1, 2)
        dc = np.concatenate([und, np.ones((len(und), 1))], 1)
        dw = dc @ self.R  # R^T applied to row vectors
        return dw / np.linalg.norm(dw, axis=1, keepdims=True)

    def to_json(self):
        rvec, _ = cv2.Rodrigues(self.R)
        return dict(image_width=self.W, image_height=self.H, fx=self.fx, fy=self.fy, cx=self.cx,
                    cy=self.cy, dist=list(self.dist), R_world_to_cam=self.R.tolist(),
                    rvec=rvec.ravel().tolist(), tvec=(-self.R @ self.pos).tolist(),
                    position_m=self.pos.tolist(),
                    convention="x_cam = R_world_to_cam (X_world - position_m); OpenCV pinhole + "
                               "(k1,k2,p1,p2,k3); pixel (0,0) is the centre of the top-left pixel")


def look_at(pos, aim, roll_rad):
    f = np.asarray(aim, float) - pos
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    d = np.cross(f, r)
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    r2 = c * r + s * d
    d2 = -s * r + c * d
    return np.stack([r2, d2, f])


# ----------------------------------------------------------------------------
# trajectory


def read_traj(path):
    rows, header = [], None
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [x.strip() for x in line.split(",")]
            if header is None:
                header = fields
                continue
            rows.append(fields)
    col = {n: i for i, n in enumerate(header)}
    for need in ("t_s", "x_m", "z_m", "theta_deg"):
        if need not in col:
            sys.exit(f"{path}: needs column {need} (has {header})")

    def get(name, alt=None):
        n = name if name in col else alt if alt in col else None
        if n is None:
            return None
        return n

    names = dict(t="t_s", x="x_m", z="z_m", th="theta_deg", y=get("y_m"),
                 roll=get("roll_deg", "phi_deg"), yaw=get("yaw_deg", "psi_deg"))
    if all(q in col for q in ("qw", "qx", "qy", "qz")):  # the attitude itself (see seat_rotation)
        names.update(qw="qw", qx="qx", qy="qy", qz="qz")
    out = {k: [] for k in names}
    for r in rows:
        try:
            vals = {k: (float(r[col[n]]) if n is not None and r[col[n]] != "" else
                        (0.0 if k in ("y", "roll", "yaw") else None)) for k, n in names.items()}
        except (ValueError, IndexError):
            continue
        if any(vals[k] is None for k in ("t", "x", "z", "th")):
            continue
        for k in names:
            out[k].append(vals[k])
    arr = {k: np.array(v) for k, v in out.items()}
    order = np.argsort(arr["t"])
    arr = {k: v[order] for k, v in arr.items()}
    keep = np.concatenate([[True], np.diff(arr["t"]) > 1e-9])
    return {k: v[keep] for k, v in arr.items()}


class Trajectory:
    """Cubic Hermite (Catmull-Rom slopes) through the samples; held outside."""

    def __init__(self, d):
        self.t = d["t"]
        self.ch = {k: d[k] for k in ("x", "y", "z", "th", "roll", "yaw", "qw", "qx", "qy", "qz") if k in d}
        self.m = {k: self._slopes(v) for k, v in self.ch.items()}

    def _slopes(self, y):
        t = self.t
        m = np.zeros_like(y)
        if len(t) > 2:
            m[1:-1] = (y[2:] - y[:-2]) / (t[2:] - t[:-2])
        if len(t) > 1:
            m[0] = (y[1] - y[0]) / (t[1] - t[0])
            m[-1] = (y[-1] - y[-2]) / (t[-1] - t[-2])
        return m

    def eval(self, tq):
        tq = np.atleast_1d(np.asarray(tq, float))
        t = self.t
        tc = np.clip(tq, t[0], t[-1])
        i = np.clip(np.searchsorted(t, tc, side="right") - 1, 0, max(len(t) - 2, 0))
        out = {}
        if len(t) == 1:
            return {k: np.full_like(tq, v[0]) for k, v in self.ch.items()}
        h = t[i + 1] - t[i]
        s = (tc - t[i]) / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        for k, y in self.ch.items():
            m = self.m[k]
            out[k] = h00 * y[i] + h10 * h * m[i] + h01 * y[i + 1] + h11 * h * m[i + 1]
            # before the first sample: the seat at rest (hold); after the last: hold
        return out


def seat_rotation(ev, i):
    """R_WS of sample i of a Trajectory.eval: from the attitude quaternion
    (qw, qx, qy, qz columns, body to world) where the trajectory has one, else
    from its angles (rot_seat), which are singular where x_es points along y."""
    if "qw" not in ev:
        return rot_seat(ev["th"][i], ev["roll"][i], ev["yaw"][i])
    w, x, y, z = (ev[k][i] for k in ("qw", "qx", "qy", "qz"))
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rot_seat(theta_deg, roll_deg, yaw_deg):
    """R_WS for scalar angles (deg); theta is the projected pitch of the spec."""
    th, ro, ya = map(math.radians, (theta_deg, roll_deg, yaw_deg))
    the = math.atan2(math.sin(th) * math.cos(ya), math.cos(th))  # Euler pitch
    cz, sz = math.cos(ya), math.sin(ya)
    cy, sy = math.cos(-the), math.sin(-the)
    cx, sx = math.cos(ro), math.sin(ro)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return Rz @ Ry @ Rx


# ----------------------------------------------------------------------------
# noise helpers


def remap_flat(img, mx, my, border):
    """cv2.remap for flat coordinate arrays of any length."""
    n = len(mx)
    w = 4096
    m = -(-n // w) * w
    px = np.zeros(m, np.float32)
    py = np.zeros(m, np.float32)
    px[:n], py[:n] = mx, my
    out = cv2.remap(img, px.reshape(-1, w), py.reshape(-1, w), cv2.INTER_LINEAR, borderMode=border)
    return out.reshape(m, *img.shape[2:])[:n]


class Noise2D:
    """Smooth value noise: sum of octaves of bilinearly sampled random grids."""

    def __init__(self, rng, n=512):
        self.grids = [rng.random((n, n)).astype(np.float32) for _ in range(6)]
        self.n = n

    def sample(self, x, y, cell, octaves=5, gain=0.5, footprint=None):
        out = np.zeros(x.shape, np.float32)
        wsum = 0.0
        amp = 1.0
        for o in range(octaves):
            c = cell / (2 ** o)
            g = self.grids[o % len(self.grids)]
            mx = np.mod(x / c, self.n).astype(np.float32)
            my = np.mod(y / c, self.n).astype(np.float32)
            v = remap_flat(g, mx.ravel(), my.ravel(), cv2.BORDER_WRAP).reshape(x.shape)
            w = amp
            if footprint is not None:  # fade octaves finer than the pixel footprint
                w = amp * np.clip(c / np.maximum(footprint, 1e-6) - 0.5, 0.0, 1.0)
            out += (v - 0.5) * w
            wsum += amp
            amp *= gain
        return out / wsum * 2.0  # roughly in [-1, 1]


# ----------------------------------------------------------------------------
# rasterising projected polygons (antialiased by supersampling)


def raster(polys, roi, S):
    """polys: list of (uv (N,2) pixels, bgr linear (3,)) drawn opaque in order.
    Returns premultiplied BGR + coverage (h, w, 4) at output resolution."""
    x0, y0, w, h = roi
    c = np.zeros((h * S, w * S, 4), np.float32)
    for uv, col in polys:
        q = ((uv - [x0, y0]) + 0.5) * S - 0.5
        cv2.fillPoly(c, [np.round(q * 16).astype(np.int32)],
                     (float(col[0]), float(col[1]), float(col[2]), 1.0), cv2.LINE_8, 4)
    return cv2.resize(c, (w, h), interpolation=cv2.INTER_AREA)


def over(dst, layer):
    """dst (h,w,3) under premultiplied layer (h,w,4)."""
    a = layer[..., 3:4]
    return layer[..., :3] + dst * (1.0 - a)


def circle_pts(n, r=1.0):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([r * np.cos(a), r * np.sin(a)], 1)


def quadrant_polys(center, ax, az, r, phase, tilt_rad, white, black, n_arc=48):
    """3D polygons of a quadrant target: disc (white) then two black quarters.
    center, ax, az: 3-vectors (ax, az unit, in the target's plane)."""
    polys = []
    a = np.linspace(0, 2 * np.pi, 4 * n_arc, endpoint=False) + tilt_rad
    disc = center + r * (np.cos(a)[:, None] * ax + np.sin(a)[:, None] * az)
    polys.append((disc, white))
    for k in (phase, phase + 2):
        aa = tilt_rad + np.linspace(k * np.pi / 2, (k + 1) * np.pi / 2, n_arc + 1)
        arc = center + r * (np.cos(aa)[:, None] * ax + np.sin(aa)[:, None] * az)
        polys.append((np.vstack([center[None], arc]), black))
    return polys


def densify(p, n=8):
    """Closed polygon (N,k) -> edges subdivided into n pieces (distortion-true)."""
    p = np.asarray(p, float)
    q = np.roll(p, -1, 0)
    s = np.linspace(0, 1, n, endpoint=False)
    return (p[:, None, :] + s[None, :, None] * (q - p)[:, None, :]).reshape(-1, p.shape[1])


# ----------------------------------------------------------------------------
# the seat, in seat axes (x_es, z_es), drawn at y_es layers (far to near)

def ellipse(cx, cz, rx, rz, n=40, a0=0.0):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False) + a0
    return np.stack([cx + rx * np.cos(a), cz + rz * np.sin(a)], 1)


SEAT_PANEL = [(-0.20, -0.14), (0.58, -0.14), (0.60, 0.30), (0.24, 0.36), (0.28, 0.78),
              (0.31, 1.16), (0.14, 1.24), (-0.20, 1.24)]


def make_seat_parts(st):
    seat, dark, suit = lin(st["seat_rgb"]), lin(st["seat_dark_rgb"]), lin(st["suit_rgb"])
    helmet, black = lin(st["helmet_rgb"]), lin((24, 24, 26))
    suit_far = suit * 0.55
    parts = [  # (name, y_es, polygon (x_es, z_es), albedo bgr, emissive)
        ("leg_far", -0.12, [(0.10, 0.22), (0.60, 0.33), (0.78, -0.02), (0.64, -0.05), (0.52, 0.26), (0.10, 0.40)], suit_far),
        ("headrest", 0.0, [(-0.22, 1.20), (0.22, 1.20), (0.20, 1.40), (-0.20, 1.42)], dark),
        ("back", 0.0, [(-0.22, 0.0), (0.05, 0.0), (0.12, 1.22), (-0.22, 1.22)], dark * 0.8),
        ("rocket", 0.05, [(-0.16, -0.12), (0.34, -0.12), (0.32, -0.27), (-0.14, -0.27)], lin((70, 72, 74))),
        ("nozzle", 0.06, [(0.00, -0.26), (0.12, -0.26), (0.14, -0.33), (-0.02, -0.33)], lin((40, 38, 36))),
        ("torso", 0.12, [(-0.05, 0.22), (0.25, 0.22), (0.30, 0.80), (0.02, 0.86)], suit * 0.85),
        ("thigh", 0.15, [(0.10, 0.20), (0.64, 0.30), (0.64, 0.47), (0.10, 0.42)], suit),
        ("shin", 0.15, [(0.52, 0.41), (0.71, 0.45), (0.77, -0.02), (0.60, -0.04)], suit),
        ("boot", 0.16, [(0.57, -0.11), (0.88, -0.09), (0.88, 0.02), (0.59, 0.02)], black),
        ("arm_up", 0.17, [(0.04, 0.80), (0.16, 0.83), (0.37, 0.43), (0.26, 0.38)], suit * 0.95),
        ("arm_lo", 0.18, [(0.26, 0.38), (0.37, 0.45), (0.54, 0.35), (0.47, 0.26)], suit * 0.95),
        ("glove", 0.19, ellipse(0.52, 0.30, 0.06, 0.05, 20), black),
        ("helmet", 0.12, ellipse(0.20, 1.05, 0.14, 0.145, 48), helmet),
        ("visor", 0.13, [(0.25, 0.98), (0.34, 1.00), (0.34, 1.10), (0.27, 1.12)], lin((30, 34, 44))),
        ("mask", 0.13, [(0.26, 0.92), (0.35, 0.95), (0.33, 1.00), (0.25, 0.99)], lin((60, 64, 56))),
        ("panel", 0.31, SEAT_PANEL, seat),
        ("seam1", 0.3105, [(-0.20, 0.46), (0.26, 0.46), (0.26, 0.475), (-0.20, 0.475)], seat * 0.7),
        ("seam2", 0.3105, [(-0.13, -0.14), (-0.115, -0.14), (-0.115, 1.24), (-0.13, 1.24)], seat * 0.75),
        ("slot", 0.3105, [(0.42, 0.305), (0.56, 0.29), (0.565, 0.315), (0.425, 0.33)], lin((30, 30, 30))),
        ("handle_y", 0.3105, [(-0.17, 0.60), (-0.12, 0.60), (-0.12, 0.74), (-0.17, 0.74)], lin((235, 190, 20))),
        ("handle_k", 0.311, [(-0.17, 0.63), (-0.12, 0.65), (-0.12, 0.67), (-0.17, 0.65)], lin((20, 20, 20))),
        ("plate_r", 0.3105, [(0.00, 1.16), (0.22, 1.16), (0.22, 1.21), (0.00, 1.21)], lin((190, 40, 32))),
    ]
    return parts


def flame_poly(length, width):
    """Flame in seat axes (x_es, z_es), hanging from the nozzle along -z_es."""
    z0 = -0.33
    a = np.linspace(0, np.pi, 24)
    right = np.stack([0.06 + width * np.sin(a) * (1 - a / np.pi * 0.3), z0 - length * (1 - np.cos(a)) / 2], 1)
    left = np.stack([0.06 - width * np.sin(a[::-1]) * (1 - a[::-1] / np.pi * 0.3), z0 - length * (1 - np.cos(a[::-1])) / 2], 1)
    return np.vstack([right, left])


# ----------------------------------------------------------------------------
# aircraft side texture (plane y = +0.75), in (x, z) world metres

AC_PPM = 100.0
AC_X0, AC_X1, AC_Z0, AC_Z1 = -12.5, 8.0, -ALTITUDE_M - 0.05, 2.7

# The aircraft is a cockpit section on a test rig (0-0 tests are often
# shot so), not a whole aircraft: the survey masts stand in the plane y = 0,
# the aircraft's centreline, and must not pass through it.
RIGS = {
    "range-b": dict(
        body=[(4.3, -0.34), (2.6, -0.05), (1.55, -0.02), (-1.25, -0.02), (-2.3, 0.36),
              (-3.3, 0.34), (-3.3, -1.32), (4.3, -1.32)],
        windscreen=[(1.62, -0.02), (0.95, 0.60), (0.78, 0.60), (0.80, 0.52), (1.40, -0.02)],
        bulkheads=(4.3, -3.3), panel_x=(3.4, 0.95, -2.4), number=(0.8, -0.35),
        stand="trestle", x_range=(-3.3, 4.3)),
    "range-c": dict(
        body=[(5.2, -0.45), (3.9, -0.16), (1.75, -0.04), (-1.35, -0.04), (-2.0, 0.22),
              (-4.6, 0.20), (-4.6, -1.45), (5.2, -1.45)],
        windscreen=[(1.80, -0.04), (1.10, 0.66), (0.96, 0.66), (1.0, 0.58), (1.55, -0.04)],
        bulkheads=(5.2, -4.6), panel_x=(4.2, 2.6, 0.95, -2.6, -3.6), number=(0.6, -0.45),
        stand="trailer", x_range=(-4.6, 5.2)),
}


def paint_poly(img, poly, col, ppm=AC_PPM, x0=AC_X0, z1=AC_Z1, lw=0, closed=True):
    p = np.array([[(x - x0) * ppm, (z1 - z) * ppm] for x, z in poly])
    ip = np.round(p * 16).astype(np.int32)
    if lw:
        cv2.polylines(img, [ip], closed, col, lw, cv2.LINE_AA, 4)
    else:
        cv2.fillPoly(img, [ip], col, cv2.LINE_AA, 4)


def aircraft_textures(st, rng, rig):
    """Premultiplied BGRA float texture of the rig's near side (plane y = 0.75)."""
    Wt, Ht = int((AC_X1 - AC_X0) * AC_PPM), int((AC_Z1 - AC_Z0) * AC_PPM)
    zg = -ALTITUDE_M
    a8 = np.zeros((Ht, Wt), np.uint8)
    paint_poly(a8, rig["body"], 255)
    paint_poly(a8, rig["windscreen"], 255)
    zb = min(z for _, z in rig["body"])
    x0r, x1r = rig["x_range"]
    stand = np.zeros((Ht, Wt), np.uint8)
    stripes = np.zeros((Ht, Wt), np.uint8)
    if rig["stand"] == "trestle":  # two A-frame trestles, yellow and black
        for xc in (x0r + 0.9, x1r - 1.1):
            for sgn in (-1, 1):
                paint_poly(stand, [(xc + sgn * 0.08, zb), (xc + sgn * 0.08 + 0.12, zb),
                                   (xc + sgn * 0.75 + 0.06, zg), (xc + sgn * 0.75 - 0.06, zg)], 255)
            paint_poly(stand, [(xc - 0.55, zb - 0.55), (xc + 0.55, zb - 0.55), (xc + 0.55, zb - 0.65), (xc - 0.55, zb - 0.65)], 255)
        paint_poly(stand, [(x0r + 0.1, zg + 0.12), (x1r - 0.1, zg + 0.12), (x1r - 0.1, zg), (x0r + 0.1, zg)], 255)
        for k in range(int((x1r - x0r) / 0.3)):
            x = x0r + 0.1 + k * 0.3
            paint_poly(stripes, [(x, zg + 0.12), (x + 0.15, zg + 0.12), (x + 0.05, zg), (x - 0.1, zg)], 255)
    else:  # a flatbed trailer with wheels
        paint_poly(stand, [(x0r - 0.4, zb), (x1r + 0.6, zb), (x1r + 0.6, zb - 0.35), (x0r - 0.4, zb - 0.35)], 255)
        paint_poly(stand, [(x1r + 0.6, zb - 0.1), (x1r + 1.8, zg + 0.5), (x1r + 1.8, zg + 0.35), (x1r + 0.6, zb - 0.3)], 255)
    wheels = []
    if rig["stand"] == "trailer":
        for xw in (x0r + 0.6, x0r + 1.6, x1r - 0.8):
            wheels.append(ellipse(xw, zg + 0.45, 0.45, 0.45))
    for w in wheels:
        paint_poly(a8, w, 255)
    a8 = np.maximum(a8, stand)
    zz, xx = np.mgrid[0:Ht, 0:Wt].astype(np.float32)
    xw, zw = xx / AC_PPM + AC_X0, AC_Z1 - zz / AC_PPM
    nz = Noise2D(rng, 256).sample(xw, zw, 2.0, octaves=3)
    c1, c2 = lin(st["fuselage_rgb"]), lin(st["fuselage2_rgb"])
    m = np.clip((nz - 0.05) * 12 + 0.5, 0, 1)[..., None]
    col = c1 * (1 - m) + c2 * m
    shade = np.clip(1.05 - 0.25 * np.clip((-0.3 - zw) / 1.2, 0, 1), 0.6, 1.1)[..., None]
    col = (col * shade).astype(np.float32)
    dark = np.zeros((Ht, Wt), np.uint8)
    for x in rig["panel_x"]:
        paint_poly(dark, [(x, zb), (x, 0.4)], 255, lw=2, closed=False)
    xb0, xb1 = rig["bulkheads"]
    paint_poly(dark, [(xb0 + 0.3, -0.62), (xb1, -0.64)], 255, lw=2, closed=False)
    for xb in (xb0, xb1):  # cut bulkheads: a dark frame ring at each end
        sg = -1 if xb > 0 else 1
        paint_poly(dark, [(xb, 0.4), (xb + sg * 0.12, 0.4), (xb + sg * 0.12, zb), (xb, zb)], 255)
    paint_poly(dark, [(1.55, -0.02), (-1.25, -0.02), (-1.25, -0.08), (1.55, -0.08)], 255)  # sill shadow
    for w in wheels:
        paint_poly(dark, w, 255)
    d = dark.astype(np.float32)[..., None] / 255.0
    col = col * (1 - 0.75 * d)
    col = np.where(stand[..., None] > 0, lin((214, 178, 30)).astype(np.float32), col)
    col = np.where(stripes[..., None] > 0, lin((25, 25, 25)).astype(np.float32), col)
    # a side number: the texture's x runs to the right but world +x runs to the
    # image's left, so the text is painted mirrored to read right in the film
    num = np.zeros((Ht, Wt), np.uint8)
    tx = np.zeros((80, 150), np.uint8)
    cv2.putText(tx, "22", (6, 70), cv2.FONT_HERSHEY_DUPLEX, 2.2, 255, 6, cv2.LINE_AA)
    tx = cv2.flip(tx, 1)
    ox, oy = int((rig["number"][0] - AC_X0) * AC_PPM), int((AC_Z1 - rig["number"][1]) * AC_PPM)
    num[oy:oy + 80, ox:ox + 150] = tx
    col = np.where(num[..., None] > 0, lin((225, 225, 225)).astype(np.float32) * 0.8, col)
    star = np.zeros((Ht, Wt), np.uint8)
    sx, sz = 0.5 * (xb0 + xb1) - 1.9, -0.85
    pts = []
    for k in range(10):
        r = 0.26 if k % 2 == 0 else 0.10
        a = math.pi / 2 + k * math.pi / 5
        pts.append((sx + r * math.cos(a), sz + r * math.sin(a)))
    paint_poly(star, pts, 255)
    col = np.where(star[..., None] > 0, lin((180, 30, 30)).astype(np.float32), col)
    wf = np.zeros((Ht, Wt), np.uint8)
    paint_poly(wf, rig["windscreen"], 255)
    col = np.where(wf[..., None] > 0, lin((40, 44, 48)).astype(np.float32), col)
    lightk = st["ambient"] + st["sun_k"] * max(0.0, st["sun"][1] / np.linalg.norm(st["sun"]))
    alpha = a8.astype(np.float32) / 255.0
    near = np.concatenate([col * lightk * alpha[..., None], alpha[..., None]], -1)
    return near.astype(np.float32)


# ----------------------------------------------------------------------------
# the scene


class Scene:
    def __init__(self, st, traj, rng, frames, fps, ign, events):
        self.st, self.traj, self.rng = st, traj, rng
        self.frames, self.fps, self.ign = frames, fps, ign
        self.events = events
        self.parts = make_seat_parts(st)
        self.rig = RIGS[st["rig"]]
        self.setup_camera()
        self.place_survey()
        self.setup_smoke()

    # --- camera -------------------------------------------------------------
    def seat_box_pts(self, t):
        """Corner points of the seat (world) at times t, for framing."""
        ev = self.traj.eval(t)
        pts = []
        for i in range(len(t)):
            R = seat_rotation(ev, i)
            C = np.array([ev["x"][i], ev["y"][i], ev["z"][i]])
            for xe, ze in ((-0.25, -0.9), (0.9, -0.9), (0.9, 1.45), (-0.25, 1.45)):
                pts.append(C + R @ np.array([xe, 0.3, ze]))
        return np.array(pts)

    def setup_camera(self):
        st, rng = self.st, self.rng
        W, H = st["size"]
        tf = (np.arange(self.frames) - self.ign) / self.fps
        self.t_frames = tf
        box = self.seat_box_pts(tf[:: max(1, len(tf) // 150)])
        xlo, xhi = min(box[:, 0].min(), -3.0), max(box[:, 0].max(), 3.0)
        ztop = box[:, 2].max() + 0.8
        f = st["f_px"] * (1 + rng.normal(0, 0.008))
        fy = f * (1 + rng.normal(0, 0.0005))
        cx, cy = W / 2 + rng.normal(0, 5), H / 2 + rng.normal(0, 5)
        D = st["distance_m"] * (1 + rng.normal(0, 0.02))
        roll = math.radians(rng.normal(0, 0.4))
        zg = -ALTITUDE_M
        while True:
            xm = 0.5 * (xlo + xhi)
            pos = np.array([xm + rng.uniform(-3, 3), D, zg + st["cam_height_m"]])
            aim_z = 10.0
            for _ in range(60):  # bottom edge of the frame: ground at y=0 1.6 m below the runway
                cam = Camera(W, H, f, fy, cx, cy, st["dist"], look_at(pos, [xm, 0, aim_z], roll), pos)
                uv, _ = cam.project(np.array([xm, 0.0, zg - 1.6]))
                err = uv[1] - (H - 1)
                if abs(err) < 0.05:
                    break
                aim_z -= err * D / f
            uvb, _ = cam.project(box)
            uvt, _ = cam.project(np.array([[xm, 0, ztop]]))
            ok = uvb[:, 1].min() > 40 and uvt[0, 1] > 30 and uvb[:, 0].min() > 60 and uvb[:, 0].max() < W - 60
            if ok or D > 4 * st["distance_m"] or not st["fit_trajectory"]:
                break
            D *= 1.08
        if not ok:
            print("warning: the seat leaves the frame (fit_trajectory false, or too far)", file=sys.stderr)
        self.cam = cam
        self.D = D

    # --- survey targets ------------------------------------------------------
    def place_survey(self):
        st, rng, cam = self.st, self.rng, self.cam
        W, H = st["size"]
        n = st["n_survey"]
        r = st["survey_radius_m"]
        # the y = 0 plane's visible region
        box = self.seat_box_pts(self.t_frames[:: max(1, len(self.t_frames) // 100)])
        zg = -ALTITUDE_M
        best, best_score = None, -1
        for attempt in range(4000):
            cand = []
            for k in range(n):
                u = rng.uniform(70, W - 70)
                v = rng.uniform(70, H - 90)
                cand.append((u, v))
            pts = []
            for (u, v) in cand:
                d = cam.rays(np.array([u]), np.array([v]))[0]
                t = -cam.pos[1] / d[1]
                P = cam.pos + t * d
                pts.append((P[0], P[2]))
            pts = np.array(pts)
            # constraints: above the ground, clear of the aircraft and of the seat's path
            okk = True
            for (x, z) in pts:
                if z < zg + 0.9:
                    okk = False
                # the mast (ground to the plate's top) must miss the rig and
                # the seat: the seat may pass over a mast, well above its top
                if self.rig["x_range"][0] - 1.5 < x < self.rig["x_range"][1] + 1.5:
                    okk = False
                top = z + st["plate_m"] / 2 + (1.0 if z - zg > 4 else 0.0)
                near = np.abs(box[:, 0] - x) < 2.0
                if near.any() and box[near, 2].min() < top + 2.0:
                    okk = False
                if np.min(np.hypot(box[:, 0] - x, box[:, 2] - z)) < 2.5:
                    okk = False
            if not okk:
                continue
            dd = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
            dmin = dd[np.triu_indices(n, 1)].min()
            low = (pts[:, 1] < 4.0).sum()
            spread = np.ptp(pts[:, 1]) / 30 + np.ptp(pts[:, 0]) / 25
            left = (pts[:, 0] > np.median(box[:, 0])).sum()
            score = dmin + 4 * spread + (3 if low >= 2 else 0) + (3 if 2 <= left <= n - 2 else 0)
            if score > best_score:
                best, best_score = pts, score
            if attempt > 600 and best is not None:
                break
        if best is None:
            sys.exit("could not place the survey targets")
        order = np.lexsort((-best[:, 0], best[:, 1]))
        self.survey = []
        for i, k in enumerate(order):
            x, z = round(float(best[k, 0]), 3), round(float(best[k, 1]), 3)
            self.survey.append(dict(name=f"S{i + 1}", x_m=x, z_m=z, radius_m=r,
                                    phase=int(rng.integers(0, 2)),
                                    tilt=math.radians(rng.uniform(-st["target_tilt_deg"], st["target_tilt_deg"]))))
        self.seat_phase = {t[0]: int(rng.integers(0, 2)) for t in st["seat_targets"]}
        self.seat_tilt = {t[0]: math.radians(rng.uniform(-st["target_tilt_deg"], st["target_tilt_deg"]))
                          for t in st["seat_targets"]}
        # the flash lamp: low, clear of the rig and as far as it can be from the
        # survey targets (its glow must not wash one out)
        best_l, best_d = None, -1.0
        for xl in np.linspace(self.rig["x_range"][0] - 6.0, self.rig["x_range"][1] + 6.0, 49):
            if self.rig["x_range"][0] - 1.0 < xl < self.rig["x_range"][1] + 1.0:
                continue
            uvl, _ = cam.project(np.array([xl, 0.0, zg + 1.1]))
            if not (40 < uvl[0] < W - 40):
                continue
            dl = min(math.hypot(s_["x_m"] - xl, s_["z_m"] - (zg + 1.1)) for s_ in self.survey)
            if dl > best_d:
                best_l, best_d = xl, dl
        self.lamp = np.array([best_l, 0.0, zg + 1.1])

    # --- smoke ------------------------------------------------------------
    def setup_smoke(self):
        rng = self.rng
        puffs = []  # t0, P0 (3), v (3), r0, growth, a0, decay
        t_rail = self.events.get("rail_exit", 0.14)
        r0, r1 = self.events.get("rocket_on", 0.16), self.events.get("rocket_off", 0.56)
        wind = np.array([-0.8, 0.0, 0.2])
        if self.st["smoke"]:
            for k in range(24):  # catapult gases leaving the cockpit
                t0 = t_rail + rng.uniform(-0.02, 0.03)
                P = np.array([rng.normal(-0.1, 0.25), rng.normal(0.0, 0.3), rng.normal(0.1, 0.15)])
                v = np.array([rng.normal(0, 1.5), rng.normal(0, 1.0), rng.uniform(1, 5)])
                puffs.append((t0, P, v, 0.15, 1.2, 0.30, 0.9))
            for t0 in np.arange(r0, r1, 0.003):
                ev = self.traj.eval([t0])
                R = seat_rotation(ev, 0)
                C = np.array([ev["x"][0], ev["y"][0], ev["z"][0]])
                noz = C + R @ np.array([0.06, 0.0, -0.9])
                dirn = R @ np.array([0.0, 0.0, -1.0])
                v = dirn * 6.0 + rng.normal(0, 0.8, 3) + wind
                puffs.append((t0, noz, v, 0.12, 0.9, 0.22, 0.8))
        self.puffs = puffs

    def smoke_tau(self, t, shape_q, q):
        """Optical depth of smoke on a grid downscaled by q; None when none."""
        cam = self.cam
        H, W = shape_q
        tau = None
        for (t0, P0, v, r0, gr, a0, dec) in self.puffs:
            age = t - t0
            if age <= 0 or age > 2.5:
                continue
            drag = (1 - math.exp(-3 * age)) / 3
            P = P0 + v * drag + np.array([-0.8, 0, 0.3]) * age
            r = r0 + gr * math.sqrt(age)
            a = a0 * math.exp(-age / dec) * min(1.0, age / 0.02)
            uv, z = cam.project(P)
            if z <= 0:
                continue
            rp = r * cam.fx / z / q
            u, vv = uv[0] / q, uv[1] / q
            x0, x1 = int(max(0, u - 2.5 * rp)), int(min(W, u + 2.5 * rp + 1))
            y0, y1 = int(max(0, vv - 2.5 * rp)), int(min(H, vv + 2.5 * rp + 1))
            if x1 <= x0 or y1 <= y0:
                continue
            if tau is None:
                tau = np.zeros((H, W), np.float32)
            yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
            g = np.exp(-((xx - u) ** 2 + (yy - vv) ** 2) / (2 * (0.6 * rp) ** 2))
            tau[y0:y1, x0:x1] += a * g
        return tau

    # --- the static layers ------------------------------------------------
    def build_static(self):
        st, cam, rng = self.st, self.cam, self.rng
        W, H = st["size"]
        S = 2
        v, u = np.mgrid[0:H * S, 0:W * S].astype(np.float32)
        u = (u + 0.5) / S - 0.5
        v = (v + 0.5) / S - 0.5
        d = cam.rays(u.ravel(), v.ravel()).astype(np.float32)
        O = cam.pos.astype(np.float32)
        n = len(d)
        bg = np.zeros((n, 3), np.float32)
        nzs = Noise2D(rng, 512)
        # sky
        el = np.arcsin(np.clip(d[:, 2], -1, 1))
        az = np.arctan2(d[:, 0], -d[:, 1])
        hz, zn = lin(st["sky_horizon"]).astype(np.float32), lin(st["sky_zenith"]).astype(np.float32)
        s = np.clip(el / math.radians(35), 0, 1) ** 0.7
        sky = hz[None] * (1 - s[:, None]) + zn[None] * s[:, None]
        cl = nzs.sample(az * 20.0, np.maximum(el, 0) * 60.0 / np.maximum(np.sin(el + 0.08), 0.08), 1.0, octaves=5)
        cm = np.clip((cl + 0.15) * 2.2, 0, 1) * st["clouds"]
        sky = sky * (1 - cm[:, None]) + (lin((236, 236, 238)) * 0.95).astype(np.float32)[None] * cm[:, None]
        bg[:] = sky
        # ground
        zg = -ALTITUDE_M
        down = d[:, 2] < -1e-5
        tg = np.where(down, (zg - O[2]) / np.where(down, d[:, 2], -1), np.inf)
        gx, gy = O[0] + tg * d[:, 0], O[1] + tg * d[:, 1]
        dist = np.where(down, tg, 1e9)
        foot = dist / cam.fx / np.maximum(-d[:, 2], 1e-3) / S
        g = down
        gxg, gyg, fg_ = gx[g], gy[g], foot[g]
        grass = lin(st["grass_rgb"]).astype(np.float32)
        conc = lin(st["concrete_rgb"]).astype(np.float32)
        n1 = nzs.sample(gxg, gyg, 6.0, octaves=6, footprint=fg_)
        n2 = nzs.sample(gxg + 311.0, gyg - 97.0, 40.0, octaves=3, footprint=fg_)
        col = grass[None] * (1 + 0.35 * n1[:, None]) * (1 + 0.3 * n2[:, None])
        dry = np.clip(n2 * 3 - 0.6, 0, 1)[:, None]
        col = col * (1 - dry) + lin((150, 140, 96)).astype(np.float32)[None] * dry
        rw = np.abs(gyg) < 22.5
        ccol = conc[None] * (1 + 0.10 * n1[:, None]) * (1 + 0.06 * n2[:, None])
        joint = ((np.abs(np.mod(gxg, 5.0) - 2.5) > 2.49 - fg_) | (np.abs(np.mod(gyg, 7.5) - 3.75) > 3.74 - fg_))
        ccol = np.where(joint[:, None], ccol * 0.8, ccol)
        paint = ((np.abs(gyg) < 0.45) & (np.mod(gxg + 3, 30.0) < 15.0)) | ((np.abs(gyg) > 21.6) & (np.abs(gyg) < 22.4))
        ccol = np.where(paint[:, None], lin((232, 232, 226)).astype(np.float32)[None], ccol)
        tyre = (np.abs(np.abs(gyg) - 4.5) < 1.2) & (nzs.sample(gxg * 0.2, gyg * 4.0, 1.0, octaves=2) > 0.2)
        ccol = np.where(tyre[:, None], ccol * 0.7, ccol)
        col = np.where(rw[:, None], ccol, col)
        # aircraft shadow (sun from behind the camera): a soft dark footprint
        sun = np.array(st["sun"]) / np.linalg.norm(st["sun"])
        sh = np.zeros(len(gxg), np.float32)
        for (xa, xb, yw) in ((self.rig["x_range"][0], self.rig["x_range"][1], 1.1),):
            hgt = 1.6
            ox, oy = -sun[0] / sun[2] * hgt, -sun[1] / sun[2] * hgt
            inside = (gxg - ox > xa) & (gxg - ox < xb) & (np.abs(gyg - oy) < yw)
            sh = np.maximum(sh, inside.astype(np.float32))
        light_g = st["ambient"] + st["sun_k"] * sun[2]
        col = col * (light_g * (1 - 0.55 * sh))[:, None]
        haze = 1 - np.exp(-dist[g] / 2500.0)
        col = col * (1 - haze[:, None]) + hz[None] * 0.9 * haze[:, None]
        bg[g] = col
        # tree line and far buildings just above the horizon
        tl = nzs.sample(az * 300.0, np.zeros_like(az), 1.0, octaves=4)
        top = np.radians(0.55 + 0.35 * tl + 0.25 * (np.sin(az * 37) > 0.93))
        trees = (el > -0.0004) & (el < top)
        tcol = lin(st["trees_rgb"]).astype(np.float32)[None] * (1 + 0.3 * nzs.sample(az * 2000, el * 2000, 1.0, octaves=2))[:, None]
        tcol = tcol * 0.8 + hz[None] * 0.2
        bg[trees] = tcol[trees]
        bg = bg.reshape(H * S, W * S, 3)

        def plane_layer(y0, tex, ppm, x0, z1):
            t = (y0 - O[1]) / d[:, 1]
            P = O[None] + t[:, None] * d
            mx = ((P[:, 0] - x0) * ppm - 0.5).astype(np.float32)
            my = ((z1 - P[:, 2]) * ppm - 0.5).astype(np.float32)
            mx[t < 0] = -1e6
            out = cv2.remap(tex, mx.reshape(H * S, W * S), my.reshape(H * S, W * S), cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0))
            return out

        near_tex = aircraft_textures(st, rng, self.rig)
        # the range plane y = 0: masts and plates (the targets are drawn on top, exactly)
        rp_ppm = 50.0
        xs = [s["x_m"] for s in self.survey] + [self.lamp[0]]
        rx0, rx1 = min(xs) - 2.0, max(xs) + 2.0
        rz0, rz1 = zg - 0.2, max(s["z_m"] for s in self.survey) + 2.0
        Wt, Ht = int((rx1 - rx0) * rp_ppm), int((rz1 - rz0) * rp_ppm)
        rtex = np.zeros((Ht, Wt, 4), np.float32)
        mast = np.append(lin(st["mast_rgb"]) * (st["ambient"] + 0.5 * st["sun_k"]), 1.0).astype(np.float32)
        plate = np.append(lin(st["plate_rgb"]) * (st["ambient"] + st["sun_k"] * sun[1]), 1.0).astype(np.float32)

        def rpoly(poly, colv, lw=0):
            p = np.array([[(x - rx0) * rp_ppm, (rz1 - z) * rp_ppm] for x, z in poly])
            ip = np.round(p * 16).astype(np.int32)
            if lw:
                cv2.polylines(rtex, [ip], False, tuple(float(c) for c in colv), lw, cv2.LINE_AA, 4)
            else:
                cv2.fillPoly(rtex, [ip], tuple(float(c) for c in colv), cv2.LINE_AA, 4)

        for s_ in self.survey:
            x, z = s_["x_m"], s_["z_m"]
            hw = st["plate_m"] / 2
            tall = z - zg > 4
            mw = 0.22 if tall else 0.10
            mx = x + (0.0 if not tall else rng.choice([-1, 1]) * 0.0)
            rpoly([(mx - mw, zg), (mx + mw, zg), (mx + mw, z + hw + (1.0 if tall else -0.2)), (mx - mw, z + hw + (1.0 if tall else -0.2))], mast)
            if tall:  # lattice bracing
                zz_ = zg
                while zz_ < z + hw:
                    rpoly([(mx - mw, zz_), (mx + mw, zz_ + 0.45)], mast * 0.6, lw=2)
                    zz_ += 0.45
            rpoly([(x - hw, z - hw), (x + hw, z - hw), (x + hw, z + hw), (x - hw, z + hw)], plate * 0.8)
            rpoly([(x - hw + 0.04, z - hw + 0.04), (x + hw - 0.04, z - hw + 0.04), (x + hw - 0.04, z + hw - 0.04), (x - hw + 0.04, z + hw - 0.04)], plate)
        lx, lz = self.lamp[0], self.lamp[2]
        rpoly([(lx - 0.05, zg), (lx + 0.05, zg), (lx + 0.05, lz), (lx - 0.05, lz)], mast)
        rpoly([(lx - 0.2, lz - 0.15), (lx + 0.2, lz - 0.15), (lx + 0.2, lz + 0.15), (lx - 0.2, lz + 0.15)], mast * 0.5)
        bg = over(bg, plane_layer(0.0, rtex, rp_ppm, rx0, rz1))
        fg = plane_layer(0.75, near_tex, AC_PPM, AC_X0, AC_Z1)
        self.bg = cv2.resize(bg, (W, H), interpolation=cv2.INTER_AREA)
        self.fg = cv2.resize(fg, (W, H), interpolation=cv2.INTER_AREA)
        # survey targets, exactly, at S = 8
        white, black = lin(st["white_rgb"]), lin(st["black_rgb"])
        lk = st["ambient"] + st["sun_k"] * sun[1]
        self.survey_uv = []
        for s_ in self.survey:
            c = np.array([s_["x_m"], 0.0, s_["z_m"]])
            polys = quadrant_polys(c, np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), s_["radius_m"], s_["phase"],
                                   s_["tilt"], white * lk, black * lk)
            uvc, _ = cam.project(c)
            self.survey_uv.append(uvc)
            self.draw_polys_into(self.bg, [(cam.project(p)[0], col) for p, col in polys], 8)
        # flash lamp on
        self.lamp_uv, _ = cam.project(self.lamp)
        self.static = over(self.bg, self.fg)
        yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
        rr = ((xx - cam.cx) ** 2 + (yy - cam.cy) ** 2) / (0.25 * (W * W + H * H))
        self.vignette = (1 - st["vignette"] * rr ** 1.2).astype(np.float32)[..., None]
        # fixed-pattern: column offsets and a few hot pixels
        self.fpn = (rng.normal(0, 0.0012, (1, W)) + np.zeros((H, 1))).astype(np.float32)
        hot = rng.integers(0, H * W, 40)
        self.fpn.ravel()[hot] += rng.uniform(0.05, 0.3, 40).astype(np.float32)

    def draw_polys_into(self, img, polys_uv, S):
        allp = np.vstack([p for p, _ in polys_uv])
        H, W = img.shape[:2]
        x0, y0 = max(0, int(np.floor(allp[:, 0].min())) - 2), max(0, int(np.floor(allp[:, 1].min())) - 2)
        x1, y1 = min(W, int(np.ceil(allp[:, 0].max())) + 3), min(H, int(np.ceil(allp[:, 1].max())) + 3)
        if x1 <= x0 or y1 <= y0:
            return
        lay = raster(polys_uv, (x0, y0, x1 - x0, y1 - y0), S)
        img[y0:y1, x0:x1] = over(img[y0:y1, x0:x1], lay)

    # --- the seat at one instant ------------------------------------------
    def seat_polys(self, t, frame_rng):
        st, cam = self.st, self.cam
        ev = self.traj.eval([t])
        R = seat_rotation(ev, 0)
        C = np.array([ev["x"][0], ev["y"][0], ev["z"][0]])
        sun = np.array(st["sun"]) / np.linalg.norm(st["sun"])
        nrm = R @ np.array([0, 1.0, 0])
        lk = st["ambient"] + st["sun_k"] * max(0.0, float(nrm @ sun))
        polys = []

        def add(poly_xz, y, colv, n=6):
            p = densify(poly_xz, n)
            P3 = np.stack([p[:, 0], np.full(len(p), y), p[:, 1]], 1)
            W3 = C + P3 @ R.T
            polys.append((cam.project(W3)[0], colv))

        r0, r1 = self.events.get("rocket_on", 0.16), self.events.get("rocket_off", 0.56)
        flame = None
        if r0 <= t <= r1:
            L = (0.55 + 0.35 * frame_rng.random()) * min(1.0, (t - r0) / 0.02)
            flame = (L, 0.07 + 0.03 * frame_rng.random())
        # stabilising parachutes: telescopic rods from the seat's back run out
        # to (-2.06, +-0.283, -0.55) in seat axes, canopies inflate at their tips
        td = self.events.get("drogues_deploy")
        if td is not None and t > td:
            ext = min(1.0, (t - td) / 0.03)
            inf = min(1.0, max(0.0, (t - td - 0.03) / 0.10))
            a0, a1 = np.array([-0.20, -0.10]), np.array([-2.06, -0.55])
            tip = a0 + ext * (a1 - a0)
            dvec = (a1 - a0) / np.linalg.norm(a1 - a0)
            nvec = np.array([-dvec[1], dvec[0]])
            for yd in (-0.283, 0.283):
                rod = [a0 + 0.012 * nvec, tip + 0.012 * nvec, tip - 0.012 * nvec, a0 - 0.012 * nvec]
                add(rod, yd, lin((60, 60, 60)) * lk, n=2)
                if inf > 0:
                    rr = 0.15 * inf
                    can = [tip + dvec * (0.02 + 0.12 * inf * math.sin(a_)) + nvec * rr * math.cos(a_)
                           for a_ in np.linspace(0, np.pi, 16)]
                    add(can, yd, lin((232, 120, 40) if yd > 0 else (200, 200, 196)) * lk, n=2)
        # the headrest leaves at its jettison: a free body from then on
        tj = self.events.get("headrest_jettison")
        hr_free = tj is not None and t > tj
        if hr_free:
            if not hasattr(self, "_hr0"):
                e0 = self.traj.eval([tj - 1e-3, tj, tj + 1e-3])
                Ps = []
                for k in range(3):
                    Rk = seat_rotation(e0, k)
                    Ps.append(np.array([e0["x"][k], e0["y"][k], e0["z"][k]]) + Rk @ np.array([0.0, 0.0, 1.31]))
                Rj = seat_rotation(e0, 1)
                vj = (Ps[2] - Ps[0]) / 2e-3 + Rj @ np.array([0.0, 0.0, 6.0])
                self._hr0 = (Ps[1], vj, e0["th"][1], e0["roll"][1], e0["yaw"][1])
            P0, v0, th0, ro0, ya0 = self._hr0
            dt_ = t - tj
            Ph = P0 + v0 * dt_ + np.array([0, 0, -4.9]) * dt_ * dt_
            Rh = rot_seat(th0 + 150.0 * dt_, ro0, ya0)
            hp = densify(next(p_ for n_, _, p_, _ in self.parts if n_ == "headrest"), 6)
            P3 = np.stack([hp[:, 0], np.zeros(len(hp)), hp[:, 1] - 1.31], 1)
            polys.append((cam.project(Ph + P3 @ Rh.T)[0], lin(st["seat_dark_rgb"]) * lk))
        for name, y, poly, alb in self.parts:
            if name == "headrest" and hr_free:
                continue
            if name == "panel" and flame is not None:
                add(flame_poly(flame[0], flame[1]), 0.04, lin((255, 170, 60)) * 3.0)
                add(flame_poly(flame[0] * 0.6, flame[1] * 0.5), 0.045, np.array([4.0, 6.0, 7.0]))
            add(poly, y, alb * lk)
        white, black = lin(st["white_rgb"]) * lk, lin(st["black_rgb"]) * lk
        ax, az = R @ np.array([1.0, 0, 0]), R @ np.array([0, 0, 1.0])
        for (name, xe, ye, ze, r) in st["seat_targets"]:
            c = C + R @ np.array([xe, ye + 0.001, ze])
            for p, col in quadrant_polys(c, ax, az, r, self.seat_phase[name], self.seat_tilt[name], white, black):
                polys.append((cam.project(p)[0], col))
        return polys, flame is not None

    def truth_at(self, t):
        ev = self.traj.eval([t])
        R = seat_rotation(ev, 0)
        C = np.array([ev["x"][0], ev["y"][0], ev["z"][0]])
        xe = R @ np.array([1.0, 0, 0])
        th_proj = math.degrees(math.atan2(xe[2], xe[0]))
        # unwrap onto the input's theta
        th_in = ev["th"][0]
        th_proj += 360.0 * round((th_in - th_proj) / 360.0)
        return C, R, th_proj, ev

    # --- one frame ---------------------------------------------------------
    def render_frame(self, i):
        st = self.st
        W, H = st["size"]
        fr = np.random.default_rng([self.seed_base, i])
        t = (i - self.ign) / self.fps
        img = self.static.copy()
        # seat layer over the exposure (motion blur)
        nsub = st["subframes"]
        ts = t + (np.arange(nsub) + 0.5 - nsub / 2) / nsub * st["shutter_s"]
        sub = []
        boxes = []
        flaming = False
        for tt in ts:
            polys, fl = self.seat_polys(tt, fr)
            flaming |= fl
            allp = np.vstack([p for p, _ in polys])
            boxes.append((allp.min(0), allp.max(0)))
            sub.append(polys)
        lo = np.min([b[0] for b in boxes], 0)
        hi = np.max([b[1] for b in boxes], 0)
        marg = 30 if flaming else 4
        x0, y0 = max(0, int(lo[0]) - marg), max(0, int(lo[1]) - marg)
        x1, y1 = min(W, int(hi[0]) + marg + 2), min(H, int(hi[1]) + marg + 2)
        # smoke over the whole frame at quarter resolution
        q = 4
        tau = self.smoke_tau(t, (H // q, W // q), q) if self.puffs else None
        if tau is not None:
            tau = cv2.resize(tau, (W, H), interpolation=cv2.INTER_LINEAR)
            tex = self.smoke_noise
            tau = tau * tex
            a = (1 - np.exp(-tau))[..., None]
            scol = (lin((222, 220, 214)) * (st["ambient"] + 0.6 * st["sun_k"])).astype(np.float32)
            base = self.bg * (1 - a) + scol * a
            img = over(base, self.fg)
        else:
            base = self.bg
        if x1 > x0 and y1 > y0:
            roi = (x0, y0, x1 - x0, y1 - y0)
            acc = np.zeros((y1 - y0, x1 - x0, 4), np.float32)
            for polys in sub:
                acc += raster(polys, roi, 6)
            acc /= nsub
            reg = over(base[y0:y1, x0:x1], acc)
            if flaming:  # glow around the flame: blur of the over-bright part
                hot = np.clip(acc[..., :3] - 1.0, 0, None)
                reg = reg + cv2.GaussianBlur(hot, (0, 0), 6.0) * 0.35
            img[y0:y1, x0:x1] = over(reg, self.fg[y0:y1, x0:x1])
        if st["flash"] and 0 <= t < 2.0 / self.fps:
            lu, lv = self.lamp_uv
            yy, xx = np.mgrid[0:H, 0:W]
            rr = (xx - lu) ** 2 + (yy - lv) ** 2
            img = img + (6.0 * np.exp(-rr / (2 * 3.0 ** 2)) + 0.4 * np.exp(-rr / (2 * 40.0 ** 2)))[..., None].astype(np.float32)
            img = img * 1.04
        return self.sensor(img, fr)

    def sensor(self, img, fr):
        st = self.st
        H, W = img.shape[:2]
        img = cv2.GaussianBlur(img, (0, 0), st["optics_sigma_px"])
        gain = st["exposure"] * (1 + st["flicker"] * fr.normal())
        img = img * self.vignette * gain
        if st["bayer"]:  # RGGB mosaic: one colour per photosite
            m = np.empty((H, W), np.float32)
            m[0::2, 0::2] = img[0::2, 0::2, 2]
            m[0::2, 1::2] = img[0::2, 1::2, 1]
            m[1::2, 0::2] = img[1::2, 0::2, 1]
            m[1::2, 1::2] = img[1::2, 1::2, 0]
            m = np.clip(m, 0, 1.5)
            sig = np.sqrt(m / st["full_well"] + st["read_noise"] ** 2)
            m = m + sig * fr.standard_normal((H, W), dtype=np.float32) + self.fpn
            m8 = to_srgb8(m)
            return cv2.cvtColor(m8, cv2.COLOR_BayerBG2BGR_EA)
        sig = np.sqrt(np.clip(img, 0, 1.5) / st["full_well"] + st["read_noise"] ** 2)
        img = img + sig * fr.standard_normal(img.shape, dtype=np.float32) + self.fpn[..., None]
        return to_srgb8(img)

    # --- truth ---------------------------------------------------------------
    def target_truth(self, i):
        st, cam = self.st, self.cam
        W, H = st["size"]
        t = (i - self.ign) / self.fps
        C, R, th, ev = self.truth_at(t)
        rows = []
        ax, az = R @ np.array([1.0, 0, 0]), R @ np.array([0, 0, 1.0])
        for (name, xe, ye, ze, r) in st["seat_targets"]:
            c = C + R @ np.array([xe, ye, ze])
            uv, _ = cam.project(c)
            ring = c + r * (np.cos(np.linspace(0, 2 * np.pi, 24))[:, None] * ax +
                            np.sin(np.linspace(0, 2 * np.pi, 24))[:, None] * az)
            ruv, _ = cam.project(ring)
            pts = np.vstack([uv[None], ruv])
            inside = (pts[:, 0] >= 0) & (pts[:, 0] <= W - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= H - 1)
            occ = 0.0
            ok = inside.all()
            if inside.any():
                pi = np.clip(np.round(pts).astype(int), 0, [W - 1, H - 1])
                occ = float(np.mean(self.fg[pi[:, 1], pi[:, 0], 3] > 0.5))
            rad_px = float(np.mean(np.hypot(*(ruv - uv).T)))
            nrm = R @ np.array([0, 1.0, 0])
            facing = float(nrm @ (cam.pos - c) / np.linalg.norm(cam.pos - c))
            vis = int(ok and occ < 0.05 and facing > 0.2)
            rows.append((name, "seat", uv[0], uv[1], rad_px, int(ok), occ, facing, vis))
        return t, C, th, ev, rows


# ----------------------------------------------------------------------------


def read_events(traj_path):
    ev = {}
    p = os.path.join(os.path.dirname(os.path.abspath(traj_path)), "events.json")
    if os.path.exists(p):
        with open(p) as fh:
            ev = json.load(fh)
    return ev


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("traj")
    ap.add_argument("out_case_dir")
    ap.add_argument("--style", default="range-b", choices=sorted(STYLES))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--frames", type=int, default=None,
                    help="number of frames (default: ignition_frame + 1.5 s + 8)")
    ap.add_argument("--t-end", type=float, default=1.5, help="film length after ignition, s")
    ap.add_argument("--film-name", default="film.avi")
    ap.add_argument("--id", default=None)
    ap.add_argument("--rocket", default=None, help="T0,T1: rocket burn, s (default events.json or 0.16,0.56)")
    ap.add_argument("--headrest", type=float, default=None, help="headrest jettison time, s (default events.json; <0: never)")
    ap.add_argument("--drogues", type=float, default=None, help="stabilising parachutes' deployment, s (default events.json; <0: never)")
    ap.add_argument("--rail-exit", type=float, default=None)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                    help="override a style parameter, e.g. --set 'dist=[0,0,0,0,0]' --set flash=false "
                         "(keys: see STYLES in this file); recorded in truth/render.json")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args()

    st = dict(STYLES[a.style])
    for kv in a.set:
        k, _, v = kv.partition("=")
        if k not in st:
            sys.exit(f"--set: unknown style parameter {k!r} (known: {', '.join(sorted(st))})")
        val = json.loads(v)
        st[k] = tuple(val) if isinstance(val, list) else val
    rng = np.random.default_rng(a.seed)
    traj_d = read_traj(a.traj)
    traj = Trajectory(traj_d)
    fps = st["fps"]
    ign = st["ignition_frame"]
    frames = a.frames if a.frames else int(ign + round(a.t_end * fps) + 8)
    events = read_events(a.traj)
    t_last = (frames - 1 - ign) / fps
    if t_last > traj_d["t"][-1] + 1e-9:
        print(f"warning: {a.traj} ends at {traj_d['t'][-1]:.4f} s and the film at {t_last:.4f} s: "
              f"the seat is held still for the frames beyond", file=sys.stderr, flush=True)
    if a.rocket:
        r0, r1 = map(float, a.rocket.split(","))
        events["rocket_on"], events["rocket_off"] = r0, r1
    if a.rail_exit is not None:
        events["rail_exit"] = a.rail_exit
    for key, val in (("headrest_jettison", a.headrest), ("drogues_deploy", a.drogues)):
        if val is not None:
            if val < 0:
                events.pop(key, None)
            else:
                events[key] = val

    out = os.path.abspath(a.out_case_dir)
    truth = os.path.join(os.path.dirname(out), "truth")
    for dname in (out, truth):
        if os.path.exists(dname) and os.listdir(dname) and not a.force:
            sys.exit(f"{dname} is not empty (use --force)")
        os.makedirs(dname, exist_ok=True)

    t0 = time.time()
    sc = Scene(st, traj, rng, frames, fps, ign, events)
    sc.seed_base = a.seed
    sc.build_static()
    H, W = st["size"][1], st["size"][0]
    # a smoke texture (static in the image; smoke is soft anyway)
    sc.smoke_noise = (0.6 + 0.8 * np.clip(Noise2D(rng, 256).sample(
        *np.mgrid[0:H, 0:W][::-1].astype(np.float32), 24.0, octaves=4) * 0.8 + 0.5, 0, 1)).astype(np.float32)
    print(f"static scene in {time.time() - t0:.1f} s; camera at {sc.cam.pos.round(2)}, D {sc.D:.1f} m", flush=True)

    film = os.path.join(out, a.film_name)
    vw = cv2.VideoWriter(film, cv2.CAP_OPENCV_MJPEG, cv2.VideoWriter_fourcc(*"MJPG"), fps, (W, H))
    if not vw.isOpened():
        sys.exit("cannot open the video writer")
    vw.set(cv2.VIDEOWRITER_PROP_QUALITY, st["quality"])
    ftraj = open(os.path.join(truth, "trajectory.csv"), "w")
    ftraj.write("frame,t_s,x_m,y_m,z_m,theta_deg,roll_deg,yaw_deg,u_C_px,v_C_px,n_seat_targets_visible\n")
    ftgt = open(os.path.join(truth, "targets.csv"), "w")
    ftgt.write("frame,t_s,target,kind,u_px,v_px,radius_px,in_frame,occluded_frac,facing,visible\n")
    for i in range(frames):
        frame = sc.render_frame(i)
        vw.write(frame)
        t, C, th, ev, rows = sc.target_truth(i)
        uvC, _ = sc.cam.project(C)
        nvis = sum(r[-1] for r in rows)
        ftraj.write(f"{i},{t:.6f},{C[0]:.6f},{C[1]:.6f},{C[2]:.6f},{th:.5f},{ev['roll'][0]:.5f},"
                    f"{ev['yaw'][0]:.5f},{uvC[0]:.4f},{uvC[1]:.4f},{nvis}\n")
        for (name, kind, u, v, rp, inf, occ, fac, vis) in rows:
            ftgt.write(f"{i},{t:.6f},{name},{kind},{u:.4f},{v:.4f},{rp:.3f},{inf},{occ:.3f},{fac:.3f},{vis}\n")
        for s_, uv in zip(sc.survey, sc.survey_uv):
            ftgt.write(f"{i},{t:.6f},{s_['name']},survey,{uv[0]:.4f},{uv[1]:.4f},"
                       f"{s_['radius_m'] * sc.cam.fx / sc.D:.3f},1,0.000,1.000,1\n")
        if i % 50 == 0:
            print(f"frame {i}/{frames} ({time.time() - t0:.0f} s)", flush=True)
    vw.release()
    ftraj.close()
    ftgt.close()
    write_case(a, st, sc, out, truth, frames, film, rng)
    shutil.copy(a.traj, os.path.join(truth, "input_trajectory.csv"))
    print(f"wrote {film} ({frames} frames) in {time.time() - t0:.0f} s; truth in {truth}")


def write_case(a, st, sc, out, truth, frames, film, rng):
    cam = sc.cam
    cid = a.id or f"oracle-{a.style}-s{a.seed}"
    lines = ["format: ejectid-case/1", f"id: {cid}", "seat: k36dm", "film:",
             f"  file: {os.path.basename(film)}", f"  fps: {st['fps']:.1f}",
             f"  ignition_frame: {float(st['ignition_frame']):.1f}",
             "camera:", f"  fx: {cam.fx:.3f}", f"  fy: {cam.fy:.3f}", f"  cx: {cam.cx:.3f}", f"  cy: {cam.cy:.3f}",
             "  dist: [" + ", ".join(f"{k:.5f}" for k in cam.dist) + "]", "survey:"]
    srows = ["name,x_m,z_m,radius_m,u_px,v_px,u_guess_px,v_guess_px,black_quarters"]
    for s_, uv in zip(sc.survey, sc.survey_uv):
        off = rng.normal(0, 2.5, 2)
        off = np.sign(off) * np.clip(np.abs(off), 1.0, 5.0)
        gu, gv = uv + off
        lines.append(f"  - {{name: {s_['name']}, x_m: {s_['x_m']:.3f}, z_m: {s_['z_m']:.3f}, "
                     f"radius_m: {s_['radius_m']:.2f}, u_px: {gu:.1f}, v_px: {gv:.1f}}}")
        srows.append(f"{s_['name']},{s_['x_m']:.3f},{s_['z_m']:.3f},{s_['radius_m']},{uv[0]:.4f},{uv[1]:.4f},"
                     f"{gu:.1f},{gv:.1f},{'1+3' if s_['phase'] == 0 else '2+4'}")
    lines.append("targets:")
    for (name, xe, ye, ze, r) in st["seat_targets"]:
        lines.append(f"  - {{name: {name}, x_es_m: {xe:.3f}, y_es_m: {ye:.3f}, z_es_m: {ze:.3f}, radius_m: {r:.3f}}}")
    lines += ["flight:", "  speed_mps: 0.0", "  alpha_deg: 0.0", "  pitch_deg: 0.0", "  bank_deg: 0.0",
              f"  altitude_m: {ALTITUDE_M}", "  wind_mps: null", ""]
    with open(os.path.join(out, "case.yaml"), "w") as fh:
        fh.write("\n".join(lines))
    with open(os.path.join(truth, "survey.csv"), "w") as fh:
        fh.write("\n".join(srows) + "\n")
    with open(os.path.join(truth, "camera.json"), "w") as fh:
        json.dump(cam.to_json(), fh, indent=1)
    info = dict(style=a.style, seed=a.seed, overrides=a.set, frames=frames, fps=st["fps"], ignition_frame=st["ignition_frame"],
                film=film, distance_m=sc.D, events=sc.events, t_frame="t = (frame - ignition_frame) / fps",
                seat_target_black_quarters={k: ("1+3" if v == 0 else "2+4") for k, v in sc.seat_phase.items()},
                seat_target_tilt_deg={k: math.degrees(v) for k, v in sc.seat_tilt.items()},
                lamp_m=sc.lamp.tolist(), style_params={k: v for k, v in st.items() if k != "seat_targets"},
                seat_targets=st["seat_targets"])
    with open(os.path.join(truth, "render.json"), "w") as fh:
        json.dump(info, fh, indent=1, default=float)


if __name__ == "__main__":
    main()

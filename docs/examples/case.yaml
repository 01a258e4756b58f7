# A complete case.yaml (format: docs/formats.md; step by step: docs/own-film.md).
# A 0-0 firing on a rig at the runway, filmed at 500 fps by a camera 45 m to
# the pilot's left. Put this file in the case folder beside the film.
# Units are SI unless a name says otherwise (_deg, _px).

format: ejectid-case/1        # required, exactly this
id: rig-k36-zero-zero-01      # free text; appears in the reports
seat: k36dm                   # the built-in K-36DM; or the name of a seat file in
                              # this folder (seat: seat.yaml, model/seats/README.md)

film:
  file: film.mkv              # in this folder: any video OpenCV's FFmpeg backend
                              # reads, or a folder of numbered PNG/JPEG frames
  fps: 500.0                  # the camera's nominal rate (timestamps.csv, if
                              # present, gives each frame's time instead)
  ignition_frame: 12.0        # the frame at t = 0 (fractional allowed); leave
                              # it out and the digitiser finds the charge's flash

camera:                       # optional: OpenCV pinhole + distortion from a lens
  fx: 2400.0                  # calibration. Give it when the camera looks square
  fy: 2400.0                  # on to the plane y = 0: the focal length cannot be
  cx: 1023.5                  # estimated from the survey then.
  cy: 975.5                   # (image 2048 x 1952 px)
  dist: [-0.052, 0.011, 0.0, 0.0, 0.0]   # k1 k2 p1 p2 k3; optional

# Reference targets in the plane y = 0 (the vertical plane through C0 along the
# direction of flight), world frame: x forward from C0, z up from C0 (the ground
# is at z = -altitude_m). At least 4, not on one line; at least 4 need u_px/v_px,
# their position in the film's first frame, read off to a few pixels.
survey:
  - {name: P1, x_m: -12.0, z_m: -1.5, radius_m: 0.35, u_px: 1662.0, v_px: 1694.0}
  - {name: P2, x_m: -12.0, z_m: 10.0, radius_m: 0.35, u_px: 1665.0, v_px: 1081.0}
  - {name: P3, x_m: -12.0, z_m: 20.0, radius_m: 0.35}
  - {name: P4, x_m: -12.0, z_m: 28.0, radius_m: 0.35}
  - {name: P5, x_m: 12.0, z_m: -1.5, radius_m: 0.35, u_px: 385.0, v_px: 1696.0}
  - {name: P6, x_m: 12.0, z_m: 10.0, radius_m: 0.35, u_px: 382.0, v_px: 1083.0}
  - {name: P7, x_m: 12.0, z_m: 20.0, radius_m: 0.35}
  - {name: P8, x_m: 12.0, z_m: 28.0, radius_m: 0.35}

# Targets on the seat's left side plate (facing the camera), in seat axes from
# C, the lower rollers: x_es forward along the seat base, y_es to the pilot's
# left, z_es up the seat back. On parts that stay with the seat (not the
# headrest, which leaves at about 1 s). Four or more, spread in depth and height.
targets:
  - {name: base_front, x_es_m: 0.40, y_es_m: 0.30, z_es_m: 0.10, radius_m: 0.16}
  - {name: base_rear, x_es_m: -0.04, y_es_m: 0.30, z_es_m: 0.10, radius_m: 0.16}
  - {name: back, x_es_m: -0.03, y_es_m: 0.30, z_es_m: 0.55, radius_m: 0.16}
  - {name: back_top, x_es_m: -0.03, y_es_m: 0.30, z_es_m: 0.95, radius_m: 0.16}

flight:                       # the aircraft (here: the rig) at ignition
  speed_mps: 0.0              # [0, 1000]
  alpha_deg: 0.0              # angles in [-180, 180]
  pitch_deg: 0.0
  bank_deg: 0.0               # right wing down +
  altitude_m: 2.6             # height of C0 above the ground: the cockpit's height
  wind_mps: null              # headwind (air moving towards -x) if measured;
                              # null: unknown, and identify fits it

atmosphere:                   # optional; ISA sea level when absent
  temperature_K: 281.15       # at the ground
  pressure_Pa: 100600.0

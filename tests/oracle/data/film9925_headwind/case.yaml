format: ejectid-case/1
id: undeclared_wind
seat: seat.yaml
film:
  file: film.avi
  fps: 500.0
  ignition_frame: 12.0
camera:
  fx: 2053.944
  fy: 2054.581
  cx: 502.464
  cy: 638.024
  dist:
  - -0.04
  - 0.016
  - 0.0
  - 0.0
  - 0.0
survey:
- name: S1
  x_m: -7.711
  z_m: 0.682
  radius_m: 0.35
  u_px: 736.1
  v_px: 1124.3
- name: S2
  x_m: 5.926
  z_m: 9.821
  radius_m: 0.35
  u_px: 325.7
  v_px: 836.4
- name: S3
  x_m: -9.834
  z_m: 13.714
  radius_m: 0.35
  u_px: 792.0
  v_px: 726.2
- name: S4
  x_m: 11.201
  z_m: 21.324
  radius_m: 0.35
  u_px: 181.2
  v_px: 501.3
- name: S5
  x_m: 14.999
  z_m: 31.901
  radius_m: 0.35
  u_px: 84.6
  v_px: 220.2
- name: S6
  x_m: -15.974
  z_m: 36.911
  radius_m: 0.35
  u_px: 942.9
  v_px: 112.2
targets:
- name: head
  x_es_m: 0.08
  y_es_m: 0.31
  z_es_m: 0.95
  radius_m: 0.17
- name: base
  x_es_m: 0.35
  y_es_m: 0.31
  z_es_m: 0.1
  radius_m: 0.17
flight:
  speed_mps: 0.0
  alpha_deg: 0.0
  pitch_deg: 0.0
  bank_deg: 0.0
  altitude_m: 2.6
  wind_mps: 0.0

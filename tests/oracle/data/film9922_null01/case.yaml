format: ejectid-case/1
id: null-01
seat: seat.yaml
film:
  file: film.avi
  fps: 500.0
  ignition_frame: 12.0
camera:
  fx: 2061.493
  fy: 2062.188
  cx: 517.18
  cy: 638.789
  dist:
  - -0.04
  - 0.016
  - 0.0
  - 0.0
  - 0.0
survey:
- name: S1
  x_m: 9.525
  z_m: 0.93
  radius_m: 0.35
  u_px: 227.9
  v_px: 1120.8
- name: S2
  x_m: -10.726
  z_m: 3.039
  radius_m: 0.35
  u_px: 840.8
  v_px: 1051.6
- name: S3
  x_m: -11.585
  z_m: 13.956
  radius_m: 0.35
  u_px: 854.5
  v_px: 732.5
- name: S4
  x_m: 13.255
  z_m: 25.176
  radius_m: 0.35
  u_px: 152.6
  v_px: 429.7
- name: S5
  x_m: -12.329
  z_m: 27.827
  radius_m: 0.35
  u_px: 854.3
  v_px: 359.1
- name: S6
  x_m: -16.01
  z_m: 34.725
  radius_m: 0.35
  u_px: 949.5
  v_px: 178.8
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

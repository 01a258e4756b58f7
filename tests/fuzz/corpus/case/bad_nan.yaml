format: ejectid-case/1
id: range-2018-03            # free text, used in reports
seat: k36dm
film:
  file: film.mkv
  fps: .nan
  ignition_frame: 12.0
camera:
  fx: 1450.0
  fy: 1450.0
  cx: 640.0
  cy: 360.0
  dist: [-0.1, 0.01, 0.0, 0.0, 0.0]
survey:
  - {name: P1, x_m: -6.0, z_m: 0.0, radius_m: 0.35, u_px: 1101.0, v_px: 655.1}
  - {name: P2, x_m: 14.0, z_m: 0.0, radius_m: 0.35, u_px: 212.4, v_px: 650.2}
  - {name: P3, x_m: -6.0, z_m: 30.0, radius_m: 0.35}
  - {name: P4, x_m: 14.0, z_m: 30.0, radius_m: 0.35}
targets:
  - {name: head, x_es_m: 0.10, y_es_m: 0.30, z_es_m: 0.95, radius_m: 0.06}
  - {name: base, x_es_m: 0.35, y_es_m: 0.30, z_es_m: 0.05, radius_m: 0.06}
flight:
  speed_mps: 0.0
  alpha_deg: 0.0
  pitch_deg: 0.0
  bank_deg: 0.0
  altitude_m: 2.6
  wind_mps: null
atmosphere:
  temperature_K: 288.15
  pressure_Pa: 101325.0

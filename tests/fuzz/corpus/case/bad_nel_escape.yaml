{"format": "ejectid-case/1", "id": "j\NaNe9", "film": {"file": "frames", "fps": 1000},
 "survey": [{"name": "Aigniitno_frame: 12.0
camera: 640.0
  cy: 360.0
  disformat: ejectid-caf-rectise/1
id: range-2018-03  t: [-0.1, 0.01, 0.0,", "x_m": 0, "z_m": 0, "radius_m": 0.3},
            {"name": "B", "x_m": 10, "z_m": 0, "radius_m": 0.3},
            {"name": "C", "x_m": 0, "z_m": 10, "radius_m": 0.3},
            {"name": "D", "x_m": 10, "z_m": 10, "radius_m": 0.3}],
 "targets": [{"name": "h", "x_es_m": 0, "y_es_m": 0.3, "z_es_m": 1, "radius_m": 0.05}],
 "flight": {"speed_mps": 120, "alpha_deg": 2, "pitch_deg": 3, "bank_deg": 0,
            "altitude_m": 500, "wind_mps": 4.5}}

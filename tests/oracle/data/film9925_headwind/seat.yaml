format: ejectid-seat/1
name: k36dm
parameters:
  m_pilot_kg:
    value: 78
    source: 'paper, Table 1; sd: the range''s stated tolerance'
    sd: 0.900666
  m_seat_kg:
    value: 125
    source: 'paper, Table 1 (seat at launch: charges, headrest and container included);
      sd: the range''s stated tolerance'
    sd: 1.44338
  m_stage1_kg:
    value: 8
    source: paper, Table 1
  m_stage2_kg:
    value: 3.7
    source: paper, Table 1
  m_headrest_kg:
    value: 18.5
    source: paper, Table 1
  m_container_kg:
    value: 9
    source: paper, Table 1
  I_x_kgm2:
    value: 33.78
    source: 'paper, Table 1; sd: the range''s stated tolerance'
    sd: 0.975145
  I_y_kgm2:
    value: 38.97
    source: 'paper, Table 1; sd: the range''s stated tolerance'
    sd: 1.12497
  I_z_kgm2:
    value: 13.68
    source: 'paper, Table 1; sd: the range''s stated tolerance'
    sd: 0.394908
  I_xz_kgm2:
    value: -8
    source: 'paper, Table 1 (its axes: z down)'
  x_mc_m:
    value: 0.15
    source: 'assumption: the pilot (78 kg, ~0.30 m forward of the rails) and the seat
      structure (125 kg, ~0.05 m) together; it sets the phase II rotation; sd: the
      range''s stated tolerance'
    sd: 0.0057735
  z_mc_m:
    value: 0.4
    source: 'assumption: centre of mass ~0.4 m above the lower rollers, which sit
      at the seat pan; sd: the range''s stated tolerance'
    sd: 0.0057735
  x_pilot_m:
    value: 0.3
    source: 'assumption: the pilot''s own centre of mass ~0.30 m forward of the rails,
      as x_mc_m''s source takes it'
  z_pilot_m:
    value: 0.55
    source: 'assumption: the seated pilot''s centre of mass ~0.55 m above the lower
      rollers, between seat pan and shoulders'
  k_pilot_m:
    value: 0.3
    source: 'assumption: a seated pilot''s radius of gyration about his own centre
      of mass, ~0.3 m on every axis'
  x_stage1_m:
    value: -0.05
    source: 'assumption: catapult tube inside the seat back'
  z_stage1_m:
    value: 0.5
    source: 'assumption: catapult charge mid-height of the seat back'
  x_stage2_m:
    value: 0.1
    source: 'assumption: rocket charge under the seat pan'
  z_stage2_m:
    value: -0.05
    source: 'assumption: rocket charge under the seat pan'
  x_headrest_m:
    value: 0.02
    source: 'assumption: headrest at the top of the seat back'
  z_headrest_m:
    value: 1.05
    source: 'assumption: headrest at the top of the seat back'
  rail_length_m:
    value: 1.045
    source: paper, Table 2
  l1_m:
    value: 0.65
    source: 'assumption: upper rollers ~0.4 m above the lower ones, so they leave
      0.4 m before the end of the 1.045 m rails'
  l_p_m:
    value: 0.95
    source: 'assumption: the rods and stabilising parachutes are released near the
      end of the rails'
  phi_es_deg:
    value: 16.0
    source: 'assumption: MiG-29 seat rails inclined ~16 deg aft (the spec''s example
      has theta 16 deg at rest)'
  phi_II_deg:
    value: 18.0
    source: 'assumption: chosen so that the paper''s 33 kN T_II gives its n_x of 5-6
      g (33 kN sin 18 deg / 195 kg = 5.3 g)'
  S_es_m2:
    value: 0.69
    source: paper, Table 2
  d_es_m:
    value: 1.24
    source: paper, Table 2
  w_es_m:
    value: 0.55
    source: 'assumption: seat width of a K-36 class seat'
  S_p_m2:
    value: 0.06
    source: paper, Table 2
  C_xp:
    value: 1.4
    source: paper, section 4.1
  h_p_x_m:
    value: -2.06
    source: paper, Table 2
  h_p_y_m:
    value: 0.283
    source: paper, Table 2 (+-)
  h_p_z_m:
    value: -0.55
    source: paper, Table 2
  chute_fill_m:
    value: 20.0
    source: 'assumption: inflation over ~20 m of air path, so the parachutes act within
      ~0.1 s at 200 m/s but stay weak over the slow 0-0 climb, where the film shows
      a steady rotation (physics notes)'
  chute_delay_s:
    value: 0.0
    source: 'assumption: inflation starts when the rods release them at l_p'
  C_D:
    value: 2.0
    source: paper, section 4.1 (eq. 37)
  T_I_N:
    value: 27000
    source: 'paper, section 4.2: the estimated catapult force'
  t_I_s:
    value: 0.15
    source: 'assumption: the description''s ''about 0.2 s'' shortened to 0.15 s so
      that the paper''s own 27 kN gives its 18 m/s at burn-out and 13 g (velocity
      rising linearly, constant force); the catapult stroke (1.3 m) outruns the 1.045
      m rails by the telescoping tube'
  T_II_0_N:
    value: 30000
    source: 'assumption: profile shape (paper''s Fig. 11 is lost) with the paper''s
      33 kN peak, sized so that the burn adds the paper''s ~12 m/s of vertical speed
      (18 -> 30 m/s)'
  T_II_1_N:
    value: 33000
    source: 'paper, section 4.2: ''not less than 3300 daN'' as the peak'
  T_II_2_N:
    value: 24000
    source: 'assumption: decaying profile, see T_II_0_N'
  T_II_3_N:
    value: 6000
    source: 'assumption: decaying profile, see T_II_0_N'
  T_II_4_N:
    value: 2000
    source: 'assumption: decaying profile, see T_II_0_N'
  T_II_5_N:
    value: 0
    source: 'assumption: burn-out'
  t_II_s:
    value: 0.4
    source: paper, section 4.2
  t_hr_s:
    value: 1.0
    source: 'assumption: headrest (with the main parachute) jettisoned at 1.0 s at
      low speed'
  t_sep_s:
    value: 1.6
    source: 'assumption: the main parachute pulls the pilot from the seat 0.6 s after
      the headrest leaves'
  CdS_main_m2:
    value: 40.0
    source: 'assumption: ~50 m^2 canopy with C_D ~0.8'
  CdS_pilot_m2:
    value: 0.8
    source: 'assumption: a tumbling pilot'
  main_fill_m:
    value: 60.0
    source: 'assumption: canopy filling distance ~ 8 diameters'
  CA_scale:
    value: 1
    source: 'nominal: table as given'
  CA_offset:
    value: 0
    source: 'nominal: table as given'
  CN_scale:
    value: 1
    source: 'nominal: table as given'
  CN_offset:
    value: 0
    source: 'nominal: table as given'
  Cm_scale:
    value: 1
    source: 'nominal: table as given'
  Cm_offset:
    value: 0
    source: 'nominal: table as given'
aero:
  source: 'assumption: flat-plate-like tables over the whole circle (no public K-36
    table; the paper''s Figs. 5-10 are lost): C_A(0) 0.6, C_A(180) -0.8, C_N peaking
    0.55 at 90 deg, C_m +-0.05 weakly unstable near 0 and 180 deg (physics notes);
    side tables of the same kind'
  alpha_deg:
    start: -180
    step: 15
  C_A:
  - -0.8
  - -0.7761
  - -0.7062
  - -0.595
  - -0.45
  - -0.2812
  - -0.1
  - 0.0812
  - 0.25
  - 0.395
  - 0.5062
  - 0.5761
  - 0.6
  - 0.5761
  - 0.5062
  - 0.395
  - 0.25
  - 0.0812
  - -0.1
  - -0.2812
  - -0.45
  - -0.595
  - -0.7062
  - -0.7761
  C_N:
  - -0.0
  - -0.1424
  - -0.275
  - -0.3889
  - -0.4763
  - -0.5313
  - -0.55
  - -0.5313
  - -0.4763
  - -0.3889
  - -0.275
  - -0.1424
  - 0.0
  - 0.1424
  - 0.275
  - 0.3889
  - 0.4763
  - 0.5313
  - 0.55
  - 0.5313
  - 0.4763
  - 0.3889
  - 0.275
  - 0.1424
  C_m:
  - 0.0
  - 0.025
  - 0.0433
  - 0.05
  - 0.0433
  - 0.025
  - -0.0
  - -0.025
  - -0.0433
  - -0.05
  - -0.0433
  - -0.025
  - 0.0
  - 0.025
  - 0.0433
  - 0.05
  - 0.0433
  - 0.025
  - 0.0
  - -0.025
  - -0.0433
  - -0.05
  - -0.0433
  - -0.025
  beta_deg:
    start: -90
    step: 15
  C_y:
  - 0.45
  - 0.4347
  - 0.3897
  - 0.3182
  - 0.225
  - 0.1165
  - -0.0
  - -0.1165
  - -0.225
  - -0.3182
  - -0.3897
  - -0.4347
  - -0.45
  C_l:
  - 0.03
  - 0.029
  - 0.026
  - 0.0212
  - 0.015
  - 0.0078
  - -0.0
  - -0.0078
  - -0.015
  - -0.0212
  - -0.026
  - -0.029
  - -0.03
  C_n:
  - -0.03
  - -0.029
  - -0.026
  - -0.0212
  - -0.015
  - -0.0078
  - 0.0
  - 0.0078
  - 0.015
  - 0.0212
  - 0.026
  - 0.029
  - 0.03
aircraft:
  source: 'assumption, low confidence: MiG-29 of 15 t, wing 38 m^2, lift slope 3.5
    /rad; fin tips ~12 m aft, ~2.2 m above the eye (3.1 m above C0), 2.1 m outboard,
    from a hobby flight model (physics notes)'
  mass_kg: 15000
  wing_area_m2: 38
  cl_alpha_per_rad: 3.5
  alpha_zero_lift_deg: 0
  alpha_max_deg: 20
  fin_tip_left_m:
  - -12.0
  - 2.1
  - 3.1
  fin_tip_right_m:
  - -12.0
  - -2.1
  - 3.1

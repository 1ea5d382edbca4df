# Leg geometry of exodrake fitted by `exodrake design --patient-height 1.75 --ankle sprung --seed 1`
# (exodrake.synthesis.patient_leg; design step: loads x 1 from 7: line 170 deg).
# World frame W: origin at crank pivot A, x forward, z up; lengths in metres.
# Patient 1.75 m: thigh 0.4287 m, shank 0.4305 m (Winter 2009: 0.245 H, 0.246 H); advance asked 150.0 mm per half revolution (150 mm x H / 1.75 m), swing height 50 mm.
# Figures at 720 crank samples, 4 rad/s, stance measured on M:
#   frame advance per half revolution 147.0 mm (target 150.0 mm +- 3 %): met
#   stance (ground point) 127.5 deg (target >= 185 deg): MISSED
#   stance speed variation (ground point) 0.0615 (target <= 0.2): met
#   swing height (M) 50.0 mm (target 50 +- 2 mm): met
#   knee flexion in stance 2.8 deg (target <= 20 deg): met
#   hip range 11.4 deg (target 10-40 deg): met
#   knee range 36.3 deg (target 20-70 deg): met
#   least knee flexion -2.3 deg (target >= -5 deg): met
#   smallest transmission angle 35.4 deg (target >= 35 deg): met
#   machine behind the hip 280.7 mm at D (target <= 300 mm): met
#   machine ahead of the hip 85.5 mm at M (target <= 200 mm): met
#   machine above the hip 36.5 mm at H (target <= 250 mm): met
#   closest pins of one link (crank aside) 30.9 mm (target >= 25 mm): met
#   ankle inside its stops in stance 7.0 deg (target >= 0 deg to each stop): met
#   design variables at a bound 0 (target none): met
#   ovoid length (M) 233.5 mm (target paper 150 mm (reported)): reported
# Stance load case (75 kg, the floor's push 0.3 of the vertical): largest pin force 1482 N (left_knee), crank torque 15.77 N m.
# Targets missed: ground_stance_angle_deg.
pivots:
  A:
    x_m: 0.0
    z_m: 0.0
  E:
    x_m: -0.005046923235403736
    z_m: 0.07323890357138237
  F:
    x_m: -0.0144814459730557
    z_m: 0.18917661266717437
lengths:
  AB_m: 0.015205641840119202
  BC_m: 0.06230349179470774
  CE_m: 0.030854469080698627
  DG_m: 0.33888868225596136
  FG_m: 0.15617154458921553
  FI_m: 0.0495473520136219
  HI_m: 0.042739333554836195
  JK_m: 0.345302175428636
  LK_m: 0.10235016505303889
points:
  D_on_BC:
    u_m: 0.2065424720728852
    v_m: 0.21613668848168718
  H_on_DG:
    u_m: 0.21439477213900027
    v_m: 0.14553991772478073
  L_on_FG:
    u_m: 0.39231226153058407
    v_m: -0.17296719906606167
  J_on_FI:
    u_m: 0.05592990595037558
    v_m: 0.032198569236415814
  M_on_LK:
    u_m: -0.14694574863512697
    v_m: 0.40464453160528696
branches:
  ECB: 1
  DGF: 1
  FIH: 1
  JKL: -1
profile:
  width_m: 0.025
  thickness_m: 0.008
  density_kg_m3: 2700.0
leg_spacing_m: 0.36
link_mass_scale:
  crank_AB: 1.0
  coupler_BCD: 1.0
  rocker_EC: 1.0
  link4_DGH: 1.0
  thigh_FGL: 1.0
  link6_FIJ: 1.0
  link7_HI: 1.0
  link8_JK: 1.0
  shank_LKM: 1.0
ankle:
  kind: sprung
  stiffness_Nm_rad: 20.0
  damping_Nm_s_rad: 0.5
  neutral_angle_rad: 0.0
  lower_stop_rad: -0.35
  upper_stop_rad: 0.21

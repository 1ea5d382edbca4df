# Leg geometry v7 of exodrake, synthesized by analyses/synthesize_geometry_v7.py
# (v5 polished, its feet's double-support speeds matched; the front row t = 0.6).
# World frame W: origin at crank pivot A, x forward, z up; lengths in metres.
# Figures at 720 crank samples, 4 rad/s (the targets of exodrake.machine.gait; stance on sole lowest point):
#   frame advance per half revolution 144.6 mm (target 150.0 mm +- 3 %): MISSED
#   stance (ground point) 43.0 deg (target >= 185 deg): MISSED
#   stance speed variation (ground point) 0.118 (target <= 0.2): met
#   swing height (M) 49.4 mm (target 50 +- 2 mm): met
#   knee flexion in stance 37.4 deg (target <= 20 deg): MISSED
#   hip range 25.1 deg (target 10-40 deg): met
#   knee range 25.3 deg (target 20-70 deg): met
#   least knee flexion 15.8 deg (target >= -5 deg): met
#   smallest transmission angle 30.3 deg (target >= 35 deg): MISSED
#   machine behind the hip 459.0 mm at D (target <= 300 mm): MISSED
#   machine ahead of the hip 91.1 mm at J (target <= 200 mm): met
#   machine above the hip 73.7 mm at J (target <= 250 mm): met
#   closest pins of one link (crank aside) 39.6 mm (target >= 25 mm): met
#   ankle inside its stops in stance n/a (target >= 0 deg to each stop): reported
#   design variables at a bound n/a (target none): reported
#   ovoid length (M) 225.8 mm (target paper 150 mm (reported)): reported
# Walking predicted frame fixed (exodrake.synthesis.double_support): advance 297.2 mm per revolution, frame height range 2.89 mm,
#   double support 0.264 of the crank, feet's speed mismatch there 0.208 RMS of the mean speed.
# Stance load case (75 kg, the floor's push 0.3 of the vertical): largest pin force 1892 N (left_C), crank torque 14.66 N m.
# Targets missed: stance_advance_per_half_rev_m, ground_stance_angle_deg, stance_knee_max_deg, min_transmission_angle_deg, envelope_behind_hip_m.
pivots:
  A:
    x_m: 0.0
    z_m: 0.0
  E:
    x_m: -0.07000163701218627
    z_m: 0.05678164046814995
  F:
    x_m: 0.33771382048339954
    z_m: 0.2577600619571646
lengths:
  AB_m: 0.03982162104681081
  BC_m: 0.09889811194108293
  CE_m: 0.09146856292922917
  DG_m: 0.26168280351225237
  FG_m: 0.29437739061880663
  FI_m: 0.1331464437890023
  HI_m: 0.039625807015571626
  JK_m: 0.4398900091307561
  LK_m: 0.16093982979389762
points:
  D_on_BC:
    u_m: 0.20323602810418967
    v_m: 0.07363821487771606
  H_on_DG:
    u_m: 0.2994486624634995
    v_m: 0.18748635659336094
  L_on_FG:
    u_m: 0.3271569182159688
    v_m: 0.27122419076686644
  J_on_FI:
    u_m: -0.07419427027781055
    v_m: 0.05290460788640829
  M_on_LK:
    u_m: 0.03975532638458151
    v_m: 0.4327601116219266
branches:
  ECB: -1
  DGF: 1
  FIH: -1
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
  kind: rigid
  stiffness_Nm_rad: 20.0
  damping_Nm_s_rad: 0.5
  neutral_angle_rad: 0.0
  lower_stop_rad: -0.35
  upper_stop_rad: 0.21

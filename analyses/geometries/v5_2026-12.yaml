# Leg geometry v5 of exodrake (issue #8), synthesized by
# analyses/synthesize_geometry_v5.py (seed 1): leg-only feasibility, function generation
# stage by stage (hip branches (-1, 1), knee branches (-1, -1)), then a polish.
# World frame W: origin at crank pivot A, x forward, z up; lengths in metres.
# At 720 crank samples: stance 214.0 deg, stance length 151.4 mm,
# stance speed variation 1.395, sole pitch range 1.56 deg, step height 50.00 mm,
# min transmission angle 36.0 deg (ECB), hip range 22.2 deg, knee range 22.0 deg (min 25.4, max in stance 46.0),
# thigh 0.4250 m, shank 0.4350 m,
# stance load case: largest pin force 1509 N (left_C), crank torque 4.67 N m.
# Design variables at a bound of the polish box: none.
pivots:
  A:
    x_m: 0.0
    z_m: 0.0
  E:
    x_m: -0.09029800721558241
    z_m: 0.030867982975262057
  F:
    x_m: 0.33129859424291014
    z_m: 0.27241175931228967
lengths:
  AB_m: 0.036603285015445165
  BC_m: 0.0918319901801501
  CE_m: 0.09770752686745732
  DG_m: 0.2681280079365226
  FG_m: 0.29908158086696623
  FI_m: 0.1464435930235418
  HI_m: 0.11001839645238883
  JK_m: 0.46979178280263445
  LK_m: 0.16890844735368202
points:
  D_on_BC:
    u_m: 0.2050902475224736
    v_m: 0.06305403847124146
  H_on_DG:
    u_m: 0.3906501787540282
    v_m: 0.1761316016072238
  L_on_FG:
    u_m: 0.3261243882923144
    v_m: 0.2725213447804846
  J_on_FI:
    u_m: -0.08433139168041634
    v_m: 0.04029680096098025
  M_on_LK:
    u_m: 0.15932844250876035
    v_m: 0.4047708579032495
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

# Reference leg geometry of exodrake, synthesized by analyses/synthesize_geometry.py
# (seed 1).  Regenerate with: python analyses/synthesize_geometry.py
# World frame W: origin at crank pivot A, x forward, z up; lengths in metres.
# At 720 crank samples: step height 50.04 mm, step length 150.26 mm,
# flat within 5 mm over 49 % of the cycle, min transmission angle 36.3 deg (ECB),
# hip range 21.4 deg, knee range 35.1 deg (min 4.4 deg, max in stance 10.9 deg).
pivots:
  A:
    x_m: 0.0
    z_m: 0.0
  E:
    x_m: -0.04191422910698796
    z_m: 0.03499689442466096
  F:
    x_m: 0.2074931398238175
    z_m: 0.0969654473571488
lengths:
  AB_m: 0.020000497456627225
  BC_m: 0.055206881409488734
  CE_m: 0.0559926656387538
  DG_m: 0.61766683037536
  FG_m: 0.1951511156689524
  FI_m: 0.07628449245373103
  HI_m: 0.057521600769615475
  JK_m: 0.24332517825685157
  LK_m: 0.46580888968684797
points:
  D_on_BC:
    u_m: 0.2213151266142103
    v_m: -0.32756209079209897
  H_on_DG:
    u_m: 0.4554067602664608
    v_m: 0.1935949078728655
  L_on_FG:
    u_m: 0.42227675570275336
    v_m: 0.048034795650207116
  J_on_FI:
    u_m: 0.1803331662514569
    v_m: 0.06396569942404
  M_on_LK:
    u_m: -0.20003210556678205
    v_m: 0.38627989430271903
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

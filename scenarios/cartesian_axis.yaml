# Main linear axis of the Cartesian robot of Carabin & Scalera (2020), Sec. 4.1.
# Reproduces the theoretical columns of their Table 2 (energy per round trip).
# Every parameter is from their Table 1, read with the errata of
# docs/errata.md (horizontal axis; f_s in N, f_v in N*s/m; cycloidal (8)
# corrected). Units are SI and named in the keys.
kind: cartesian_axis
name: cartesian_axis
description: Carabin & Scalera 2020, linear axis, Test T and Test t1 (Table 2)
model: ../mjcf/cartesian_axis/scene.xml   # relative to this file

axis:
  motor_inertia_kg_m2: 1.17e-2        # j_m, Table 1
  load_mass_kg: 95.0                  # m, Table 1
  travel_per_rev_m: 0.250             # K_r = 0.250 / (6 * 2 pi) m/rad, Table 1
  gear_ratio: 6.0
  viscous_friction_N_s_per_m: 0.161   # f_v, Table 1
  coulomb_friction_N: 305.5           # f_s, Table 1
  torque_constant_Nm_per_A: 1.15      # K_t, Table 1
  back_emf_V_s_per_rad: 0.726         # K_e, Table 1
  winding_resistance_ohm: 3.65        # R, Table 1
  max_motor_speed_rpm: 3000.0         # Table 1
  max_motor_torque_Nm: 11.4           # Table 1
  incline_deg: 0.0                    # the main axis is horizontal (errata)

path_length_m: 0.25                   # L, Sec. 4.1
dt_s: 1.0e-3                          # sample step of the simulated profiles
profiles: [trapezoidal, cycloidal, ruckig]  # ruckig: Test T only (no t1, no closed form)
regenerative: true                    # signed e*i as in Carabin (4); false: (11)

test_T:                               # T free, t1 = t3 = T/3 (Figs. 3a, 4a)
  T_range_s: [0.7, 2.0]
  t1_over_T: 0.3333333333333333
  compare_T_s: 0.7                    # "worst case" of the 27.5 % / 33.6 % savings
  points: 27

test_t1:                              # t1 = t3 free, T = 1 s (Figs. 3b, 4b)
  T_s: 1.0
  t1_over_T_range: [0.25, 0.50]
  compare_t1_over_T: 0.45             # reference of the 4.7 % / 3.5 % savings
  points: 26

reference:                            # printed beside the results for comparison
  label: "Carabin Table 2 (theor.)"
  test_T:
    trapezoidal: {T_s: 1.37, E_J: 137.9}
    cycloidal: {T_s: 1.45, E_J: 140.1}
  test_t1:
    trapezoidal: {t1_over_T: 0.333, E_J: 145.9}
    cycloidal: {t1_over_T: 0.333, E_J: 152.2}
  reduction_T_pct: {trapezoidal: 27.5, cycloidal: 33.6}

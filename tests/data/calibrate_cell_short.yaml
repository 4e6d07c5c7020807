# A calibration of the bundled welding cell cut short for the suite (tests/test_docs_site.py):
# the same kind and output as scenarios/calibrate_welding_cell.yaml (~40 s), with three of
# its parameters and R2's targets, so results.json's structure is checked in a few seconds.
kind: calibration
name: calibrate_cell_short
description: R2 of the bundled cell fitted to Meike Table III (three values, a short fit)
scenario: ../../scenarios/welding_cell.yaml
targets:
  - {quantity: E_ref_kJ, robot: R2, value: 64.9}
  - {quantity: change_pct, robot: R2, strategy: O3, value: -5.4}
  - {quantity: change_pct, robot: R2, strategy: O6, value: -10.6}
  - {quantity: beta_opt, robot: R2, T_b_s: 5, value: 0.24}
parameters:
  - {key: robots.R2.robot.friction.K_v_Nm_s_per_rad.0, min: 100, max: 2000}
  - {key: robots.R2.robot.friction.K_c_Nm.0, min: 20, max: 500}
  - {key: robots.R2.robot.drive.P_cab_W, min: 200, max: 300}
fit:
  method: least_squares
  diff_step: 0.01
  max_evaluations: 12

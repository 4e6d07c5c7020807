# Calibration of the bundled four-robot cell to Meike et al. (2014), Tables II-III.
# `python -m energy_sim.run scenarios/calibrate_welding_cell.yaml` fits the values
# below to the paper's numbers and writes calibrated.yaml (the cell with the fitted
# values written in, comments and anchors kept), results.json, report.txt and
# targets.png. The bundled welding_cell.yaml holds the result of this fit (found from
# the earlier hand calibration with least squares, then method: cma, docs/calibration.md),
# so a run from it converges at once and shows the residual table of that page.
#
# Ranges (physically plausible, docs/calibration.md):
# * A1 friction per robot: the units' gearboxes differ, and A1 carries what each
#   (estimated) program's moves dissipate in proportion to their speed; viscous
#   100-2000 N m s/rad (motor side through the 219:1 gear 0.002-0.04 N m s/rad),
#   Coulomb 20-500 N m.
# * A2/A3 friction shared by the four robots (one robot type), same kind of range.
# * Cabinet power per robot 200-300 W: the six measured KUKA cabinets of the Skoda
#   cell draw 218-278 W (docs/kr210_parameters.md §5a).
# * Drive set shared: brake coils 5-40 W per motor, windings of A2/A3/A5 from a
#   quarter (A2, A3) or a fifteenth (A5) of the estimates up to what the rated
#   efficiency allows, the inverters' current-squared share k_igbt 0.2-1,
#   DC-link capacitance 1-10 mF.
# The timing (usage, beta_min of Table II) is not fitted: programs and limits stay.
kind: calibration
name: calibrate_welding_cell
description: Meike et al. 2014 Tables II-III, the cell's uncertain drive and friction values
scenario: welding_cell.yaml

targets:
  # Table III: reference energy O1 over t_gc + t_t [kJ] and the change of O2..O6 against O1 [%]
  - {quantity: E_ref_kJ, robot: R1, value: 68.5}
  - {quantity: change_pct, robot: R1, strategy: O2, value: -0.2}
  - {quantity: change_pct, robot: R1, strategy: O3, value: -1.2}
  - {quantity: change_pct, robot: R1, strategy: O4, value: 0.0}
  - {quantity: change_pct, robot: R1, strategy: O5, value: -0.2}
  - {quantity: change_pct, robot: R1, strategy: O6, value: -1.2}
  - {quantity: E_ref_kJ, robot: R2, value: 64.9}
  - {quantity: change_pct, robot: R2, strategy: O2, value: -4.0}
  - {quantity: change_pct, robot: R2, strategy: O3, value: -5.4}
  - {quantity: change_pct, robot: R2, strategy: O4, value: -6.6}
  - {quantity: change_pct, robot: R2, strategy: O5, value: -9.3}
  - {quantity: change_pct, robot: R2, strategy: O6, value: -10.6}
  - {quantity: E_ref_kJ, robot: R3, value: 53.4}
  - {quantity: change_pct, robot: R3, strategy: O2, value: -2.7}
  - {quantity: change_pct, robot: R3, strategy: O3, value: -4.0}
  - {quantity: change_pct, robot: R3, strategy: O4, value: -10.4}
  - {quantity: change_pct, robot: R3, strategy: O5, value: -10.8}
  - {quantity: change_pct, robot: R3, strategy: O6, value: -12.1}
  - {quantity: E_ref_kJ, robot: R4, value: 93.0}
  - {quantity: change_pct, robot: R4, strategy: O2, value: -0.8}
  - {quantity: change_pct, robot: R4, strategy: O3, value: -1.6}
  - {quantity: change_pct, robot: R4, strategy: O4, value: -5.9}
  - {quantity: change_pct, robot: R4, strategy: O5, value: -6.0}
  - {quantity: change_pct, robot: R4, strategy: O6, value: -6.8}
  - {quantity: E_ref_kJ, value: 279.8}                        # the cell
  - {quantity: change_pct, strategy: O2, value: -1.7}
  - {quantity: change_pct, strategy: O3, value: -2.9}
  - {quantity: change_pct, strategy: O4, value: -5.4}
  - {quantity: change_pct, strategy: O5, value: -6.2}
  - {quantity: change_pct, strategy: O6, value: -7.3}
  # Table II: beta_opt at T_b = 20 s / 5 s / 0.1 s (R1 is always 100 %: no time to scale)
  - {quantity: beta_opt, robot: R2, T_b_s: 20, value: 0.08}
  - {quantity: beta_opt, robot: R2, T_b_s: 5, value: 0.24}
  - {quantity: beta_opt, robot: R2, T_b_s: 0.1, value: 0.24}
  - {quantity: beta_opt, robot: R3, T_b_s: 20, value: 0.20}
  - {quantity: beta_opt, robot: R3, T_b_s: 5, value: 0.22}
  - {quantity: beta_opt, robot: R3, T_b_s: 0.1, value: 0.22}
  - {quantity: beta_opt, robot: R4, T_b_s: 20, value: 0.38}
  - {quantity: beta_opt, robot: R4, T_b_s: 5, value: 0.38}
  - {quantity: beta_opt, robot: R4, T_b_s: 0.1, value: 0.38}

parameters:
  - {key: robots.R1.robot.friction.K_v_Nm_s_per_rad.0, min: 100, max: 2000}
  - {key: robots.R1.robot.friction.K_c_Nm.0, min: 20, max: 500}
  - {key: robots.R1.robot.drive.P_cab_W, min: 200, max: 300}
  - {key: robots.R2.robot.friction.K_v_Nm_s_per_rad.0, min: 100, max: 2000}
  - {key: robots.R2.robot.friction.K_c_Nm.0, min: 20, max: 500}
  - {key: robots.R2.robot.drive.P_cab_W, min: 200, max: 300}
  - {key: robots.R3.robot.friction.K_v_Nm_s_per_rad.0, min: 100, max: 2000}
  - {key: robots.R3.robot.friction.K_c_Nm.0, min: 20, max: 500}
  - {key: robots.R3.robot.drive.P_cab_W, min: 200, max: 300}
  - {key: robots.R4.robot.friction.K_v_Nm_s_per_rad.0, min: 100, max: 2000}
  - {key: robots.R4.robot.friction.K_c_Nm.0, min: 20, max: 500}
  - {key: robots.R4.robot.drive.P_cab_W, min: 200, max: 300}
  - {key: robots.*.robot.friction.K_v_Nm_s_per_rad.1, min: 100, max: 2000}
  - {key: robots.*.robot.friction.K_v_Nm_s_per_rad.2, min: 50, max: 1500}
  - {key: robots.*.robot.friction.K_c_Nm.1, min: 20, max: 400}
  - {key: robots.*.robot.drive.motors.*.P_brake_W, min: 5, max: 40}
  - {key: robots.*.robot.drive.motors.1.R_s0_ohm, min: 0.05, max: 1.0}
  - {key: robots.*.robot.drive.motors.2.R_s0_ohm, min: 0.05, max: 1.2}
  - {key: robots.*.robot.drive.motors.4.R_s0_ohm, min: 0.1, max: 3.0}
  - {key: robots.*.robot.drive.inverters.*.k_igbt, min: 0.2, max: 1.0}
  - {key: robots.*.robot.drive.bus.C_dc_F, min: 1.0e-3, max: 1.0e-2}

fit:
  method: least_squares       # beta_opt jumps between local minima: try method: cma too
  diff_step: 0.01             # Jacobian step, 1 % of each range (beta_opt moves in steps)
  max_evaluations: 400

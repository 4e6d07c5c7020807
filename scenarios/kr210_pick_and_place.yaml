# One KR 210-class robot handling a part, simulated forward: MuJoCo integrates
# the arm at 1 ms under servo control (feed-forward + PD, docs/forward.md), and
# every physics step's motor torques and speeds feed the drive chain. The robot
# picks a 100 kg part at one station and places it at another: the load at the
# flange changes at the two standstills (`payload` steps). The report adds the
# tracking report (joint errors, torque saturation, the torque deviation from
# the inverse mode as in Meike (11), both energies).
#
# Loads are estimates: the gripper a uniform 70 kg box 0.50 x 0.40 x 0.30 m
# flush with the flange; gripper + part adds a uniform 100 kg box
# 0.9 x 0.6 x 0.4 m centred 0.50 m out of the flange (inertias about the
# combined centre of mass, flange axes). Poses: those of robot R2 of the
# welding cell (scenarios/welding_cell.yaml).
kind: robot_program
name: kr210_pick_and_place
description: KR 210 picks a 100 kg part and places it, forward simulation under servo control

dynamics: forward            # MuJoCo steps the arm (default: inverse)
servo: {bandwidth_hz: 10.0, damping_ratio: 1.0}
forward_loop: coupled        # the drive chain in the step loop (recorded: rollout, then the drive)
dt_s: 1.0e-3                 # the physics step
hold_until_s: 16.0           # wait at home until the cycle ends

robot:
  payload: {mass_kg: 70.0, com_m: [0.0, 0.0, 0.15], inertia_kg_m2: [1.4583, 1.9833, 2.3917]}
  brakes: {T_b_s: 5.0, T_min_s: 0.1}

program:
  home_pose: home
  poses_deg:
    home: [0.0, -90.0, 90.0, 0.0, 0.0, 0.0]
    above_pick: [-60.0, -60.0, 95.0, 0.0, -35.0, 0.0]
    pick: [-60.0, -50.0, 100.0, 0.0, -50.0, 0.0]
    above_place: [40.0, -75.0, 105.0, 0.0, -30.0, 90.0]
    place: [40.0, -65.0, 110.0, 0.0, -45.0, 90.0]
  steps:
    - {type: ptp, to: above_pick}
    - {type: ptp, to: pick, override: 0.5}
    - {type: standstill, duration_s: 1.0, kind: process}    # the gripper closes
    - {type: payload, mass_kg: 170.0, com_m: [0.0, 0.0, 0.3559], inertia_kg_m2: [10.836, 15.111, 12.142]}
    - {type: ptp, to: above_pick, override: 0.5}
    - {type: ptp, to: above_place}
    - {type: ptp, to: place, override: 0.5}
    - {type: standstill, duration_s: 1.0, kind: process}    # the gripper opens
    - {type: payload, mass_kg: 70.0, com_m: [0.0, 0.0, 0.15], inertia_kg_m2: [1.4583, 1.9833, 2.3917]}
    - {type: ptp, to: above_place, override: 0.5}
    - {type: home}

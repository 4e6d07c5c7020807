"""Rigid-body dynamics of the robots: MuJoCo split inverse dynamics, friction, loads.

:mod:`.inverse` (Meike (4) through ``mujoco.batch``), :mod:`.friction`
(Meike (7)), :mod:`.loads` (Meike (5) and the time-scaling identity (37)),
:mod:`.servo` (joint servos for the forward mode) and :mod:`.forward` (the
forward step loop, its drive hook and the rollout fast path).
"""

from energy_sim.dynamics.forward import (
    ForwardLoop,
    ForwardRecord,
    ServoAxes,
    StepHook,
    rollout_record,
)
from energy_sim.dynamics.friction import REST_SPEED_RAD_S, FrictionParams
from energy_sim.dynamics.inverse import InverseDynamics, SplitTorques, inverse_dynamics_loop
from energy_sim.dynamics.loads import JointLoads, MotorLoads, at_override, joint_loads, motor_loads
from energy_sim.dynamics.servo import ServoGains, ServoParams

__all__ = (
    "REST_SPEED_RAD_S",
    "ForwardLoop",
    "ForwardRecord",
    "FrictionParams",
    "InverseDynamics",
    "JointLoads",
    "MotorLoads",
    "ServoAxes",
    "ServoGains",
    "ServoParams",
    "SplitTorques",
    "StepHook",
    "at_override",
    "inverse_dynamics_loop",
    "joint_loads",
    "motor_loads",
    "rollout_record",
)

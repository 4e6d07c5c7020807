"""The compiled KR 210-class robot with its payload, balancer and split inverse dynamics."""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from energy_sim.dynamics.inverse import InverseDynamics
from energy_sim.motion.program import Motion, ProgramPlan, ProgramSpec, plan
from energy_sim.robot.kr210 import axis_indices, build_kr210_model
from energy_sim.robot.params import RobotParams


class RobotModel:
    """The robot of ``params`` compiled in MuJoCo (payload and balancer applied).

    Attributes: ``model`` (mujoco.MjModel), ``gear`` (6,) G_i of Meike (5),
    ``ranges`` (6, 2) joint ranges [rad], ``dynamics`` (InverseDynamics).
    """

    def __init__(self, params: RobotParams | None = None) -> None:
        self.params = params if params is not None else RobotParams()
        self.model = build_kr210_model(self.params.payload, self.params.balancer)
        idx = axis_indices(self.model)
        self.gear = self.model.actuator_gear[idx.actuator, 0].copy()
        self.ranges = self.model.jnt_range[[self.model.dof_jntid[d] for d in idx.dof]].copy()
        self.dynamics = InverseDynamics(self.model)

    def with_params(self, params: RobotParams) -> RobotModel:
        """This robot with other ``params``: the compiled model is reused when the
        payload and the balancer (the only parameters MuJoCo sees) are unchanged,
        else compiled anew. Friction, limits, drive and brakes are not in the MJCF.
        """
        if params.payload != self.params.payload or params.balancer != self.params.balancer:
            return RobotModel(params)
        other = copy.copy(self)
        other.params = params
        return other

    def plan(self, program: ProgramSpec, home_override: float | None = None) -> ProgramPlan:
        """The program's moves planned within this robot's limits and joint ranges."""
        return plan(program, self.params.limits, self.ranges, home_override)

    @staticmethod
    def brake_hold_signal(plan_: ProgramPlan, motion: Motion) -> np.ndarray:
        """Samples (N,) during which the brakes must stay open regardless of T_b.

        Moving, and process standstills: Meike IV-B keeps the brakes open there
        (to spare switching cycles); after a wait standstill or at home they
        close T_b after the motion end.
        """
        kinds = np.array([seg.standstill_kind == "process" for seg in plan_.segments] + [False])
        # segment −1 (the hold at home) maps to the appended False
        return ~motion.STOPPED | kinds[motion.segment]

    def motor_peak_torque_Nm(self) -> np.ndarray:
        """Motor peak torque per axis from the actuators' force range [N·m]."""
        return motor_peak_torque_Nm(self.model)


def motor_peak_torque_Nm(model: mujoco.MjModel, prefix: str = "") -> np.ndarray:
    """Motor peak torque per axis of robot ``prefix`` from the actuators' force range [N·m]."""
    idx = axis_indices(model, prefix)
    return model.actuator_forcerange[idx.actuator, 1].copy()

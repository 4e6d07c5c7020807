"""One robot running one program: trajectory → MuJoCo loads → drive chain → grid power.

The pipeline of ``../shared/DESIGN.md`` for a single KR 210-class robot:
:mod:`energy_sim.program` samples the program (Ruckig moves, standstills,
the move home at its override β) with the process-state signals;
:class:`~energy_sim.dynamics.InverseDynamics` splits the joint torques into
τ_I and τ_g (Meike (4)); friction (7) and the gears (5) give the motor loads;
the brakes follow T_b after every motion end (35); the drive chain
(:mod:`energy_sim.drive`) turns the loads into P_ac and an energy ledger.

Each trace row j stands for the interval [t_j, t_{j+1}) of the samples, with
the loads at its start (the drive chain's rectangle rule); the last sample
(the end instant) closes the last interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from pydantic import field_validator

from energy_sim.drive import (
    BrakeSchedule,
    DriveParams,
    EnergyLedger,
    PowerTrace,
    brake_schedule,
    energy_ledger,
    simulate_drive,
)
from energy_sim.dynamics import (
    FrictionParams,
    InverseDynamics,
    MotorLoads,
    SplitTorques,
    motor_loads,
)
from energy_sim.exceptions import ParameterError
from energy_sim.process_states import timings_from_signals
from energy_sim.program import ProgramPlan, ProgramSamples, ProgramSpec, ProgramTimings, plan
from energy_sim.robot import (
    KR210_BALANCER,
    KR210_FRICTION_KC_NM,
    KR210_FRICTION_KV_NM_S_PER_RAD,
    KR210_LIMITS,
    PAYLOAD_VALIDATION,
    BalancerParams,
    PayloadParams,
    axis_indices,
    build_kr210_model,
)
from energy_sim.scenario.base import STRICT_DATACLASS_CONFIG, StrictModel
from energy_sim.trajectory import AxisLimits


@dataclass(frozen=True)
class BrakeSettings:
    """Brake release delay T_b [s] (Meike (35)) and the controller's minimum delay."""

    __pydantic_config__ = STRICT_DATACLASS_CONFIG

    T_b_s: float = 20.0  # Meike IV-B, reference mode O1
    T_min_s: float = 0.1  # Meike IV-B: the lowest delay the controller allows, t_d
    dynamic_release_at_end: bool = False  # Meike O3/O6: T_min after reaching home

    def __post_init__(self) -> None:
        if not (self.T_b_s >= 0):  # inf allowed: never close
            raise ParameterError(f"T_b_s = {self.T_b_s!r} s: must be >= 0 (.inf = never close)")
        if not (math.isfinite(self.T_min_s) and self.T_min_s >= 0):
            raise ParameterError(f"T_min_s = {self.T_min_s!r} s: must be >= 0")


class RobotSpec(StrictModel):
    """A KR 210-class robot: payload, balancer, friction, motion limits, drive, brakes.

    Defaults: Meike's 154 kg validation load, the balancer sized in
    ``mjcf/kr210/README.md``, kr210_reference.md §8 friction and limits (GUESS),
    the KR210-class drive set of :mod:`energy_sim.drive.kr210`.
    """

    payload: PayloadParams = PAYLOAD_VALIDATION
    balancer: BalancerParams | None = KR210_BALANCER
    friction: FrictionParams = FrictionParams(KR210_FRICTION_KC_NM, KR210_FRICTION_KV_NM_S_PER_RAD)
    limits: AxisLimits = KR210_LIMITS
    drive: DriveParams = field(default_factory=DriveParams)  # type: ignore[assignment]
    brakes: BrakeSettings = BrakeSettings()

    @field_validator("friction", "limits")
    @classmethod
    def _six_axes(cls, value, info):
        n = len(value.K_c_Nm) if isinstance(value, FrictionParams) else value.dofs
        if n != 6:
            raise ValueError(f"{info.field_name}: needs 6 values per field (A1..A6), got {n}")
        return value


@dataclass(frozen=True)
class RobotRun:
    """Everything one robot's run produced (arrays over the N samples or N−1 intervals)."""

    plan: ProgramPlan
    samples: ProgramSamples  # N samples
    split: SplitTorques  # (N, 6) τ_I, τ_g at the samples
    friction_Nm: np.ndarray  # (N, 6) Meike (7)
    loads: MotorLoads  # (N, 6) τ_m, ω_m, Meike (5)
    brakes: BrakeSchedule  # over the N−1 intervals
    trace: PowerTrace  # N−1 intervals
    ledger: EnergyLedger
    timings: ProgramTimings  # from the segment table
    signal_timings: ProgramTimings  # from the APPL_RUN / IN_HOME / STOPPED signals


class RobotModel:
    """The compiled robot with its payload and balancer, and its inverse dynamics."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.model = build_kr210_model(spec.payload, spec.balancer)
        idx = axis_indices(self.model)
        self.gear = self.model.actuator_gear[idx.actuator, 0].copy()
        self.ranges = self.model.jnt_range[
            [self.model.dof_jntid[d] for d in idx.dof]
        ].copy()  # fmt: skip
        if len(spec.drive.motors) != 6:
            raise ParameterError(
                f"drive.motors: {len(spec.drive.motors)} motors given, the robot has 6 axes"
            )
        self.dynamics = InverseDynamics(self.model)

    def plan(self, program: ProgramSpec, home_override: float | None = None) -> ProgramPlan:
        """The program's moves planned within this robot's limits and joint ranges."""
        return plan(program, self.spec.limits, self.ranges, home_override)

    @staticmethod
    def brake_hold_signal(plan_: ProgramPlan, samples: ProgramSamples) -> np.ndarray:
        """Samples (N,) during which the brakes must stay open regardless of T_b.

        Moving, and process standstills: Meike IV-B keeps the brakes open there
        (to spare switching cycles); after a wait standstill or at home they
        close T_b after the motion end.
        """
        return ~samples.STOPPED | _process_standstill(plan_, samples)

    def run(
        self,
        program: ProgramSpec,
        dt_s: float = 1e-3,
        hold_until_s: float | None = None,
        home_override: float | None = None,
    ) -> RobotRun:
        """Plan, sample, split, drive: one run of ``program``."""
        p = self.plan(program, home_override)
        s = p.sample(dt_s, hold_until_s)
        split = self.dynamics.split(s.q, s.qd, s.qdd)
        fr = self.spec.friction
        loads = motor_loads(split, s.qd, self.gear, fr)
        steps = np.diff(s.t)
        moving = self.brake_hold_signal(p, s)[:-1]
        b = self.spec.brakes
        brakes = brake_schedule(moving, steps, b.T_b_s, T_min_s=b.T_min_s,
                                dynamic_release_at_end=b.dynamic_release_at_end)  # fmt: skip
        trace = simulate_drive(self.spec.drive, steps, loads.tau_m[:-1], loads.omega_m[:-1],
                               brakes.gamma_br)  # fmt: skip
        return RobotRun(
            plan=p, samples=s, split=split, friction_Nm=fr.torque(s.qd), loads=loads,
            brakes=brakes, trace=trace, ledger=energy_ledger(trace), timings=p.timings(),
            signal_timings=timings_from_signals(s.t, s.APPL_RUN, s.IN_HOME, s.STOPPED),
        )  # fmt: skip


def _process_standstill(plan_: ProgramPlan, samples: ProgramSamples) -> np.ndarray:
    kinds = np.array([seg.standstill_kind == "process" for seg in plan_.segments] + [False])
    return kinds[samples.segment]  # segment −1 (hold at home) maps to the appended False


def motor_peak_torque_Nm(model: mujoco.MjModel) -> np.ndarray:
    """Motor peak torque per axis from the actuators' force range [N·m]."""
    idx = axis_indices(model)
    return model.actuator_forcerange[idx.actuator, 1].copy()

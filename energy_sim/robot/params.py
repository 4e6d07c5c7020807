"""Parameters of one KR 210-class robot: payload, balancer, friction, limits, drive, brakes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from energy_sim.checks import SCHEMA_CONFIG, Limit, check_limits
from energy_sim.drive.brakes import T_MIN_S
from energy_sim.drive.params import DriveParams
from energy_sim.dynamics.friction import FrictionParams
from energy_sim.exceptions import ParameterError
from energy_sim.motion.trajectory import AxisLimits
from energy_sim.robot.kr210 import (
    JOINT_NAMES,
    KR210_BALANCER,
    KR210_FRICTION,
    KR210_LIMITS,
    PAYLOAD_VALIDATION,
    BalancerParams,
    PayloadParams,
)


@dataclass(frozen=True)
class BrakeSettings:
    """Brake release delay T_b [s] (Meike (35)) and the controller's minimum delay."""

    __pydantic_config__ = SCHEMA_CONFIG
    LIMITS: ClassVar[dict[str, Limit]] = {
        "T_b_s": Limit(0.0, math.inf, "s"),
        "T_min_s": Limit(0.0, 100.0, "s"),
    }

    T_b_s: float = 20.0  #: Meike IV-B, reference mode O1; ``inf``: never close
    T_min_s: float = T_MIN_S  #: Meike IV-B: the lowest delay the controller allows, t_d
    dynamic_release_at_end: bool = False  #: Meike O3/O6: T_min after reaching home

    def __post_init__(self) -> None:
        check_limits(self)  # T_b_s = inf: never close
        if not isinstance(self.dynamic_release_at_end, bool):
            raise ParameterError(
                f"dynamic_release_at_end = {self.dynamic_release_at_end!r}: must be true or false"
            )


@dataclass(frozen=True)
class RobotParams:
    """A KR 210-class robot: payload, balancer, friction, motion limits, drive, brakes.

    Defaults: Meike's 154 kg validation load, the balancer sized in
    ``mjcf/kr210/README.md``, the friction and acceleration/jerk limits of
    ``docs/kr210_parameters.md`` §8 (GUESS), the KR210-class drive set of
    :mod:`energy_sim.drive.kr210`. ``balancer=None``: no weight balancing.
    """

    __pydantic_config__ = SCHEMA_CONFIG

    payload: PayloadParams = PAYLOAD_VALIDATION
    balancer: BalancerParams | None = KR210_BALANCER
    friction: FrictionParams = KR210_FRICTION
    limits: AxisLimits = KR210_LIMITS
    drive: DriveParams = field(default_factory=DriveParams)
    brakes: BrakeSettings = BrakeSettings()

    def __post_init__(self) -> None:
        n = len(JOINT_NAMES)
        for name, cls in (
            ("payload", PayloadParams),
            ("friction", FrictionParams),
            ("limits", AxisLimits),
            ("drive", DriveParams),
            ("brakes", BrakeSettings),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"{name} = {getattr(self, name)!r}: expected {cls.__name__}")
        if self.balancer is not None and not isinstance(self.balancer, BalancerParams):
            raise ParameterError(f"balancer = {self.balancer!r}: expected BalancerParams or None")
        if len(self.friction.K_c_Nm) != n:
            raise ParameterError(
                f"friction: needs {n} values per field (A1..A6), got {len(self.friction.K_c_Nm)}"
            )
        if self.limits.dofs != n:
            raise ParameterError(
                f"limits: needs {n} values per field (A1..A6), got {self.limits.dofs}"
            )
        if self.drive.n_axes != n:
            raise ParameterError(
                f"drive.motors: {self.drive.n_axes} motors given, the robot has {n} axes"
            )

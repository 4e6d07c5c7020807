"""Joint-side linear friction of the robot axes, Meike (7).

Meike (7) is missing in print; (37) confirms the form f = K_c·sgn(q̇) + K_v·q̇.
Friction is not part of the MJCF (no joint damping or frictionloss): it is a
load on the drives, added to the rigid-body torques in :mod:`.loads`, so the
β² identity of the inverse dynamics stays exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from energy_sim.checks import SCHEMA_CONFIG, Limit, check_limits
from energy_sim.exceptions import ParameterError

#: Joint speed [rad/s] below which Coulomb friction is zero (numerical rest).
REST_SPEED_RAD_S = 1e-9


@dataclass(frozen=True)
class FrictionParams:
    """Joint-side linear friction per axis, Meike (7): K_c [N·m], K_v [N·m·s/rad]."""

    __pydantic_config__ = SCHEMA_CONFIG
    #: per axis (docs/limits.md): up to ~10x the largest KUKA joint torque
    LIMITS: ClassVar[dict[str, Limit]] = {
        "K_c_Nm": Limit(0.0, 1e5, "N m"),
        "K_v_Nm_s_per_rad": Limit(0.0, 1e6, "N m s/rad"),
    }

    K_c_Nm: tuple[float, ...]
    K_v_Nm_s_per_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        check_limits(self)
        for name in ("K_c_Nm", "K_v_Nm_s_per_rad"):
            values = tuple(float(x) for x in getattr(self, name))
            if len(values) != len(self.K_c_Nm) or not values:
                raise ParameterError(f"{name} = {list(values)!r}: needs one value per axis")
            object.__setattr__(self, name, values)

    def torque(self, qd: np.ndarray, beta: float = 1.0) -> np.ndarray:
        """f = K_c·sgn(β q̇) + K_v·β·q̇ [N·m], shape of ``qd`` (N, n); Meike (7), (37).

        Speeds below ``REST_SPEED_RAD_S`` count as rest (sgn = 0): Ruckig ends
        its moves at ±1e-17 rad/s, whose sign is noise.
        """
        v = beta * np.asarray(qd, dtype=float)
        sgn = np.where(np.abs(v) < REST_SPEED_RAD_S, 0.0, np.sign(v))
        return np.asarray(self.K_c_Nm) * sgn + np.asarray(self.K_v_Nm_s_per_rad) * v

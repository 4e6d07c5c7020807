"""Schema of ``kind: robot_program`` scenarios: one KR 210-class robot, one program."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, PrivateAttr, field_validator, model_validator

from energy_sim.motion.program import HomeStep, ProgramSpec, PtpStep, StandstillStep
from energy_sim.robot.params import RobotParams
from energy_sim.scenario.base import StrictModel

#: A program step; ``type:`` selects the kind (tagged union).
Step = Annotated[PtpStep | StandstillStep | HomeStep, Field(discriminator="type")]


class ProgramSchema(StrictModel):
    """A program: named joint poses [deg] and its steps; ``spec`` is the physics object."""

    poses_deg: dict[str, tuple[float, ...]]
    home_pose: str = "home"
    steps: tuple[Step, ...]
    _spec: ProgramSpec = PrivateAttr()

    @model_validator(mode="after")
    def _build(self) -> ProgramSchema:
        self._spec = ProgramSpec(self.poses_deg, self.steps, self.home_pose)
        return self

    @property
    def spec(self) -> ProgramSpec:
        """The validated :class:`~energy_sim.motion.program.ProgramSpec`."""
        return self._spec


class RobotProgramScenario(StrictModel):
    """Sample the program, split its loads in MuJoCo, run the drive chain, write traces."""

    kind: Literal["robot_program"]
    name: str | None = Field(default=None, min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    robot: RobotParams = RobotParams()
    program: ProgramSchema
    dt_s: float = 1e-3  # sample step [s] (the move home: dt/β, see energy_sim.motion.program)
    hold_until_s: float | None = None  # wait at home until this time [s], e.g. the cycle end
    traces_format: Literal["parquet", "csv"] = "parquet"  # trace file format (energy_sim.io.traces)

    @field_validator("dt_s")
    @classmethod
    def _dt(cls, value: float) -> float:
        if not (math.isfinite(value) and 0 < value <= 0.05):
            raise ValueError(f"dt_s = {value!r} s: must be in (0, 0.05]")
        return value

    @field_validator("hold_until_s")
    @classmethod
    def _hold(cls, value: float | None) -> float | None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"hold_until_s = {value!r} s: must be > 0")
        return value

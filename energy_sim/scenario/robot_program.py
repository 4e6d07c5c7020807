"""Schema of ``kind: robot_program`` scenarios: one KR 210-class robot, one program."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, ClassVar, Literal

import pydantic
from pydantic import Field, PrivateAttr, field_validator, model_validator

from energy_sim.checks import MIN_STEP_S, Limit, number
from energy_sim.dynamics.servo import DEFAULT_SERVO, MAX_TIMESTEP_S, ServoParams
from energy_sim.motion.program import (
    MAX_POSE_DEG,
    HomeStep,
    PayloadStep,
    ProgramSpec,
    PtpStep,
    StandstillStep,
)
from energy_sim.period.planner import BETA_LO, PlannerSettings
from energy_sim.robot.params import RobotParams
from energy_sim.scenario.base import RunName, StrictModel, format_validation_error, source_folder

#: A program step; ``type:`` selects the kind (tagged union).
Step = Annotated[PtpStep | StandstillStep | PayloadStep | HomeStep, Field(discriminator="type")]


#: The forward-mode keys of robot programs and cells (declared last in each scenario):
#: ``dynamics``: "inverse" (default) computes the loads from the reference by inverse
#: dynamics, "forward" simulates the arm under servo control at the physics step
#: ``dt_s``; ``servo``: the position loop; ``forward_loop``: "coupled" (the drive chain
#: in the step loop), "recorded" (rollout, then the whole-trace drive) or "chunked"
#: (rollout a chunk at a time — in a cell one model per robot on both cores — and the
#: drive over every step of each chunk).
Dynamics = Literal["inverse", "forward"]
LoopKind = Literal["coupled", "recorded", "chunked"]


class ForwardKeys(StrictModel):
    """Checks and settings of the forward-mode keys ``dynamics``, ``servo``, ``forward_loop``."""

    @model_validator(mode="after")
    def _forward_keys(self):
        if self.dynamics == "inverse":
            for key in ("servo", "forward_loop"):
                if key in self.model_fields_set:
                    raise ValueError(
                        f"{key}: only used with dynamics: forward; set dynamics: forward or "
                        "remove the key"
                    )
        else:
            dt_s = getattr(self, "dt_s", MAX_TIMESTEP_S)  # the scenario's sample step
            if not dt_s <= MAX_TIMESTEP_S:
                raise ValueError(
                    f"dt_s = {dt_s!r} s: the forward mode integrates at dt_s, which must be "
                    f"<= {MAX_TIMESTEP_S:g} s"
                )
        return self

    def forward_settings(self):
        """:class:`~energy_sim.robot.forward.ForwardSettings`, or None in the inverse mode."""
        if self.dynamics == "inverse":
            return None
        from energy_sim.robot.forward import ForwardSettings

        return ForwardSettings(servo=self.servo, loop=self.forward_loop)


class FrameKeys(StrictModel):
    """A KUKA frame: ``xyz_m`` [m] and ``abc_deg`` [deg] (Z-Y'-X'' Euler angles A, B, C)."""

    xyz_m: tuple[
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(ge=-100.0, le=100.0)],
    ] = (0.0, 0.0, 0.0)
    abc_deg: tuple[
        Annotated[float, Field(ge=-360.0, le=360.0)],
        Annotated[float, Field(ge=-360.0, le=360.0)],
        Annotated[float, Field(ge=-360.0, le=360.0)],
    ] = (0.0, 0.0, 0.0)

    def frame(self):
        from energy_sim.krl.kinematics import Frame

        return Frame.from_xyzabc(self.xyz_m, self.abc_deg)


#: A WAIT FOR's duration [s]: positive, at most a day.
WaitSeconds = Annotated[float, Field(gt=0.0, le=86400.0)]


class KrlSource(StrictModel):
    """``program: {krl: prog.src, ...}``: a KUKA KRL program instead of poses and steps.

    ``krl``: the .src (relative to the scenario file; its .dat beside it);
    ``tool``: the frame of the program's tool (TOOL_DATA[n], n >= 1) in $FLANGE;
    ``base``: of its base (BASE_DATA[n]) in the robot's $ROBROOT; ``wait_for_s``:
    the duration of every ``WAIT FOR`` without a ``;@duration=`` annotation, or
    one per condition (docs/krl.md).
    """

    krl: str = Field(min_length=1, max_length=4096)
    tool: FrameKeys | None = None
    base: FrameKeys | None = None
    wait_for_s: WaitSeconds | dict[str, WaitSeconds] | None = None


def expand_krl(data, home_override: bool = True):
    """``program`` data with a ``krl`` key → the data of the imported program (else unchanged).

    ``home_override``: the move home's consistent percents become its override β
    (robot programs); False keeps β = 1 (a welding cell's study chooses it).
    Raises ValueError (a KrlError names the KRL file and line).
    """
    if not (isinstance(data, dict) and "krl" in data):
        return data
    try:
        src = KrlSource.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ValueError(format_validation_error(exc, KrlSource)) from None
    from energy_sim.krl.program import load_krl

    path = Path(src.krl)
    path = path if path.is_absolute() else source_folder() / path
    program = load_krl(
        path,
        tool=src.tool.frame() if src.tool is not None else None,
        base=src.base.frame() if src.base is not None else None,
        wait_for_s=src.wait_for_s,
        home_override=home_override,
    )
    return program.data


class ProgramSchema(StrictModel):
    """A program: named joint poses [deg] and its steps; ``spec`` is the physics object.

    Or ``{krl: prog.src, ...}`` (:class:`KrlSource`): the program imported from KRL.
    """

    #: documented here, checked by ProgramSpec (the joint ranges: when the robot plans)
    LIMITS: ClassVar[dict[str, Limit]] = {
        "poses_deg": Limit(-MAX_POSE_DEG, MAX_POSE_DEG, "deg"),
    }

    poses_deg: dict[str, tuple[float, ...]]
    home_pose: str = "home"
    steps: tuple[Step, ...]
    _spec: ProgramSpec = PrivateAttr()

    @model_validator(mode="before")
    @classmethod
    def _krl(cls, data):
        return expand_krl(data)

    @model_validator(mode="after")
    def _build(self) -> ProgramSchema:
        self._spec = ProgramSpec(self.poses_deg, self.steps, self.home_pose)
        return self

    @property
    def spec(self) -> ProgramSpec:
        """The validated :class:`~energy_sim.motion.program.ProgramSpec`."""
        return self._spec


class PlannerSpec(StrictModel):
    """Strategy O7, the whole program planned (energy_sim.period.planner)."""

    #: the lowest override of a free move (default: β² = 1 %, the controller's least
    #: acceleration percent)
    beta_lo: float = Field(default=BETA_LO, gt=0, le=1)
    #: brake closings allowed per cycle (null: as many as the warranty allows, at least
    #: the one at home every strategy makes)
    brake_cycles: int | None = Field(default=None, ge=0, le=1000)

    def settings(self) -> PlannerSettings:
        return PlannerSettings(beta_lo=self.beta_lo, brake_cycles=self.brake_cycles)


class RobotProgramScenario(ForwardKeys):
    """Sample the program, split its loads in MuJoCo, run the drive chain, write traces."""

    #: checked by the validators below (documented in docs/limits.md)
    LIMITS: ClassVar[dict[str, Limit]] = {"dt_s": Limit(MIN_STEP_S, 0.05, "s")}

    kind: Literal["robot_program"]
    name: RunName | None = None
    description: str = ""
    robot: RobotParams = RobotParams()
    program: ProgramSchema
    dt_s: float = 1e-3  # sample step [s] (the move home: dt/β, see energy_sim.motion.program)
    hold_until_s: float | None = Field(
        default=None, gt=0, le=1e6
    )  # wait at home until this time [s]
    dynamics: Dynamics = "inverse"  # forward: MuJoCo simulates the arm at the step dt_s
    servo: ServoParams = DEFAULT_SERVO  # the joints' position loop (forward only)
    forward_loop: LoopKind = "coupled"  # the drive chain in the step loop, or recorded
    traces_format: Literal["parquet", "csv"] = "parquet"  # trace file format (energy_sim.io.traces)
    #: the trace files' values: float32 (review size, ~half) or float64 (exact; --traces-full)
    traces_precision: Literal["float32", "float64"] = "float32"
    #: a takt [s]: the program is also planned into a cycle of this length (program, then
    #: the wait at home) for the least energy per cycle: every free move's override and
    #: the waits' brakes (strategy O7 of the cell, for one robot; docs/planner.md)
    cycle_time_s: float | None = Field(default=None, gt=0, le=86400)
    planner: PlannerSpec | None = None  #: the planner's keys (only with cycle_time_s)
    #: run a program the robot cannot do (motor torque or speed beyond the motors', a
    #: payload beyond the rating) instead of refusing it; its results say feasible: false
    allow_infeasible: bool = False

    @model_validator(mode="after")
    def _takt(self):
        if self.planner is not None and self.cycle_time_s is None:
            raise ValueError(
                "planner: only used with cycle_time_s (the takt the program is planned into); "
                "give cycle_time_s or remove the key"
            )
        return self

    def planner_settings(self) -> PlannerSettings:
        """The planner's settings of the takt (the defaults without a planner block)."""
        return PlannerSettings() if self.planner is None else self.planner.settings()

    @field_validator("dt_s")
    @classmethod
    def _dt(cls, value: float) -> float:
        if not (math.isfinite(value) and MIN_STEP_S <= value <= 0.05):
            raise ValueError(f"dt_s = {value!r} s: must be in [{number(MIN_STEP_S)}, 0.05]")
        return value

    @field_validator("hold_until_s")
    @classmethod
    def _hold(cls, value: float | None) -> float | None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"hold_until_s = {value!r} s: must be > 0")
        return value

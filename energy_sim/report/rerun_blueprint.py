"""The layout a recording opens on: one function, :func:`blueprint`, per scenario kind."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

from energy_sim.report.rerun_series import ROBOT_SIGNALS, STATE_BITS, TIMELINE, TRACKING_SIGNAL

if TYPE_CHECKING:
    import rerun.blueprint as rrb

#: power signals of a robot drawn together (one view per robot).
POWER = tuple(s.rsplit("_", 1)[0] for s in ROBOT_SIGNALS if s.startswith("P_"))
#: the points of each axis test recorded: the simulated optimum and the comparison point.
POINTS = ("optimum", "compare")
AXES = range(1, 7)
_ERROR = TRACKING_SIGNAL.rsplit("_", 1)[0]  # the entity of A2_q_error_rad: A2/q_error


class Recorded(NamedTuple):
    """What a recorder logged, for :func:`blueprint`.

    ``runs``: the run subtrees (cell runs; axis tests); ``robots``: the robots
    of each run (axis: the profile kinds). Empty for a single robot program.
    ``forward``: the runs simulated forward, which carry tracking errors (a
    robot program: its root).
    """

    kind: str  #: the scenario kind: robot_program, welding_cell or cartesian_axis
    root: str
    runs: tuple[str, ...] = ()
    robots: tuple[str, ...] = ()
    forward: tuple[str, ...] = ()


def blueprint(recorded: Recorded) -> rrb.Blueprint:
    """The layout the viewer opens on, for what a recorder logged.

    * robot program: the robot in 3D and the energy ledger | power, DC bus,
      motor torques, brake/chopper/process states (forward: and the tracking
      error);
    * welding cell: one tab per run — the cell in 3D and the energy summary |
      stacked power plots per robot and the cell total (forward runs: and the
      tracking errors) — and a ``compare`` tab with every run's cell total, the
      energy bars and the summary;
    * axis: one tab per test — the carriages in 3D and the summary | position,
      velocity, current and power of every profile kind.

    Every time plot is linked to the ``sim_time`` timeline.
    """
    import rerun.blueprint as rrb

    r, link = recorded.root, rrb.TimeAxis(link="LinkToGlobal")

    def plot(name: str, contents: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/", contents=contents, axis_x=link)

    def text(origin: str) -> rrb.TextDocumentView:
        return rrb.TextDocumentView(name="energy summary", origin=origin)

    if recorded.kind == "robot_program":
        plots = [
            plot("power [W]", [f"{r}/{p}" for p in POWER]),
            plot("DC bus [V]", [f"{r}/U_dc"]),
            plot("motor torque [N·m]", [f"{r}/A{i}/tau_m" for i in AXES]),
            plot("states", [f"{r}/{b}" for b in ("gamma_br", "gamma_D", *STATE_BITS)]),
        ]
        if r in recorded.forward:
            plots.append(plot("tracking error [rad]", [f"{r}/A{i}/{_ERROR}" for i in AXES]))
        left = rrb.Vertical(
            rrb.Spatial3DView(name="robot", origin=f"{r}/world", line_grid=True),
            text(f"{r}/summary"),
            row_shares=[3, 2],
        )
        main = rrb.Horizontal(left, rrb.Vertical(*plots), column_shares=[2, 3])
    elif recorded.kind == "welding_cell":
        tabs = []
        for run in recorded.runs:
            b = f"{r}/{run}"
            scene = rrb.Spatial3DView(
                name=f"{run}: cell", origin=r, contents=[f"{r}/scene/**", f"{b}/world/**"]
            )
            power = [
                plot(f"{run} {rb} power [W]", [f"{b}/{rb}/{p}" for p in POWER])
                for rb in recorded.robots
            ]
            power.append(plot(f"{run} cell P_ac [W]", [f"{b}/P_ac"]))
            if run in recorded.forward:
                errors = [f"{b}/{rb}/A{i}/{_ERROR}" for rb in recorded.robots for i in AXES]
                power.append(plot(f"{run} tracking error [rad]", errors))
            left = rrb.Vertical(scene, text(f"{r}/summary"), row_shares=[3, 2])
            tabs.append(rrb.Horizontal(left, rrb.Vertical(*power), column_shares=[2, 3], name=run))
        bars = rrb.BarChartView(name="cell energy per run [kJ]", origin=f"{r}/summary/E_kJ")
        compare = rrb.Vertical(
            plot("cell P_ac of every run [W]", [f"{r}/{run}/P_ac" for run in recorded.runs]),
            rrb.Horizontal(bars, text(f"{r}/summary")),
            name="compare",
        )
        main = rrb.Tabs(*tabs, compare, active_tab=0)
    else:  # cartesian_axis
        tabs = []
        for test in recorded.runs:
            b = f"{r}/{test}"
            kinds = [k for k in recorded.robots if test == "test_T" or k != "ruckig"]
            plots = [
                plot(f"{test} {q} [{u}]", [f"{b}/{k}/{p}/{q}" for k in kinds for p in POINTS])
                for q, u in (
                    ("position", "m"),
                    ("velocity", "m/s"),
                    ("current", "A"),
                    ("power", "W"),
                )
            ]
            scene = rrb.Spatial3DView(name=f"{test}: carriages", origin=b, line_grid=True)
            left = rrb.Vertical(scene, text(f"{r}/summary"), row_shares=[2, 3])
            tabs.append(rrb.Horizontal(left, rrb.Vertical(*plots), column_shares=[2, 3], name=test))
        main = rrb.Tabs(*tabs, active_tab=0)
    return rrb.Blueprint(main, rrb.TimePanel(timeline=TIMELINE), collapse_panels=False)

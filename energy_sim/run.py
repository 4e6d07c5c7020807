"""Command line: ``python -m energy_sim.run SCENARIO.yaml [--out DIR]``.

Loads and validates the scenario, runs the job of its ``kind``, prints the
report and writes the output folder (default ``runs/<scenario-name>/``). Bad
input prints one line to stderr and exits with status 2, writing nothing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from energy_sim.exceptions import EnergySimError
from energy_sim.output import atomic_output_dir, check_output_dir, write_json
from energy_sim.scenario import Scenario, load_scenario

EXIT_OK = 0
EXIT_BAD_INPUT = 2


def run_cartesian_axis(scenario: Scenario, out_dir: Path, quiet: bool = False) -> str:
    """Carabin Test T / Test t1 for each profile; returns the printed report."""
    from energy_sim.axis_report import format_table, results_dict, write_figures
    from energy_sim.axis_study import run_axis_study
    from energy_sim.cartesian_axis import CartesianAxis
    from energy_sim.scenario.cartesian_axis import DEFAULT_MODEL

    spec = scenario.spec
    axis = CartesianAxis(scenario.model_path(DEFAULT_MODEL), spec.axis)
    progress = None if quiet else (lambda msg: print(f"  solving {msg} ...", file=sys.stderr))
    study = run_axis_study(
        axis, spec.profiles, spec.path_length_m, spec.dt_s, spec.test_T, spec.test_t1,
        regenerative=spec.regenerative, progress=progress, ruckig_limits=spec.ruckig_limits,
    )  # fmt: skip
    report = format_table(study, spec.reference)
    with atomic_output_dir(out_dir) as tmp:
        write_json(tmp / "results.json", results_dict(study, scenario.name))
        write_figures(study, tmp)
        (tmp / "report.txt").write_text(report + "\n", encoding="utf-8")
    return report


def run_robot_program(scenario: Scenario, out_dir: Path, quiet: bool = False) -> str:
    """One robot's program through MuJoCo and the drive chain; traces to CSV."""
    from energy_sim.robot_program import RobotModel, motor_peak_torque_Nm
    from energy_sim.robot_report import format_report, results_dict, write_figure, write_outputs

    spec = scenario.spec
    robot = RobotModel(spec.robot)
    run = robot.run(spec.program, spec.dt_s, spec.hold_until_s)
    peak = motor_peak_torque_Nm(robot.model)
    report = format_report(run, peak)
    with atomic_output_dir(out_dir) as tmp:
        write_json(tmp / "results.json", results_dict(run, scenario.name, peak))
        write_outputs(run, tmp)
        write_figure(run, tmp / "power.png")
        (tmp / "report.txt").write_text(report + "\n", encoding="utf-8")
    return report


def run_welding_cell(scenario: Scenario, out_dir: Path, quiet: bool = False) -> str:
    """Meike Sec. IV: β_opt per robot and T_b, strategies O1-O6, Tables II-III, figures."""
    import numpy as np
    from tqdm import tqdm

    from energy_sim.cell import Cell, CellRobot
    from energy_sim.cell_report import (
        format_tables,
        results_dict,
        write_decomposition_figure,
        write_figures,
        write_tables_csv,
    )
    from energy_sim.cell_study import BRAKE_DELAYS_S, decomposition, run_cell_study
    from energy_sim.drive import write_trace_csv
    from energy_sim.exceptions import ScenarioError

    spec = scenario.spec
    names = list(spec.robots)
    bar = tqdm(total=len(names) * (1 + len(BRAKE_DELAYS_S)) + 1, disable=quiet,
               desc="welding cell", unit="step", file=sys.stderr)  # fmt: skip
    robots = []
    for name in names:
        r = spec.robots[name]
        try:
            robots.append(CellRobot(name, r.robot, r.program, spec.dt_s, spec.standstill_dt_s))
        except EnergySimError as exc:
            raise ScenarioError(f"{scenario.path}: robots.{name}.program: {exc}") from None
        bar.set_postfix_str(f"{name}: MuJoCo split of the reference program")
        bar.update()
    cell = Cell(robots, spec.transfer_time_s)
    if spec.clearance_m is not None:
        _check_cell_clearance(scenario, spec.clearance_m)
    bar.update()

    def progress(msg: str) -> None:
        bar.set_postfix_str(msg)
        bar.update()

    w = spec.brake_wear
    study = run_cell_study(cell, spec.beta_grid_step,
                           production_h_per_year=w.production_hours_per_year,
                           warranty_cycles=w.warranty_cycles, lifetime_years=w.lifetime_years,
                           progress=progress, workers=spec.workers)  # fmt: skip
    bar.close()
    report = format_tables(study)
    # Fig. 5 decomposition for the robot with the widest β range
    k = int(np.argmin(cell.timing.beta_min))
    betas = np.linspace(cell.timing.beta_min[k], 1.0, 25)
    rows = {T: decomposition(cell, k, betas, T) for T in BRAKE_DELAYS_S}
    with atomic_output_dir(out_dir) as tmp:
        write_json(tmp / "results.json", results_dict(study, scenario.name))
        write_tables_csv(study, tmp)
        write_figures(study, tmp)
        write_decomposition_figure(rows, names[k], tmp / "decomposition.png")
        for j, rs in enumerate(study.robots):
            for strat in spec.traces:
                run = rs.runs[strat]
                write_trace_csv(tmp / f"trace_{rs.name}_{strat}.csv", run.trace,
                                cell.robots[j].axis_columns(run))  # fmt: skip
        (tmp / "report.txt").write_text(report + "\n", encoding="utf-8")
    return report


def _check_cell_clearance(scenario: Scenario, clearance_m: float) -> None:
    """Every pair of robots keeps ``clearance_m`` at every combination of program poses."""
    import numpy as np

    from energy_sim.cell_model import build_cell_model, min_robot_distance
    from energy_sim.exceptions import ScenarioError

    spec = scenario.spec
    placements = spec.placements()
    poses = {
        name: np.radians(np.array(list(r.program.poses_deg.values()), dtype=float))
        for name, r in spec.robots.items()
    }
    if len(placements) < 2:
        return
    model = build_cell_model(placements, with_static_parts=False)
    c = min_robot_distance(model, poses, distmax_m=max(1.0, 2 * clearance_m))
    if c.distance_m < clearance_m:
        raise ScenarioError(
            f"{scenario.path}: clearance_m = {clearance_m!r} m: robots {c.robot_a} and "
            f"{c.robot_b} come {c.distance_m:.3f} m close ({c.geom_a} / {c.geom_b}) at program "
            f"poses {np.degrees(c.pose_a).round(1).tolist()} / "
            f"{np.degrees(c.pose_b).round(1).tolist()} deg"
        )


#: The job run for each scenario kind.
JOBS: dict[str, Callable[[Scenario, Path, bool], str]] = {
    "cartesian_axis": run_cartesian_axis,
    "robot_program": run_robot_program,
    "welding_cell": run_welding_cell,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="energy-sim",
        description="Run an energy_sim scenario: print its report and write its outputs.",
    )
    parser.add_argument("scenario", type=Path, help="scenario YAML file (see scenarios/)")
    parser.add_argument(
        "--out", type=Path, default=None,
        help="output folder (default: runs/<scenario-name>/ in the current folder)",
    )  # fmt: skip
    parser.add_argument("--quiet", action="store_true", help="no progress messages")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit status (0 ok, 2 bad input)."""
    args = build_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        out_dir = args.out if args.out is not None else Path("runs") / scenario.name
        out_dir = check_output_dir(out_dir)  # before any work: refuse foreign folders
        report = JOBS[scenario.spec.kind](scenario, out_dir, args.quiet)
    except EnergySimError as exc:
        print(f"energy-sim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(report)
    print(f"\nwrote {out_dir}/")
    return EXIT_OK


def console_main() -> None:
    """Console-script entry (``energy-sim``), same as ``python -m energy_sim.run``."""
    sys.exit(main())


if __name__ == "__main__":
    console_main()

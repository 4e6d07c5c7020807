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
from energy_sim.output import atomic_output_dir, write_json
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


#: The job run for each scenario kind.
JOBS: dict[str, Callable[[Scenario, Path, bool], str]] = {
    "cartesian_axis": run_cartesian_axis,
    "robot_program": run_robot_program,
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

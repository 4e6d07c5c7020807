"""Export the composed welding cell and each of its robots as MJCF for the MuJoCo viewer.

Usage: ``python scripts/export_models.py [OUT_DIR] [--scenario CELL.yaml]``
(default ``runs/export/``, and the default cell of ``energy_sim.cell_model``;
with ``--scenario`` a ``welding_cell`` scenario's base poses and payloads).
Writes ``cell.xml`` (the robots, car body, skid) and ``<name>.xml`` per robot
(the robot alone at the origin with its payload and balancer, on a floor).
Open one with ``python -m mujoco.viewer --mjcf=runs/export/cell.xml``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from energy_sim.cell.layout import DEFAULT_CELL, RobotPlacement, compose_cell
from energy_sim.exceptions import EnergySimError, ScenarioError
from energy_sim.robot.kr210 import compile_mjcf, load_kr210
from energy_sim.scenario import load_scenario


def placements_from_scenario(path: Path) -> tuple[RobotPlacement, ...]:
    """The robots of a ``welding_cell`` scenario as cell placements."""
    sc = load_scenario(path)
    if sc.spec.kind != "welding_cell":
        raise ScenarioError(f"{path}: kind = {sc.spec.kind!r}: --scenario needs a welding_cell")
    return sc.spec.placements()


def export(out_dir: Path, placements: tuple[RobotPlacement, ...] = DEFAULT_CELL) -> list[Path]:
    """Write the cell and one file per robot into ``out_dir``; return the paths."""
    files: dict[str, str] = {}
    cell = compose_cell(placements)
    compile_mjcf(cell)  # fail before writing anything
    files["cell.xml"] = cell.to_xml_string()
    for p in placements:
        robot = load_kr210(p.payload, p.balancer, name=p.name)
        robot.worldbody.add("light", pos=(0, 0, 5), dir=(0, 0, -1), directional=True)
        robot.worldbody.add(
            "geom", name="floor", type="plane", size=(0, 0, 0.05), rgba=(0.4, 0.4, 0.42, 1)
        )
        compile_mjcf(robot)
        files[f"{p.name}.xml"] = robot.to_xml_string()
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in files.items():
        path = out_dir / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "out_dir",
        nargs="?",
        default="runs/export",
        type=Path,
        help="output folder (default: runs/export)",
    )
    parser.add_argument(
        "--scenario", type=Path, default=None, help="a welding_cell scenario whose robots to export"
    )
    args = parser.parse_args(argv)
    try:
        placements = (
            DEFAULT_CELL if args.scenario is None else placements_from_scenario(args.scenario)
        )
        for path in export(args.out_dir, placements):
            print(path)
    except (EnergySimError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

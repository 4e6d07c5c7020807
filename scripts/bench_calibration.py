#!/usr/bin/env python3
"""Benchmark of calibration: the synthetic 5-parameter robot-program fit, and one evaluation.

Builds the synthetic-truth problem of tests/test_calibration_fit.py in a
temporary folder — the bundled ``kr210_spot_welding.yaml`` run with chosen
"true" cabinet power, A1 viscous and A2 Coulomb friction, A2 winding
resistance and A1 brake coil; a 50 Hz averaging-meter log of it with 30 W of
seeded Gaussian noise — and fits the five values from the bundled defaults.
It prints, from one run:

* the wall time of the whole fit (build, fit, standard errors; target <= 30 s),
  the evaluations and each value against the truth in standard errors;
* the time of one model evaluation when only friction/drive change (the
  MuJoCo split reused) against one with a payload change (MuJoCo re-run),
  and their ratio.

Figures and verdicts are printed, not asserted (timings on a shared machine
are noisy). Usage: ``python scripts/bench_calibration.py [--noise 30] [--seed 7]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from energy_sim.calibration import build_calibration
from energy_sim.calibration.grid import meter_samples
from energy_sim.io.power_log import write_power_log
from energy_sim.scenario import Scenario, build_robot, load_scenario

REPO = Path(__file__).resolve().parent.parent
BASE = REPO / "scenarios" / "kr210_spot_welding.yaml"
#: key: (truth, min, max)
TRUTH = {
    "robot.drive.P_cab_W": (300.0, 100.0, 600.0),
    "robot.friction.K_v_Nm_s_per_rad.0": (420.0, 0.0, 1000.0),
    "robot.friction.K_c_Nm.1": (210.0, 0.0, 500.0),
    "robot.drive.motors.1.R_s0_ohm": (0.55, 0.1, 0.8),
    "robot.drive.motors.0.P_brake_W": (60.0, 0.0, 200.0),
}


def _write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def _problem(folder: Path, noise_W: float, seed: int) -> Path:
    """The truth's log (via a calibration at the true values) and the calibration file."""
    params = [{"key": k, "min": lo, "max": hi} for k, (_, lo, hi) in TRUTH.items()]
    truth = [{**p, "start": TRUTH[p["key"]][0]} for p in params]
    probe = _write(
        folder / "truth.yaml",
        {
            "kind": "calibration",
            "scenario": str(BASE),
            "targets": [{"quantity": "E_ac_kJ", "value": 1.0}],
            "parameters": truth,
        },
    )
    setup = build_calibration(load_scenario(probe))
    spec = setup.model.spec_at(setup.x0)  # the base scenario at the true values
    tr = build_robot(Scenario(spec, BASE, "truth")).run().trace
    t, P = meter_samples(tr.t, tr.steps_s, tr.P_ac, 50.0)
    P = P + np.random.default_rng(seed).normal(0.0, noise_W, len(P))
    write_power_log(folder / "measured.csv", t, P)
    return _write(
        folder / "calib.yaml",
        {
            "kind": "calibration",
            "scenario": str(BASE),
            # the meter stamps each interval at its start: no time shift to fit
            "measured": [{"power_csv": "measured.csv", "align_s": 0.0}],
            "parameters": params,
        },
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--noise", type=float, default=30.0, help="meter noise [W] (default 30)")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        calib = _problem(Path(tmp), args.noise, args.seed)
        t0 = time.perf_counter()
        setup = build_calibration(load_scenario(calib))
        result = setup.run()
        wall = time.perf_counter() - t0
        f = result.fit
        print(
            f"synthetic 5-parameter fit: {wall:.1f} s wall (build + fit + standard errors), "
            f"{f.evaluations} evaluations, {f.message}"
        )
        print(f"  verdict: {'PASS' if wall <= 30.0 else 'FAIL'} (target <= 30 s)")
        print(
            f"  rms {result.rms_W(result.before):.1f} W -> {result.rms_W(result.after):.1f} W "
            f"(noise of a 0.2 s window mean: {args.noise / np.sqrt(10):.1f} W)"
        )
        worst = 0.0
        for p in result.value_fits:
            truth = TRUTH[p.key][0]
            z = (p.value - truth) / p.std if p.std else float("inf")
            worst = max(worst, abs(z))
            print(
                f"  {p.key:<36} {p.value:10.4g} truth {truth:8.4g}  std {p.std:8.3g}  "
                f"error {z:+.2f} std"
            )
        print(
            f"  recovery: {'PASS' if worst <= 4 else 'FAIL'} (all within 4 std; worst {worst:.2f})"
        )
        # one evaluation: friction/drive only (split reused) vs a payload change (MuJoCo)
        model = setup.model
        x = result.values.copy()
        swap = []
        for i in range(7):
            x[0] = result.values[0] + i
            t1 = time.perf_counter()
            model.evaluate(x)
            swap.append(time.perf_counter() - t1)
        heavy = _write(
            Path(tmp) / "heavy.yaml",
            {
                **yaml.safe_load(calib.read_text()),
                "parameters": [{"key": "robot.payload.mass_kg", "min": 100.0, "max": 250.0}],
            },
        )
        hs = build_calibration(load_scenario(heavy))
        mj = []
        for i in range(3):
            t1 = time.perf_counter()
            hs.model.evaluate(np.array([150.0 + i]))
            mj.append(time.perf_counter() - t1)
        a, b = statistics.median(swap[1:]), statistics.median(mj)
        print(
            f"one evaluation: {1e3 * a:.1f} ms with the MuJoCo split reused (friction, drive), "
            f"{1e3 * b:.1f} ms with a payload change (MuJoCo re-run): {b / a:.1f}x"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

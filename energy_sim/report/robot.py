"""Outputs of a robot-program run: terminal report, results.json, trace files, figure."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from energy_sim.io.state_log import write_state_log
from energy_sim.io.traces import write_trace
from energy_sim.robot.columns import axis_columns
from energy_sim.robot.feasibility import run_excess
from energy_sim.robot.kr210 import JOINT_NAMES
from energy_sim.robot.pipeline import RobotResult
from energy_sim.robot.tracking import TrackingReport

#: energy ledger rows: (label, EnergyLedger attribute)
LEDGER_ROWS = (
    ("mechanical (net shaft)", "E_mech_net_J"),
    ("motor copper", "E_Cu_J"),
    ("motor iron", "E_Fe_J"),
    ("motor additional", "E_add_J"),
    ("inverters", "E_inv_loss_J"),
    ("rectifier", "E_rec_loss_J"),
    ("brake chopper", "E_D_J"),
    ("brakes (coils)", "E_br_J"),
    ("cabinet", "E_cab_J"),
    ("capacitor change", "dW_C_J"),
)


def format_report(
    run: RobotResult, peak_Nm: np.ndarray, rectifier_I_N_A: float | None = None
) -> str:
    """Timings, motor load utilisation and the energy ledger as text (``rectifier_I_N_A``:
    the rectifier's rated current [A], checked with the motor limits)."""
    tm, L, tr = run.timings, run.ledger, run.trace
    duration = tr.duration_s
    lines = [
        f"Program: t_c = {tm.t_c:.3f} s, last move home t_h = {tm.t_h:.3f} s "
        f"(override {run.plan.home_override:g}), t_o = {tm.t_o:.3f} s, "
        f"{len(tm.standstills)} standstills ({sum(tm.standstills):.2f} s)",
        f"Timings from the APPL_RUN/IN_HOME/STOPPED signals: t_c = {run.signal_timings.t_c:.3f} s,"
        f" t_h = {run.signal_timings.t_h:.3f} s",
        f"Run: {duration:.2f} s, {len(tr.t)} steps; brakes closed {run.brakes.n_closings} times",
        "",
        "Peak motor torque per axis [N m] (share of the motor peak torque):",
        "  "
        + "  ".join(
            f"{j} {p:.1f} ({100 * p / cap:.0f} %)"
            for j, p, cap in zip(
                JOINT_NAMES, np.abs(run.motor.tau_m).max(axis=0), peak_Nm, strict=True
            )
        ),
        _feasibility_line(run, peak_Nm, rectifier_I_N_A),
        "",
        f"Energy drawn from the grid E_ac = {L.E_ac_J / 1e3:.2f} kJ "
        f"(mean P_ac = {L.E_ac_J / duration:.0f} W), where it goes [kJ]:",
    ]
    for label, attr in LEDGER_ROWS:
        lines.append(f"  {label:<24} {getattr(L, attr) / 1e3:9.3f}")
    lines.append(f"  {'(ledger residual)':<24} {L.residual_J / 1e3:9.2e}")
    if run.tracking is not None:
        lines += ["", *format_tracking(run.tracking)]
    return "\n".join(lines)


def _feasibility_line(run: RobotResult, peak_Nm: np.ndarray, rectifier_I_N_A) -> str:
    excess = run_excess(run, peak_Nm, rectifier_I_N_A)
    if excess is None:
        supply = "" if rectifier_I_N_A is None else ", the rectifier's rated current"
        return f"Motor limits (peak torque, maximum speed{supply}) kept at every sample: feasible"
    return f"INFEASIBLE (allow_infeasible: true): {excess.describe()}"


def format_tracking(tr: TrackingReport, indent: str = "") -> list[str]:
    """The forward run's tracking report: errors, saturation, Meike (11), energies."""
    coupling = {
        "coupled": "drive chain coupled every step",
        "recorded": "steps recorded, then the whole-trace drive",
        "chunked": "drive chain over every step of each rollout chunk",
    }.get(tr.loop, tr.loop)

    def row(label: str, values: np.ndarray, fmt: str) -> str:
        cells = "  ".join(f"{j} {format(v, fmt)}" for j, v in zip(JOINT_NAMES, values, strict=True))
        return f"{indent}  {label:<34} {cells}"

    return [
        f"{indent}Forward simulation (MuJoCo step {1e3 * tr.timestep_s:.3f} ms, servo "
        f"{tr.bandwidth_hz:g} Hz, damping ratio {tr.damping_ratio:g}, {coupling}):",
        row("max tracking error [mrad]", 1e3 * tr.max_error_rad, ".2e"),
        row("RMS tracking error [mrad]", 1e3 * tr.rms_error_rad, ".2e"),
        row("torque saturation [s]", tr.saturation_s, ".3f"),
        row("torque deviation, Meike (11) [%]", tr.torque_deviation_pct, ".3f"),
        f"{indent}  energy: forward {tr.E_forward_J / 1e3:.3f} kJ, inverse dynamics "
        f"{tr.E_inverse_J / 1e3:.3f} kJ ({tr.energy_deviation_pct:+.3f} %)",
    ]


def results_dict(
    run: RobotResult,
    scenario_name: str,
    peak_Nm: np.ndarray,
    traces_format: str = "parquet",
    rectifier_I_N_A: float | None = None,
) -> dict[str, Any]:
    """The content of ``results.json`` (``traces_format``: the trace file's, for ``files``;
    ``rectifier_I_N_A`` [A]: the rectifier's rating, checked with the motor limits)."""
    tm, st, L = run.timings, run.signal_timings, run.ledger
    excess = run_excess(run, peak_Nm, rectifier_I_N_A)
    out = {
        "scenario": scenario_name,
        "kind": "robot_program",
        "timings_s": {
            "t_c": tm.t_c,
            "t_h": tm.t_h,
            "t_o": tm.t_o,
            "standstills": list(tm.standstills),
        },
        "timings_from_signals_s": {
            "t_c": st.t_c,
            "t_h": st.t_h,
            "standstills": list(st.standstills),
        },
        "home_override": run.plan.home_override,
        "energy_J": {attr: getattr(L, attr) for _, attr in (("E_ac", "E_ac_J"), *LEDGER_ROWS)},
        "ledger_residual_J": L.residual_J,
        "mean_P_ac_W": L.E_ac_J / run.trace.duration_s,
        "brake_closings": run.brakes.n_closings,
        "peak_motor_torque_Nm": dict(
            zip(JOINT_NAMES, np.abs(run.motor.tau_m).max(axis=0).tolist(), strict=True)
        ),
        "motor_peak_torque_limit_Nm": dict(zip(JOINT_NAMES, peak_Nm.tolist(), strict=True)),
        "feasible": excess is None,  # every sample within the motor and rectifier limits
        "motor_limit_excess": None if excess is None else excess.describe(),
        "files": {
            "trace": f"trace.{traces_format}",
            "states": "states.csv",
            "segments": "segments.csv",
        },
    }
    if run.tracking is not None:  # dynamics: forward (inverse-mode files keep their keys)
        out["dynamics"] = run.dynamics
        out["tracking"] = run.tracking.as_dict(JOINT_NAMES)
    return out


def write_outputs(
    run: RobotResult,
    out_dir: Path,
    traces_format: str = "parquet",
    traces_precision: str = "float64",
) -> None:
    """trace.parquet (or .csv), states.csv and segments.csv into ``out_dir`` (a fresh folder).

    ``traces_precision``: the trace's values as ``"float64"`` (exact) or ``"float32"``
    (:mod:`energy_sim.io.traces`).
    """
    s = run.motion
    trace = out_dir / f"trace.{traces_format}"
    columns = axis_columns(s, run.loads, run.trace)
    write_trace(trace, run.trace, columns, precision=traces_precision)
    write_state_log(out_dir / "states.csv", s.t, s.APPL_RUN, s.IN_HOME, s.STOPPED)
    with (out_dir / "segments.csv").open("w", newline="", encoding="utf-8") as fh:
        rows = run.plan.table()
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def write_figure(run: RobotResult, path: Path) -> None:
    """P_ac, P_inv and U_dc over time, with the program's standstills shaded."""
    from energy_sim.report.plotting import pyplot

    plt = pyplot()
    tr, s = run.trace, run.motion
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), dpi=110, sharex=True)
    a1.plot(tr.t, tr.P_ac / 1e3, lw=0.8, label="P_ac (grid)")
    a1.plot(tr.t, tr.P_inv / 1e3, lw=0.6, alpha=0.7, label="P_inv (inverters)")
    stopped = s.STOPPED[: len(tr.t)].astype(float)
    a1.fill_between(
        tr.t,
        0,
        stopped * np.max(tr.P_ac) / 1e3,
        step="post",
        color="0.85",
        label="STOPPED",
        zorder=0,
    )
    a1.set_ylabel("power [kW]")
    a1.legend(fontsize=7, loc="upper right")
    a1.grid(alpha=0.3)
    a2.plot(tr.t, tr.U_dc, lw=0.8, color="C3")
    a2.set_ylabel("U_dc [V]")
    a2.set_xlabel("time [s]")
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)

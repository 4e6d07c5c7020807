"""Trace files: documented columnar CSV, atomic write, extra per-axis columns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from energy_sim.drive.chain import PowerTrace, simulate_drive
from energy_sim.drive.params import DriveParams
from energy_sim.drive.synthetic import synthetic_cycle
from energy_sim.exceptions import DriveError
from energy_sim.io.traces import read_trace_csv, write_trace_csv
from energy_sim.robot.columns import trace_columns

DT = 1e-3


@pytest.fixture(scope="module")
def trace() -> PowerTrace:
    load = synthetic_cycle(DT, 3.0, seed=2)
    return simulate_drive(DriveParams(), DT, load.tau_m, load.omega_m)


def test_round_trip_with_extra_axis_columns(tmp_path: Path, trace: PowerTrace) -> None:
    q = np.cumsum(trace.I_ph, axis=0) * 1e-3  # any (N, 6) signal
    path = write_trace_csv(
        tmp_path / "r1_run0.csv", trace, {"q_rad": q, "tau_g_Nm": -q}, float_format="%.17g"
    )
    cols = read_trace_csv(path)
    names = list(cols)
    assert names[:4] == ["t_s", "P_ac_W", "P_rec_W", "P_rec_loss_W"]
    assert "U_dc_V" in names and "gamma_br" in names and "gamma_D" in names
    assert names.index("A6_I_ph_A") < names.index("A1_q_rad") < names.index("A1_tau_g_Nm")
    assert len(names) == 16 + 7 * 6 + 2 * 6
    np.testing.assert_array_equal(cols["P_ac_W"], trace.P_ac)
    np.testing.assert_array_equal(cols["A2_P_mel_W"], trace.P_mel[:, 1])
    np.testing.assert_array_equal(cols["A3_q_rad"], q[:, 2])
    np.testing.assert_array_equal(cols["t_s"], trace.t)
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_default_format_keeps_ten_digits(tmp_path: Path, trace: PowerTrace) -> None:
    cols = read_trace_csv(write_trace_csv(tmp_path / "t.csv", trace))
    np.testing.assert_allclose(cols["U_dc_V"], trace.U_dc, rtol=1e-9)
    header = (tmp_path / "t.csv").read_text().splitlines()[0]
    assert header == ",".join(trace_columns(trace))


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"q": np.zeros((3000, 6))}, "must be an identifier ending in a unit"),
        ({"q_furlong": np.zeros((3000, 6))}, "must be an identifier ending in a unit"),
        ({"q_rad": np.zeros((3000, 5))}, r"expected shape \(3000, 6\)"),
        ({"P_m_W": np.zeros((3000, 6))}, "clashes with a built-in"),
    ],
)
def test_bad_extra_columns_leave_no_file(
    tmp_path: Path, trace: PowerTrace, extra: dict[str, np.ndarray], message: str
) -> None:
    target = tmp_path / "r1.csv"
    target.write_text("previous run\n")
    with pytest.raises(DriveError, match=message):
        write_trace_csv(target, trace, extra)
    assert target.read_text() == "previous run\n"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r1.csv"]


def test_failed_write_removes_temporary_file(tmp_path: Path, trace: PowerTrace) -> None:
    with pytest.raises(ValueError, match="format"):  # fails mid-write, after mkstemp
        write_trace_csv(tmp_path / "x.csv", trace, float_format="%q")
    assert list(tmp_path.iterdir()) == []

"""Measured power logs: read, write, and what makes a log unreadable."""

from __future__ import annotations

import numpy as np
import pytest

from energy_sim.exceptions import DataError
from energy_sim.io.power_log import read_power_log, write_power_log


def test_round_trip_is_exact(tmp_path):
    t = np.arange(0.0, 2.0, 0.02)
    P = 1000.0 + 300.0 * np.sin(t) + 1e-7
    log = read_power_log(write_power_log(tmp_path / "log.csv", t, P))
    assert np.array_equal(log.t, t) and np.array_equal(log.P_ac, P)
    assert log.interval_s == pytest.approx(0.02, rel=1e-12)


def test_other_columns_are_ignored_in_any_order(tmp_path):
    path = tmp_path / "meter.csv"
    path.write_text("U_V,P_ac_W,t_s\n400,100.5,0.0\n401,110,0.05\n\n399,120,0.1\n")
    log = read_power_log(path)
    assert log.t.tolist() == [0.0, 0.05, 0.1] and log.P_ac.tolist() == [100.5, 110.0, 120.0]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t_s,P_ac_W\n0,1\n", "needs at least 2 samples, got 1"),
        ("t_s,P_ac_W\n0,1\n0.05,2,3\n", "line 3: expected 2 values, got 3"),
        ("t_s,P_ac_W\n0,1\nx,2\n", "line 3: t_s = 'x': not a number"),
        ("t_s,P_ac_W\n0,1\n0.05,inf\n", "line 3: P_ac_W = 'inf': must be finite"),
        ("t_s,P_ac_W\n0,1\n0,2\n", "line 3: t_s = 0.0 does not increase (previous 0.0)"),
        (
            "",
            "line 1: header needs the columns t_s and P_ac_W (others are ignored), missing "
            "t_s, P_ac_W; got []",
        ),
    ],
)
def test_malformed_logs(tmp_path, text, message):
    path = tmp_path / "log.csv"
    path.write_text(text)
    with pytest.raises(DataError) as exc:
        read_power_log(path)
    assert str(exc.value) == f"{path}: {message}"


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(DataError, match="power log not found"):
        read_power_log(tmp_path / "none.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00t_s")
    with pytest.raises(DataError, match="not a UTF-8 text file"):
        read_power_log(tmp_path / "bin.csv")

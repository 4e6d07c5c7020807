"""The recording drive bank: the step hook's traces equal the whole-trace drive."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from energy_sim.drive.brakes import brake_schedule
from energy_sim.drive.chain import DriveBank, PowerTrace, simulate_drive
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.ledger import energy_ledger
from energy_sim.drive.params import DriveParams
from energy_sim.drive.recorder import RecordingBank
from energy_sim.drive.synthetic import synthetic_cycle
from energy_sim.exceptions import DriveError

P = DriveParams()
DT = 1e-3


def loads(n_robots: int, seconds: float = 6.0):
    out = []
    for r in range(n_robots):
        load = synthetic_cycle(DT, seconds, seed=5 + r)
        out.append((load, brake_schedule(load.moving, DT, T_b_s=0.5 + r)))
    return out


def fields_equal(a: PowerTrace, b: PowerTrace) -> list[str]:
    """Fields of two traces that differ (arrays compared exactly)."""
    bad = []
    for f in dataclasses.fields(PowerTrace):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "avg":
            same = all(np.array_equal(u, v) for u, v in zip(x, y, strict=True))
        elif f.name == "bus_final":
            same = x == y
        else:
            same = np.array_equal(np.asarray(x), np.asarray(y))
        if not same:
            bad.append(f.name)
    return bad


@pytest.mark.parametrize("mode", ["fixed", "running"])
def test_recorded_steps_equal_the_whole_trace(mode):
    runs = loads(3)
    params = [P, DriveParams(P_cab_W=300.0), P]
    starts = [DcBusState(0.0, -120.0, 0), DcBusState(0.0, -35.0, 0), DcBusState(0.0, 0.0, 0)]
    wholes = [
        simulate_drive(p, DT, ld.tau_m, ld.omega_m, br.gamma_br, bus_state=s)
        for p, (ld, br), s in zip(params, runs, starts, strict=True)
    ]
    avg = [w.avg for w in wholes] if mode == "fixed" else "running"
    if mode == "running":
        wholes = [
            simulate_drive(p, DT, ld.tau_m, ld.omega_m, br.gamma_br, avg="running", bus_state=s)
            for p, (ld, br), s in zip(params, runs, starts, strict=True)
        ]
    N = len(runs[0][0].moving)
    bank = RecordingBank(params, DT, N, avg=avg, bus_states=starts)
    for j in range(N):
        tau = np.stack([ld.tau_m[j] for ld, _ in runs])
        omega = np.stack([ld.omega_m[j] for ld, _ in runs])
        gamma = np.array([br.gamma_br[j] for _, br in runs])
        P_ac = bank.on_step(j * DT, tau, omega, gamma)
        assert np.array_equal(P_ac, [w.P_ac[j] for w in wholes])
    for trace, whole in zip(bank.traces(), wholes, strict=True):
        assert fields_equal(trace, whole) == []
        assert energy_ledger(trace) == energy_ledger(whole)


def test_drive_bank_hook_returns_grid_power():
    ((load, br),) = loads(1, seconds=2.0)
    bank, ref = DriveBank([P], DT), DriveBank([P], DT)
    for j in range(len(load.moving)):
        P_ac = bank.on_step(
            j * DT, load.tau_m[j : j + 1], load.omega_m[j : j + 1], br.gamma_br[j : j + 1]
        )
        assert (
            P_ac[0]
            == ref.step(
                load.tau_m[j : j + 1], load.omega_m[j : j + 1], br.gamma_br[j : j + 1]
            ).P_ac[0]
        )


def test_recording_bank_limits():
    with pytest.raises(DriveError, match="n_steps = 0: must be an integer >= 1"):
        RecordingBank([P], DT, 0)
    bank = RecordingBank([P], DT, 2)
    with pytest.raises(DriveError, match="no step recorded yet"):
        bank.traces()
    zero, on = np.zeros((1, 6)), np.ones(1, dtype=bool)
    bank.on_step(0.0, zero, zero, on)
    bank.on_step(DT, zero, zero, on)
    with pytest.raises(DriveError, match="the bank records 2 steps, this is step 2"):
        bank.on_step(2 * DT, zero, zero, on)
    with pytest.raises(DriveError, match="NaN or inf"):
        RecordingBank([P], DT, 5).on_step(0.0, np.full((1, 6), np.inf), zero, on)


@pytest.mark.parametrize("mode", ["fixed", "running"])
def test_steps_in_chunks_equal_steps_one_by_one(mode):
    """on_steps (one compiled call per chunk, as the chunked forward loop drives it) gives
    every field of every trace bit for bit as on_step, whatever the chunks."""
    runs = loads(3, seconds=3.0)
    params = [P, DriveParams(P_cab_W=300.0), P]
    N = len(runs[0][0].moving)
    tau = np.stack([ld.tau_m for ld, _ in runs], axis=1)  # (N, R, n)
    omega = np.stack([ld.omega_m for ld, _ in runs], axis=1)
    gamma = np.stack([br.gamma_br for _, br in runs], axis=1)  # (N, R) int8 0/1
    avg = "running"
    if mode == "fixed":
        avg = [
            simulate_drive(p, DT, ld.tau_m, ld.omega_m, br.gamma_br).avg
            for p, (ld, br) in zip(params, runs, strict=True)
        ]
    one = RecordingBank(params, DT, N, avg=avg)
    for j in range(N):
        one.on_step(j * DT, tau[j], omega[j], gamma[j])
    chunked = RecordingBank(params, DT, N, avg=avg)
    cuts = [0, 1, 17, 1000, N - 1, N]
    for k0, k1 in itertools.pairwise(cuts):
        P_ac = chunked.on_steps(k0 * DT, tau[k0:k1], omega[k0:k1], gamma[k0:k1].astype(bool))
        assert P_ac.shape == (k1 - k0, 3)
    assert chunked.steps == N and chunked.bus_states == one.bus_states
    for a, b in zip(chunked.traces(), one.traces(), strict=True):
        assert fields_equal(a, b) == []


def test_steps_in_chunks_refuse_bad_input():
    bank = RecordingBank([P, P], DT, 10)
    tau, on = np.zeros((4, 2, 6)), np.ones((4, 2), dtype=bool)
    with pytest.raises(DriveError, match=r"expected shapes \(K, 2, 6\), \(K, 2, 6\), \(K, 2\)"):
        bank.on_steps(0.0, tau, tau, on[:, :1])
    with pytest.raises(DriveError, match="NaN or inf"):
        bank.on_steps(0.0, np.full((4, 2, 6), np.nan), tau, on)
    with pytest.raises(DriveError, match="every value must be 0 or 1"):
        bank.on_steps(0.0, tau, tau, np.full((4, 2), 2))
    bank.on_steps(0.0, tau, tau, on)
    bank.on_steps(4 * DT, tau, tau, on.astype(np.int8))  # 0/1 integers as well
    with pytest.raises(DriveError, match=r"records 10 steps; steps 8..11 asked"):
        bank.on_steps(8 * DT, tau, tau, on)

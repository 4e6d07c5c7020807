"""Re-timed standstills of a sampled reference program, without Ruckig or MuJoCo.

Production varies how long the process standstills last (a weld sequence that
takes longer, a part that arrives late), not the moves between them. A
standstill holds one pose at rest, so its loads are constant; a move keeps its
shape and only shifts in time. The samples and the MuJoCo split of a program
whose standstills last other durations therefore follow from the reference
ones:

* the segments shift: each starts where the previous one ends, with the same
  arithmetic as :func:`energy_sim.motion.program.plan` (``t + duration``), so
  the segment table equals a fresh plan's bit for bit;
* a move's rows are copied (q, q̇, q̈ and the split τ_I, τ_g at the same
  instants after the segment start); its sample instants are recomputed from
  the shifted ends as :meth:`~energy_sim.motion.program.ProgramPlan.sample`
  does;
* a standstill is sampled anew on its interval
  (:func:`~energy_sim.motion.program.standstill_nodes`) with the loads of its
  reference rows.

The result equals planning, sampling and splitting the re-timed program from
scratch to rounding (tests: ~1e-12 N·m and J), at a fraction of the cost — the
cell robot's :meth:`~energy_sim.cell.period.CellRobot.with_standstills` uses it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import (
    Motion,
    ProgramPlan,
    ProgramSpec,
    StandstillStep,
    standstill_nodes,
)


def standstill_durations(program: ProgramSpec) -> tuple[float, ...]:
    """Durations [s] of the program's standstill steps, in program order (process and wait)."""
    return tuple(float(s.duration_s) for s in program.steps if s.type == "standstill")


def with_standstill_durations(program: ProgramSpec, durations_s: Sequence[float]) -> ProgramSpec:
    """``program`` with its standstill steps lasting ``durations_s`` [s] (one per standstill).

    Raises :class:`ParameterError` naming the count or the value at fault.
    """
    stand = [i for i, s in enumerate(program.steps) if s.type == "standstill"]
    values = [float(x) for x in durations_s]
    if len(values) != len(stand):
        raise ParameterError(
            f"durations_s: {len(values)} values given, the program has {len(stand)} standstills"
        )
    steps = list(program.steps)
    for j, (i, d) in enumerate(zip(stand, values, strict=True)):
        if not (math.isfinite(d) and d > 0):
            raise ParameterError(f"durations_s[{j}] = {d!r} s: must be a finite number > 0")
        steps[i] = StandstillStep(d, kind=steps[i].kind)
    return dataclasses.replace(program, steps=tuple(steps))


def retime_plan(plan: ProgramPlan, program: ProgramSpec) -> ProgramPlan:
    """``plan`` (of the same program up to standstill durations) with ``program``'s durations."""
    steps = program.steps
    segments, t = [], 0.0
    for seg in plan.segments:
        if seg.kind == "standstill":
            step = steps[seg.index]
            d = float(step.duration_s)
            name = f"standstill {d:g} s ({step.kind})"
            seg = dataclasses.replace(seg, name=name, t_start=t, t_end=t + d)
        else:  # the same move, shifted: plan()'s t + move.duration_s
            seg = dataclasses.replace(seg, t_start=t, t_end=t + seg.move.duration_s)
        segments.append(seg)
        t = seg.t_end
    return ProgramPlan(tuple(segments), plan.home_pose, plan.home_reference_s)


def retime_samples(
    plan: ProgramPlan,
    motion: Motion,
    split: SplitTorques,
    new_plan: ProgramPlan,
    dt_s: float,
    standstill_dt_s: float | None,
) -> tuple[Motion, SplitTorques]:
    """The samples and split of ``new_plan`` from those of ``plan`` (sampled without a hold).

    ``motion``/``split`` are ``plan.sample(dt_s, standstill_dt_s=standstill_dt_s)``
    and its split; ``new_plan`` is :func:`retime_plan` of ``plan``.
    """
    K = len(plan.segments)
    seg = motion.segment
    prog = seg >= 0
    if len(new_plan.segments) != K or int(np.count_nonzero(~prog)) != 1:
        raise ParameterError("retime_samples: needs the re-timed plan of a sample without a hold")
    counts = np.bincount(seg[prog], minlength=K)
    starts = np.concatenate(([0], np.cumsum(counts)))
    rows, times = [], []  # per new block: reference row indices and sample instants
    for k, new in enumerate(new_plan.segments):
        a, c = int(starts[k]), int(counts[k])
        if c == 0:
            continue  # a zero-length move: no samples
        if new.move is None:
            t = standstill_nodes(new.t_start, new.t_end, dt_s, standstill_dt_s)[:-1]
            rows.append(np.full(len(t), a))  # constant loads: the reference's first row
        else:
            t = np.linspace(new.t_start, new.t_end, c + 1)[:-1]
            rows.append(np.arange(a, a + c))
        times.append(t)
    rows.append(np.array([len(seg) - 1]))  # the arrival home
    times.append(np.array([new_plan.duration_s]))
    idx = np.concatenate(rows)
    segment = seg[idx]
    in_home = segment == -1
    standstill = np.array([s.move is None for s in new_plan.segments] + [False])
    out = Motion(
        t=np.concatenate(times),
        q=motion.q[idx],
        qd=motion.qd[idx],
        qdd=motion.qdd[idx],
        segment=segment,
        APPL_RUN=~in_home,
        IN_HOME=in_home,
        STOPPED=standstill[segment] | in_home,
    )
    return out, SplitTorques(split.tau_I[idx], split.tau_g[idx])

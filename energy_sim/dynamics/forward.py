"""Forward simulation: MuJoCo steps the robots under servo control, a hook gets every step.

The model carries R robots of n axes each (one robot, or the composed cell),
their ``motor`` actuators turned into servos by :mod:`.servo`, and one
``actuatorfrc`` sensor per axis. The control of every step is computed before
the run (feed-forward + PD references, :func:`.servo.servo_ctrl`), so each
physics step is one ``mj_step`` in C. Two faces over the same steps:

* :class:`ForwardLoop` — the **coupled loop**: after each step it hands every
  robot's motor torque and speed to a :class:`StepHook` (the drive chain of
  all robots at once, :meth:`energy_sim.drive.chain.DriveBank.on_step`), which
  returns the grid power. It runs in chunks (:meth:`ForwardLoop.advance`), so the
  same loop runs alone or inside a Gymnasium environment's ``step``.
* :func:`rollout_record` — the **fast path** when nothing feeds back into the
  mechanics: ``mujoco.rollout`` records the same steps (bit for bit), and the
  whole-trace drive runs after it.

Sampling (semi-implicit Euler): step k takes the state (q_k, v_k) at t_k = k·h,
applies the actuator torque τ_k over [t_k, t_k + h) and ends at q_{k+1} =
q_k + h·v_{k+1}. The step velocities are staggered half a step; the joint speed
*at* t_k is their mean (v_k + v_{k+1})/2, which the hook and the record use
(docs/forward.md): pairing τ_k with v_k or v_{k+1} instead biases the mechanical
energy by ∓h/2·∫τ·q̈ dt.

Events (e.g. a payload change) are callables that edit the model in place
before a given step; both faces apply them at the same step.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple, Protocol

import mujoco
import mujoco.rollout
import numpy as np

from energy_sim.exceptions import ModelError, ParameterError

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS

#: An edit of the model before a step, e.g. a new payload (then ``mj_setConst``).
ModelEvent = Callable[[mujoco.MjModel], None]


class StepHook(Protocol):
    """Receives every physics step of all robots at once and returns their grid power."""

    def on_step(
        self, t_s: float, tau_m_Nm: np.ndarray, omega_m_rad_s: np.ndarray, gamma_br: np.ndarray
    ) -> np.ndarray:
        """One step [t_s, t_s + h): motor torques applied over it (R, n) [N·m], motor speeds
        at t_s (R, n) [rad/s], brake states (R,) 0/1; returns P_ac (R,) [W].

        The arrays are the loop's buffers, valid during the call only (copy to keep).
        """
        ...


class ServoAxes(NamedTuple):
    """Where the axes of R robots sit in the model, shapes (R, n)."""

    qpos: np.ndarray  #: qpos addresses
    dof: np.ndarray  #: dof (qvel) addresses
    actuator: np.ndarray  #: actuator ids
    sensor: np.ndarray  #: sensordata addresses of the actuatorfrc sensors
    gear: np.ndarray  #: G of each actuator, Meike (5)


def servo_axes(model: mujoco.MjModel, joints: Sequence[Sequence[str]]) -> ServoAxes:
    """:class:`ServoAxes` of robots whose joint names are ``joints`` (R lists of n).

    Each joint needs an actuator of the same name and a sensor ``<name>_tau_m``
    of type ``actuatorfrc`` on it (:func:`add_torque_sensors`).
    """
    rows = []
    for names in joints:
        row = []
        for name in names:
            jid = _id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            aid = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            sid = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{name}_tau_m")
            if model.sensor_type[sid] != mujoco.mjtSensor.mjSENS_ACTUATORFRC:
                raise ModelError(f"sensor {name}_tau_m: must be of type actuatorfrc")
            row.append(
                (
                    model.jnt_qposadr[jid],
                    model.jnt_dofadr[jid],
                    aid,
                    model.sensor_adr[sid],
                    model.actuator_gear[aid, 0],
                )
            )
        rows.append(row)
    a = np.array(rows, dtype=float)
    i = a[..., :4].astype(int)
    return ServoAxes(i[..., 0], i[..., 1], i[..., 2], i[..., 3], a[..., 4])


def add_torque_sensors(spec: mujoco.MjSpec, actuators: Sequence[str]) -> None:
    """Add one ``actuatorfrc`` sensor ``<actuator>_tau_m`` per actuator name to ``spec``."""
    for name in actuators:
        spec.add_sensor(
            name=f"{name}_tau_m",
            type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
            objtype=mujoco.mjtObj.mjOBJ_ACTUATOR,
            objname=name,
        )


class ForwardRecord(NamedTuple):
    """A forward run at the N + 1 instants t_k = k·h (the N steps and the end state).

    Per robot and axis (N + 1, R, n): q [rad], qd [rad/s] the joint speed at t_k
    (mean of the staggered step velocities), qdd [rad/s²] the step acceleration
    (v_{k+1} − v_k)/h (0 at the end), tau_m [N·m] the motor torque applied over
    step k (the last row: at the end state), omega_m = G·qd [rad/s].
    ``P_ac`` (N, R) [W]: what the hook returned per step (None without hook).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau_m: np.ndarray
    omega_m: np.ndarray
    P_ac: np.ndarray | None


class _Run:
    """Shared set-up of both faces: shapes, the start state, the event table."""

    def __init__(self, model, axes, ctrl, q0, events) -> None:
        self.model, self.axes = model, axes
        self.R, self.n = axes.actuator.shape
        ctrl = np.ascontiguousarray(ctrl, dtype=float)
        if ctrl.ndim != 2 or ctrl.shape[1] != model.nu or ctrl.shape[0] < 2:
            raise ParameterError(
                f"ctrl: expected shape (N + 1 >= 2, {model.nu}) (one row per step and the end "
                f"state), got {ctrl.shape}"
            )
        self.ctrl = ctrl
        self.N = ctrl.shape[0] - 1
        self.h = float(model.opt.timestep)
        self.q0 = np.asarray(q0, dtype=float).reshape(self.R, self.n)
        self.events = {int(k): tuple(v) for k, v in (events or {}).items()}
        bad = [k for k in self.events if not 0 <= k < self.N]
        if bad:
            raise ParameterError(f"events at steps {sorted(bad)}: must be in [0, {self.N})")
        self.q_idx, self.v_idx = axes.qpos.ravel(), axes.dof.ravel()
        self.a_idx, self.s_idx = axes.actuator.ravel(), axes.sensor.ravel()
        # contiguous addresses (the usual case) are read as slices, cheaper than take()
        self.q_sel, self.v_sel, self.a_sel = (
            _selector(i) for i in (self.q_idx, self.v_idx, self.a_idx)
        )
        self.halfG = 0.5 * axes.gear.ravel()
        shape = (self.N + 1, self.R * self.n)
        self.Q, self.V, self.TAU = np.empty(shape), np.empty(shape), np.empty(shape)

    def start(self, data: mujoco.MjData) -> None:
        """Step 0's events, the data reset to the start pose at rest."""
        for event in self.events.get(0, ()):
            event(self.model)
        mujoco.mj_resetData(self.model, data)
        data.qpos[self.q_idx] = self.q0.ravel()
        self.Q[0] = self.q0.ravel()
        self.V[0] = 0.0

    def store(self, k0: int, k1: int, states, sensors, off_q: int, off_v: int) -> None:
        """Steps k0..k1 − 1 of a ``mujoco.rollout`` piece (its ``states`` (K, state) and
        ``sensors`` (K, nsensor) of this model) into the record."""
        self.TAU[k0:k1] = sensors[:, self.s_idx]
        self.Q[k0 + 1 : k1 + 1] = states[:, off_q + self.q_idx]
        self.V[k0 + 1 : k1 + 1] = states[:, off_v + self.v_idx]

    def finish(self, data: mujoco.MjData, P_ac) -> ForwardRecord:
        """The end state's motor torque (ctrl row N), then the record.

        Raises ModelError if MuJoCo warned during the run (e.g. a diverging
        simulation, which MuJoCo would silently reset).
        """
        data.ctrl[:] = self.ctrl[self.N]
        mujoco.mj_forward(self.model, data)
        _check_warnings([data], self.h)
        self.TAU[self.N] = data.actuator_force[self.a_idx]
        R, n, N = self.R, self.n, self.N
        # copies: a loop that is reset and run again refills its buffers
        Q, V, TAU = (x.reshape(N + 1, R, n).copy() for x in (self.Q, self.V, self.TAU))
        qd = np.empty_like(V)
        qd[:N] = 0.5 * (V[:N] + V[1:])
        qd[N] = V[N]
        qdd = np.zeros_like(V)
        qdd[:N] = (V[1:] - V[:N]) / self.h
        t = self.h * np.arange(N + 1)
        P = None if P_ac is None else P_ac.copy()
        return ForwardRecord(t, Q, qd, qdd, TAU, qd * self.axes.gear, P)


class ForwardLoop:
    """The coupled step loop: ``mj_step``, then the hook, for N steps.

    Args:
        model: servo-configured model (its time step h); events edit it in place.
        axes: where the robots' axes are (:func:`servo_axes`).
        ctrl: (N + 1, nu) actuator controls, one row per step and one for the end state.
        q0: (R, n) start pose [rad]; the robots start at rest.
        hook: receives every step (None: mechanics only).
        gamma_br: (N, R) brake states passed to the hook (default: all open).
        events: {step k: [edit, ...]} applied before step k.

    :meth:`advance` runs a chunk of steps (an environment's ``step``), :meth:`run`
    the rest; :meth:`record` returns the :class:`ForwardRecord` once done.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        axes: ServoAxes,
        ctrl: np.ndarray,
        q0: np.ndarray,
        *,
        hook: StepHook | None = None,
        gamma_br: np.ndarray | None = None,
        events: Mapping[int, Sequence[ModelEvent]] | None = None,
    ) -> None:
        self._run = r = _Run(model, axes, ctrl, q0, events)
        self.hook = hook
        if gamma_br is None:
            gamma_br = np.ones((r.N, r.R), dtype=np.int8)
        g = np.asarray(gamma_br)
        if g.shape != (r.N, r.R) or not np.isin(g, (0, 1)).all():
            raise ParameterError(f"gamma_br: expected shape ({r.N}, {r.R}) of 0/1, got {g.shape}")
        self.gamma_br = np.ascontiguousarray(g, dtype=bool)  # the hook's brake states
        self.data = mujoco.MjData(model)
        self.P_ac = np.zeros((r.N, r.R)) if hook is not None else None
        self.reset()

    @property
    def n_steps(self) -> int:
        return self._run.N

    @property
    def timestep_s(self) -> float:
        return self._run.h

    @property
    def step_index(self) -> int:
        """Steps done so far (the next step's index)."""
        return self._k

    @property
    def done(self) -> bool:
        return self._k >= self._run.N

    def reset(self) -> None:
        """Back to the start state (step 0's events applied again)."""
        self._run.start(self.data)
        self._k = 0

    def advance(self, n_steps: int | None = None) -> int:
        """Run up to ``n_steps`` more steps (None: to the end); returns the step index."""
        r, d, m, hook = self._run, self.data, self._run.model, self.hook
        k0 = self._k
        k1 = r.N if n_steps is None else min(r.N, k0 + int(n_steps))
        Q, V, TAU, ctrl, events = r.Q, r.V, r.TAU, r.ctrl, r.events
        halfG, shape, h, gamma, P = r.halfG, (r.R, r.n), r.h, self.gamma_br, self.P_ac
        # contiguous addresses (the usual case) are read through kept views of the data's
        # arrays (MuJoCo never moves them), others with take()
        sels = (r.a_sel, r.v_sel, r.q_sel)
        direct = all(isinstance(x, slice) for x in sels)
        force, qvel, qpos = d.actuator_force, d.qvel, d.qpos
        if direct:
            force, qvel, qpos = force[sels[0]], qvel[sels[1]], qpos[sels[2]]
        ctrl_now = d.ctrl
        omega = np.empty(shape)
        w = omega.reshape(-1)
        for k in range(k0, k1):
            if k in events and k > 0:  # step 0's events were applied at reset
                for event in events[k]:
                    event(m)
            ctrl_now[:] = ctrl[k]
            mujoco.mj_step(m, d)
            tau = TAU[k]  # the torque applied over step k, then the state after it
            if direct:
                tau[:], V[k + 1], Q[k + 1] = force, qvel, qpos
            else:
                force.take(r.a_idx, out=tau)
                qvel.take(r.v_idx, out=V[k + 1])
                qpos.take(r.q_idx, out=Q[k + 1])
            if hook is not None:
                np.add(V[k], V[k + 1], out=w)
                w *= halfG  # ω_m at t_k = G·(v_k + v_{k+1})/2
                P[k] = hook.on_step(k * h, tau.reshape(shape), omega, gamma[k])
        self._k = k1
        return k1

    def run(self) -> ForwardRecord:
        """Run to the end and return the record."""
        self.advance()
        return self.record()

    def record(self) -> ForwardRecord:
        """The :class:`ForwardRecord` of the finished run."""
        if not self.done:
            raise ParameterError(
                f"record: the run is at step {self._k} of {self._run.N}; advance() to the end"
            )
        return self._run.finish(self.data, self.P_ac)


def rollout_record(
    model: mujoco.MjModel,
    axes: ServoAxes,
    ctrl: np.ndarray,
    q0: np.ndarray,
    *,
    events: Mapping[int, Sequence[ModelEvent]] | None = None,
    chunk_steps: int | None = None,
    on_chunk: Callable[[int, int, np.ndarray, np.ndarray], object] | None = None,
) -> ForwardRecord:
    """The same N steps as :class:`ForwardLoop` with ``mujoco.rollout``.

    The run is cut at the event steps (and every ``chunk_steps`` steps); each piece
    continues from the state and the solver warm start the previous one left, so
    the record equals the loop's bit for bit. After each piece,
    ``on_chunk(k0, k1, tau_m, omega_m)`` receives its motor torques and speeds
    (K, R, n) at t_k, computed as the loop hands them to its hook (the chunked
    loop: the drive bank over every step of the piece).
    """
    if chunk_steps is not None:
        _check_chunk_steps(chunk_steps)
    r = _Run(model, axes, ctrl, q0, events)
    data = mujoco.MjData(model)
    r.start(data)
    n_state = mujoco.mj_stateSize(model, _FULL)
    off_q = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
    off_v = off_q + model.nq
    state = np.empty(n_state)
    mujoco.mj_getState(model, data, state, _FULL)
    warm = data.qacc_warmstart.copy()
    cuts = sorted({0, *r.events, r.N, *range(0, r.N, chunk_steps or r.N)})
    shape = (r.R, r.n)
    for k0, k1 in itertools.pairwise(cuts):
        if k0 > 0:
            for event in r.events.get(k0, ()):
                event(model)
        states, sensors = mujoco.rollout.rollout(
            model, data, state[None], r.ctrl[None, k0:k1], initial_warmstart=warm[None]
        )
        r.store(k0, k1, states[0], sensors[0], off_q, off_v)
        state = states[0, -1].copy()
        warm = data.qacc_warmstart.copy()  # the solver's warm start after the piece
        if on_chunk is not None:
            K = k1 - k0
            omega = (r.V[k0:k1] + r.V[k0 + 1 : k1 + 1]) * r.halfG  # ForwardLoop's ω_m
            on_chunk(k0, k1, r.TAU[k0:k1].reshape(K, *shape), omega.reshape(K, *shape))
    mujoco.mj_setState(model, data, state, _FULL)
    return r.finish(data, None)


def _selector(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous ascending addresses, else the index array."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        label = str(kind).split("_")[-1].lower()
        raise ModelError(f"model has no {label} {name!r}")
    return i


#: Steps per chunk of the chunked loop (:func:`rollout_record` with ``chunk_steps``,
#: :func:`split_rollout_record`; 1 s at the default 1 ms step): long
#: enough that a rollout call's set-up is negligible, short enough that the drive
#: follows the mechanics closely.
CHUNK_STEPS = 1000


def split_rollout_record(
    models: Sequence[mujoco.MjModel],
    axes: Sequence[ServoAxes],
    ctrls: Sequence[np.ndarray],
    q0: np.ndarray,
    *,
    events: Sequence[Mapping[int, Sequence[ModelEvent]] | None] | None = None,
    nthread: int = 1,
    chunk_steps: int = CHUNK_STEPS,
    on_chunk: Callable[[int, int, np.ndarray, np.ndarray], object] | None = None,
) -> ForwardRecord:
    """R robots, each in a model of its own, stepped together: one ``mujoco.rollout`` call
    per chunk of steps advances all R models on ``nthread`` threads.

    ``models[i]`` carries robot i alone (``axes[i]`` of shape (1, n)), ``ctrls[i]``
    (N + 1, nu_i) its controls, ``q0`` (R, n) the start poses, ``events[i]`` its model
    edits. The chunks are cut every ``chunk_steps`` steps and at every robot's
    events; after each, ``on_chunk(k0, k1, tau_m, omega_m)`` receives the chunk's
    motor torques and speeds (K, R, n) at t_k (as :class:`ForwardLoop`'s hook: the
    drive bank of all robots). Each model's steps are those of a :class:`ForwardLoop`
    on it, except that a chunk starts the constraint solver from the previous
    step's acceleration rebuilt from its velocities ((v_{k+1} − v_k)/h, the
    semi-implicit Euler step) — MuJoCo's rollout does not return the solver's own
    warm start — so a model's record equals an unchunked run of it to the solver's
    tolerance (≤ 1e-12 rad in the tests), and is the same for any thread count.
    Returns the record of all R robots, shaped as a composed model's.
    """
    R = len(models)
    if not (len(axes) == len(ctrls) == R) or np.shape(q0)[0] != R:
        raise ParameterError(f"models, axes, ctrls, q0: need one per robot ({R})")
    _check_chunk_steps(chunk_steps)
    sizes = {(m.nq, m.nv, m.nu, m.na, m.nsensor) for m in models}
    if len(sizes) != 1:
        raise ModelError(
            f"models: sizes (nq, nv, nu, na, nsensor) differ {sorted(sizes)}; one rollout "
            "call steps models of one size"
        )
    events = [None] * R if events is None else list(events)
    runs = [
        _Run(m, a, c, q, e) for m, a, c, q, e in zip(models, axes, ctrls, q0, events, strict=True)
    ]
    N, h = runs[0].N, runs[0].h
    if any(r.N != N or r.h != h or r.R != 1 for r in runs):
        raise ParameterError("models, ctrls: every robot needs one robot, the same steps and h")
    m0 = models[0]
    n_state = mujoco.mj_stateSize(m0, _FULL)
    off_q = mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_TIME)
    off_v = off_q + m0.nq
    nv = m0.nv
    datas = [mujoco.MjData(m) for m in models]
    state = np.empty((R, n_state))
    for i, (r, d) in enumerate(zip(runs, datas, strict=True)):
        r.start(d)  # step 0's events, the start pose at rest
        mujoco.mj_getState(r.model, d, state[i], _FULL)
    warm = np.stack([d.qacc_warmstart.copy() for d in datas])
    cuts = sorted({0, N, *range(0, N, chunk_steps), *(k for r in runs for k in r.events)})
    # one MjData per thread (rollout runs as many threads as it gets datas); a fresh pool
    # per call measured faster here than rollout's persistent pool (docs/forward.md)
    thread_data = [mujoco.MjData(m0) for _ in range(max(1, min(int(nthread), R)))]
    halfG = np.stack([r.halfG for r in runs])  # (R, n)
    for k0, k1 in itertools.pairwise(cuts):
        if k0 > 0:
            for r in runs:
                for event in r.events.get(k0, ()):
                    event(r.model)
        control = np.stack([r.ctrl[k0:k1] for r in runs])
        states, sensors = mujoco.rollout.rollout(
            list(models), thread_data, state, control, initial_warmstart=warm, chunk_size=1
        )
        for i, r in enumerate(runs):
            r.store(k0, k1, states[i], sensors[i], off_q, off_v)
        v_end = states[:, -1, off_v : off_v + nv]
        v_before = (
            states[:, -2, off_v : off_v + nv] if k1 - k0 > 1 else state[:, off_v : off_v + nv]
        )
        warm = (v_end - v_before) / h  # the last step's qacc (semi-implicit Euler)
        state = states[:, -1].copy()
        if on_chunk is not None:
            V = np.stack([r.V[k0 : k1 + 1] for r in runs], axis=1)  # (K + 1, R, n)
            tau = np.stack([r.TAU[k0:k1] for r in runs], axis=1)
            on_chunk(k0, k1, tau, (V[:-1] + V[1:]) * halfG)
    records = []
    for i, (r, d) in enumerate(zip(runs, datas, strict=True)):
        mujoco.mj_setState(r.model, d, state[i], _FULL)
        records.append(r.finish(d, None))
    _check_warnings(thread_data, h)
    t = records[0].t
    fields = ("q", "qd", "qdd", "tau_m", "omega_m")
    joined = {f: np.concatenate([getattr(x, f) for x in records], axis=1) for f in fields}
    return ForwardRecord(t, **joined, P_ac=None)


def _check_chunk_steps(chunk_steps) -> None:
    if isinstance(chunk_steps, bool) or not isinstance(chunk_steps, int) or chunk_steps < 1:
        raise ParameterError(f"chunk_steps = {chunk_steps!r}: must be an integer >= 1")


def _check_warnings(datas: Sequence[mujoco.MjData], h: float) -> None:
    """Raise ModelError if MuJoCo warned in any of ``datas`` (as :meth:`_Run.finish`)."""
    warned = {
        mujoco.mjtWarning(i).name: d.warning[i].number
        for d in datas
        for i in range(len(d.warning))
        if d.warning[i].number
    }
    if warned:
        raise ModelError(
            f"MuJoCo warned during the forward run: {warned} (unstable at the step "
            f"{h:g} s? lower dt_s or servo.bandwidth_hz)"
        )

"""Split inverse dynamics through MuJoCo, Meike (4).

Along a sampled trajectory (q, q̇, q̈) the joint torque of Meike (4) splits into

* τ_I = D(q)q̈ + C(q, q̇)q̇ — inertial + Coriolis/centripetal (rotor inertia as
  armature included), and
* τ_g = g(q) + e(q) — gravity and the weight balancer, i.e. the inverse
  dynamics at (q, 0, 0). MuJoCo's passive force holds the balancer spring;
  ``mj_inverse`` subtracts it, so τ_g is what the motors must supply.

Friction (Meike (7), :mod:`.friction`) is added on the drive side by
:mod:`.loads`, which also holds the time-scaling identity (37).

The rigid-body terms are evaluated with ``mujoco.batch`` (velocity stage on
many states at once, contacts and constraints disabled): τ = M·q̈ + bias −
passive, which equals ``mj_inverse`` for an unconstrained model (tested to
1e-9 relative). Joint-limit forces are not part of Meike (4); trajectories are
checked to stay inside the joint ranges instead.
"""

from __future__ import annotations

import copy
import ctypes
import os
import weakref
from typing import NamedTuple

import mujoco
import mujoco.batch
import numpy as np

from energy_sim.exceptions import ModelError, ParameterError

_VEL = mujoco.mjtStage.mjSTAGE_VEL


class SplitTorques(NamedTuple):
    """Joint torques [N·m] along a trajectory, shapes (N, nv)."""

    tau_I: np.ndarray  # inertial + Coriolis/centripetal, Meike (4)
    tau_g: np.ndarray  # gravity + balancer, Meike (4)


class InverseDynamics:
    """Batched split inverse dynamics of one model (no velocity-dependent passives).

    Args:
      model: the compiled robot. It must have no joint/tendon damping (the
        β² identity needs velocity-independent passive forces).
      nthread: threads of ``mujoco.batch`` (0: all cores).
      chunk: states per batch call, bounding memory to about chunk·2 MjData rows.
    """

    def __init__(self, model: mujoco.MjModel, nthread: int = 0, chunk: int = 8192) -> None:
        if np.any(model.dof_damping != 0) or np.any(model.tendon_damping != 0):
            raise ModelError(
                "joint or tendon damping in the MJCF: viscous friction belongs to the "
                "drive-side friction model (Meike (7)); remove damping from the model"
            )
        if chunk < 1:
            raise ParameterError(f"chunk = {chunk!r}: must be >= 1")
        self.model = model
        self._m = _unconstrained_copy(model)
        self.nv = model.nv
        self.chunk = int(chunk)
        self.nthread = int(nthread)
        self._make_batch()
        self._rows = np.repeat(np.arange(self.nv), self._m.M_rownnz)
        self._cols = np.asarray(self._m.M_colind, dtype=int).copy()

    def _make_batch(self) -> None:
        """The batch and its bound fields, owned by this process.

        ``mujoco.batch`` runs on threads; a forked process (the background
        recording, :mod:`energy_sim.report.recording`, forked vector-env
        workers) inherits a batch but not its threads, and a call on it there,
        or freeing it (its destructor joins the threads), waits forever (seen
        with mujoco 4.1; a batch made in the child works). A forked process
        therefore evaluates an inherited batch's rows serially
        (:class:`_SerialBatch`, bit-identical: tested) and never frees it
        (:func:`_keep_inherited_batches`).
        """
        self._pid = os.getpid()
        self._batch = mujoco.batch.Batch(self._m, 2 * self.chunk, nthread=self.nthread)
        _LIVE.add(self._batch)
        # Register every output field before the first call (outputs are copied
        # out after each call only once bound).
        self._qpos = self._batch.bind("qpos")
        self._qvel = self._batch.bind("qvel")
        self._M = self._batch.bind("M")
        self._bias = self._batch.bind("qfrc_bias")
        self._passive = self._batch.bind("qfrc_passive")

    def _owned(self) -> None:
        """In a forked process, the batch's calls are made serially in this thread."""
        if self._pid != os.getpid():
            self._pid = os.getpid()  # the inherited batch is kept: _keep_inherited_batches
            self._batch = _SerialBatch(self._m, 2 * self.chunk)
            for name in ("qpos", "qvel", "M", "qfrc_bias", "qfrc_passive"):
                bound = self._batch.bind(name)
                bound[:] = getattr(self, _BOUND[name])
                setattr(self, _BOUND[name], bound)

    def split(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> SplitTorques:
        """τ_I and τ_g along a trajectory; inputs and outputs have shape (N, nv)."""
        self._owned()
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        n = q.shape[0]
        if q.shape != (n, self._m.nq) or qd.shape != (n, self.nv) or qdd.shape != (n, self.nv):
            raise ParameterError(
                f"q, qd, qdd shapes {q.shape}, {qd.shape}, {qdd.shape}: need (N, {self.nv})"
            )
        tau_I = np.empty((n, self.nv))
        tau_g = np.empty((n, self.nv))
        for s in range(0, n, self.chunk):
            e = min(s + self.chunk, n)
            self._evaluate(q[s:e], qd[s:e], qdd[s:e], tau_I[s:e], tau_g[s:e])
        return SplitTorques(tau_I, tau_g)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """τ_g = g(q) + e(q) (N, nv) [N·m] at poses ``q`` (N, nq): the split's τ_g alone."""
        self._owned()
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.ndim != 2 or q.shape[1] != self._m.nq:
            raise ParameterError(f"q shape {q.shape}: need (N, {self._m.nq})")
        tau_g = np.empty((len(q), self.nv))
        c = self.chunk
        for s in range(0, len(q), self.chunk):
            e = min(s + self.chunk, len(q))
            k = e - s
            self._qpos[c : c + k] = q[s:e]
            self._qvel[c : c + k] = 0.0
            self._batch.forward(np.arange(c, c + k), stage=_VEL)
            tau_g[s:e] = self._bias[c : c + k] - self._passive[c : c + k]
        return tau_g

    def _evaluate(self, q, qd, qdd, tau_I, tau_g) -> None:
        k = len(q)
        c = self.chunk
        self._qpos[:k] = q
        self._qvel[:k] = qd
        self._qpos[c : c + k] = q
        self._qvel[c : c + k] = 0.0
        ids = np.concatenate([np.arange(k), np.arange(c, c + k)])
        self._batch.forward(ids, stage=_VEL)
        M = self._M[:k]
        Mqdd = np.zeros((k, self.nv))
        for e, (r, col) in enumerate(zip(self._rows, self._cols, strict=True)):
            Mqdd[:, r] += M[:, e] * qdd[:, col]
            if r != col:  # lower triangle stored; M is symmetric
                Mqdd[:, col] += M[:, e] * qdd[:, r]
        # τ = M q̈ + bias(q, q̇) − passive(q): as mj_inverse without constraints.
        tau_g[:] = self._bias[c : c + k] - self._passive[c : c + k]
        tau_I[:] = Mqdd + self._bias[:k] - self._passive[:k] - tau_g


#: Every mujoco.batch.Batch this process made (shared by shallow copies of its owner).
_LIVE: weakref.WeakSet = weakref.WeakSet()


def _keep_inherited_batches() -> None:
    """In a forked child: never free an inherited batch.

    A batch's destructor joins its threads, which the child does not have, so
    freeing one there — its InverseDynamics going out of scope, or the
    interpreter's shutdown after ``sys.exit`` — would wait forever. Each gets
    one reference that is never released (the memory was the parent's anyway).
    """
    for batch in list(_LIVE):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(batch))
    _LIVE.clear()  # the child's own batches are added anew


os.register_at_fork(after_in_child=_keep_inherited_batches)

#: the attribute holding each bound field
_BOUND = {
    "qpos": "_qpos",
    "qvel": "_qvel",
    "M": "_M",
    "qfrc_bias": "_bias",
    "qfrc_passive": "_passive",
}


class _SerialBatch:
    """The part of ``mujoco.batch.Batch`` that :class:`InverseDynamics` uses, on one
    MjData in the calling thread: ``bind`` and ``forward(ids, stage=VEL)``."""

    def __init__(self, model: mujoco.MjModel, nsim: int) -> None:
        self._m, self._d, self._nsim = model, mujoco.MjData(model), int(nsim)
        self._fields: dict[str, np.ndarray] = {}

    def bind(self, name: str) -> np.ndarray:
        shape = np.shape(getattr(self._d, name))
        return self._fields.setdefault(name, np.zeros((self._nsim, *shape)))

    def forward(self, ids, stage=_VEL) -> None:
        if stage != _VEL:
            raise ParameterError(f"stage = {stage!r}: the serial batch computes the velocity stage")
        m, d, f = self._m, self._d, self._fields
        derived = [(name, a) for name, a in f.items() if name not in ("qpos", "qvel")]
        for i in np.asarray(ids):
            d.qpos[:] = f["qpos"][i]
            d.qvel[:] = f["qvel"][i]
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_fwdVelocity(m, d)
            for name, a in derived:
                a[i] = getattr(d, name)


def _unconstrained_copy(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy without contacts and constraints: the rigid-body terms of Meike (4) only."""
    m = copy.deepcopy(model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
        mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    )
    return m


def inverse_dynamics_loop(
    model: mujoco.MjModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> SplitTorques:
    """Reference implementation: a plain Python loop of ``mj_inverse`` (2 calls/sample)."""
    d = mujoco.MjData(model)
    n = len(q)
    tau = np.empty((n, model.nv))
    tau_g = np.empty((n, model.nv))
    for k in range(n):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(model, d)
        tau[k] = d.qfrc_inverse
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        mujoco.mj_inverse(model, d)
        tau_g[k] = d.qfrc_inverse
    return SplitTorques(tau - tau_g, tau_g)

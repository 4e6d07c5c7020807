"""The batched ``energy_sim/WeldingCell-v0``: N cells stepped as one Gymnasium ``VectorEnv``.

``gymnasium.make_vec("energy_sim/WeldingCell-v0", num_envs=N,
vectorization_mode="vector_entry_point", evaluation="table")`` returns a
:class:`WeldingCellVectorEnv`: the N cycles of a step are evaluated together —
the actions decoded as one (N, n) array, each robot's N periods looked up in its
period table in one call (:class:`~energy_sim.cell.table.CellTables`), the
rewards, observations and ``info`` computed as arrays. The numbers are those of
N single environments made with ``evaluation="table"`` and the same arguments,
stepped by Gymnasium's ``SyncVectorEnv``, bit for bit: observations, rewards,
terminations, truncations and every ``info`` entry with its mask (the reward
parts are multiples of 2⁻³⁶, so a batch's sums equal a single env's exactly,
:mod:`energy_sim.envs.spaces`).

With ``variability`` each environment draws its own cell timing (its own seeded
generator) and is evaluated from the scenario's tables corrected to that timing
(:class:`~energy_sim.cell.table.DrawnTables`), again bit for bit a single env's.

With ``evaluation="exact"`` (the default, as for the single env) or options a
period table cannot serve (``brake_delay="action"``, ``action="per_move"``,
``dynamics="forward"``) the vector env is Gymnasium's ``SyncVectorEnv`` over N
single environments: the same semantics, one exact evaluation per environment
and robot.

Autoreset is Gymnasium's default, ``AutoresetMode.NEXT_STEP``: the step after an
episode ends resets that environment (reward 0, not terminated or truncated,
its action ignored, ``info`` the reset's). Episodes are truncated after
``max_episode_steps`` (the registration's 600 cycles, passed in by
``make_vec``). ``info`` follows the vector convention: each key an array over
the environments with its mask ``_key``. Design notes: docs/envs.md.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import batch_space

from energy_sim.axis.closed_form import motor_peaks_of, move_energies
from energy_sim.axis.profiles import PtpProfile, cruise_speed
from energy_sim.cell.table import DrawnTables
from energy_sim.envs import AXIS_MAX_EPISODE_STEPS, CELL_MAX_EPISODE_STEPS
from energy_sim.envs.cartesian_axis import CartesianAxisEnv
from energy_sim.envs.spaces import ActionMap, exact_parts
from energy_sim.envs.welding_cell import _LEDGER_FIELDS, ROBOT_PARTS, WeldingCellEnv
from energy_sim.exceptions import ParameterError

#: The info keys a reset gives (a step gives them too).
RESET_KEYS = ("t_gc_s", "t_t_s", "nominal_cycle_time_s")


def make_vector_env(num_envs: int, *, max_episode_steps: int | None = None, **kwargs) -> VectorEnv:
    """The vector entry point of ``energy_sim/WeldingCell-v0``: a
    :class:`WeldingCellVectorEnv` with ``evaluation="table"``, else a ``SyncVectorEnv``
    over single environments (module docstring). ``max_episode_steps`` as
    ``gymnasium.make`` takes it: None the registration's, -1 no limit."""
    _check_count("num_envs", num_envs, 1)
    limit = episode_limit(max_episode_steps, CELL_MAX_EPISODE_STEPS)
    if kwargs.get("evaluation", "exact") == "table":
        return WeldingCellVectorEnv(num_envs, max_episode_steps=max_episode_steps, **kwargs)
    WeldingCellEnv(**kwargs).close()  # the options checked once, before N copies
    return _sync(WeldingCellEnv, num_envs, limit, kwargs)


def episode_limit(value, default: int) -> int | None:
    """``max_episode_steps`` as ``gymnasium.make`` reads it: None gives the
    registration's ``default``, -1 no limit (returned as None), else an integer >= 1."""
    if value is None:
        return default
    if not isinstance(value, bool) and isinstance(value, int | np.integer) and value == -1:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(
            f"max_episode_steps = {value!r}: must be an integer >= 1, -1 (no limit) or None "
            f"(the registration's {default})"
        )
    return int(value)


def _decode_batch(amap: ActionMap, actions, stepping: np.ndarray, N: int, lo=None):
    """:meth:`~energy_sim.envs.spaces.ActionMap.decode` of a batch (N, A): the same
    operations element by element, ``clipped`` (N,) per env; the actions of the envs
    that reset this step are unused and never rejected. ``lo``: the lower ends per env
    (N, A) where they differ (the cells' own β_min), else the map's."""
    shape = (N, *amap.shape)
    try:
        a = np.asarray(actions, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"actions: must be numbers, shape {shape}") from None
    if a.shape != shape:
        raise ParameterError(f"actions: shape {a.shape}, expected {shape}")
    bad = ~((a >= -1.0) & (a <= 1.0))
    clipped = bad.any(axis=1) & stepping
    if clipped.any():
        if amap.invalid == "raise":
            e, i = (int(v[0]) for v in np.nonzero(bad & stepping[:, None]))
            raise ParameterError(
                f"actions[{e}, {i}] ({amap.names[i]}) = {float(a[e, i])!r}: "
                "must be a number in [-1, 1]"
            )
    if bad.any():  # NaN to the upper bound, the rest clipped (unused rows: harmless)
        a = np.where(np.isnan(a), 1.0, np.clip(a, -1.0, 1.0))
    lo = amap.lo if lo is None else lo
    u = (a + 1.0) * 0.5
    x = lo * (1.0 - u) + amap.hi * u
    return np.minimum(np.maximum(x, lo), amap.hi), clipped


def _seeds(seed, N: int) -> list[int | None]:
    """Each env's seed, as Gymnasium's vector envs give them: None (random), an int s
    (env i: s + i) or a list of one int or None per env."""

    def is_int(x) -> bool:
        return not isinstance(x, bool) and isinstance(x, int | np.integer)

    if seed is None or is_int(seed):
        return [None if seed is None else int(seed) + i for i in range(N)]
    if not isinstance(seed, list | tuple):
        raise ParameterError(
            f"seed = {seed!r}: must be None, an integer or a list of {N} integers or None"
        )
    if len(seed) != N:
        raise ParameterError(f"seed: {len(seed)} seeds, need one per env ({N})")
    for i, x in enumerate(seed):
        if x is not None and not is_int(x):
            raise ParameterError(f"seed[{i}] = {x!r}: must be an integer or None")
    return [None if x is None else int(x) for x in seed]


def _reset_mask(options: dict | None, N: int, env_name: str) -> np.ndarray:
    """The envs a reset resets: all, or ``options["reset_mask"]`` (Gymnasium's option)."""
    mask = np.ones(N, dtype=bool)
    if options is None:
        return mask
    if not isinstance(options, dict):
        raise ParameterError(f"options = {options!r}: must be a dict or None")
    options = dict(options)
    if "reset_mask" in options:
        mask = options.pop("reset_mask")
        got = (
            f"a {type(mask).__name__}"
            if not isinstance(mask, np.ndarray)
            else f"dtype {mask.dtype}, shape {mask.shape}"
        )
        if (
            not isinstance(mask, np.ndarray)
            or mask.dtype != np.bool_
            or mask.shape != (N,)
            or not mask.any()
        ):
            raise ParameterError(
                f"options['reset_mask']: must be a numpy bool array of shape ({N},) with at "
                f"least one True; got {got}"
                + (" with no True" if isinstance(mask, np.ndarray) and mask.shape == (N,) else "")
            )
    if options:
        raise ParameterError(
            f"options = {options!r}: {env_name} takes no reset options (only 'reset_mask')"
        )
    return mask


def _sync(env_cls, num_envs: int, max_episode_steps: int | None, kwargs) -> SyncVectorEnv:
    """Gymnasium's SyncVectorEnv over ``num_envs`` single envs (each in a TimeLimit)."""

    def single() -> gym.Env:
        env = env_cls(**kwargs)
        if max_episode_steps is not None:
            env = gym.wrappers.TimeLimit(env, max_episode_steps)
        return env

    return SyncVectorEnv([single] * num_envs, autoreset_mode=AutoresetMode.NEXT_STEP)


def _masked(values: dict[str, np.ndarray], stepping: np.ndarray) -> dict[str, Any]:
    """``values`` (each (N, ...)) as Gymnasium's vector info holds a key the stepping envs
    have: the others' rows zero (their dtype kept), and the mask ``_key`` per key."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        rows = stepping.reshape(-1, *(1,) * (value.ndim - 1))
        out[key] = np.where(rows, value, 0).astype(value.dtype, copy=False)
        out[f"_{key}"] = stepping.copy()
    return out


def _check_count(name: str, value, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
        raise ParameterError(f"{name} = {value!r}: must be an integer >= {least}")
    return int(value)


class _Episodes(VectorEnv):
    """What the batched envs share: N episodes with NEXT_STEP autoreset and a step limit."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def _batch(self, env: gym.Env, num_envs, max_episode_steps, default: int) -> None:
        """Spaces from the single ``env``, the episode counters of ``num_envs`` envs
        (``max_episode_steps``: None the registration's ``default``, -1 no limit)."""
        self.num_envs = N = _check_count("num_envs", num_envs, 1)
        self.max_episode_steps = episode_limit(max_episode_steps, default)
        self.env = env
        self.autoreset_mode = AutoresetMode.NEXT_STEP
        self.render_mode = None
        self.single_action_space = env.action_space
        self.single_observation_space = env.observation_space
        self.action_space = batch_space(env.action_space, N)
        self.observation_space = batch_space(env.observation_space, N)
        self._elapsed = np.zeros(N, dtype=np.int64)
        self._autoreset = np.zeros(N, dtype=bool)
        self._started = np.zeros(N, dtype=bool)  # reset at least once
        # each env's own generator, seeded as Gymnasium's vector envs seed their copies
        self._gens: list[np.random.Generator | None] = [None] * N

    def _reset_envs(self, seed, options, env_name: str) -> np.ndarray:
        """What a reset does first: ``np_random`` seeded, the envs to reset (all, or
        ``options["reset_mask"]``) and their generators (``seed`` s: env i gets s + i;
        None keeps an env's generator). Returns the mask."""
        N = self.num_envs
        seeds = _seeds(seed, N)
        super().reset(seed=seeds[0])
        mask = _reset_mask(options, N, env_name)
        for i in np.flatnonzero(mask).tolist():
            if seeds[i] is not None or self._gens[i] is None:
                self._gens[i] = gym.utils.seeding.np_random(seeds[i])[0]
        return mask

    def _generator(self, e: int) -> np.random.Generator:
        """Env e's generator (never seeded: Gymnasium's own unseeded one)."""
        gen = self._gens[e]
        if gen is None:
            gen = self._gens[e] = gym.utils.seeding.np_random(None)[0]
        return gen

    def _begin(self, mask: np.ndarray) -> None:
        """A reset of the masked envs: their episodes start."""
        self._started |= mask
        self._elapsed[mask] = 0
        self._autoreset[mask] = False

    def _check_started(self) -> None:
        if not self._started.all():
            never = np.flatnonzero(~self._started).tolist()
            raise gym.error.ResetNeeded(f"call reset() first (envs {never[:8]} never reset)")

    def _episodes(self, resetting, reward, violation) -> tuple[np.ndarray, np.ndarray]:
        """(terminated, truncated) of a step; the envs that reset in it get reward 0 and
        end nothing (``reward`` is changed in place), the others count a step."""
        terminated = violation & self.env.terminate_on_violation
        self._elapsed[~resetting] += 1
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = self._elapsed >= self.max_episode_steps
        reward[resetting] = 0.0
        terminated[resetting] = False
        truncated[resetting] = False
        self._autoreset = terminated | truncated
        return terminated, truncated

    def close_extras(self, **kwargs) -> None:
        self.env.close()


class WeldingCellVectorEnv(_Episodes):
    """N welding cells, one production cycle each per step, evaluated as arrays.

    Takes :class:`~energy_sim.envs.welding_cell.WeldingCellEnv`'s arguments
    (``evaluation`` must be ``"table"``) plus ``num_envs`` and
    ``max_episode_steps`` (as ``gymnasium.make`` reads it: None the registration's
    600, -1 never truncated). Spaces: ``single_action_space``
    and ``single_observation_space`` are the single env's, ``action_space``
    (N, A) and ``observation_space`` (N, n, 7) their batches.
    ``reset(options={"reset_mask": mask})`` resets the masked environments only.

    With ``variability`` each environment draws its cell timing from its own
    generator, seeded as Gymnasium's vector envs seed their copies
    (``reset(seed=s)``: environment i gets s + i), at its resets (and after each
    cycle with ``resample="cycle"``); its cycles are evaluated from the scenario's
    tables corrected to its timing (:class:`~energy_sim.cell.table.DrawnTables`),
    the numbers of a single env's with the same seed bit for bit. A draw re-times
    the cell (~50 ms on the bundled cell, most of it the drawn timing's reference
    cycle, as for the exact env; ~10 ms of it the tables' corrections). Without
    variability the cells draw nothing: ``reset(seed=...)`` seeds ``np_random`` and
    changes no number.
    """

    def __init__(self, num_envs: int, *, max_episode_steps: int | None = None, **kwargs) -> None:
        kwargs.setdefault("evaluation", "table")
        if kwargs["evaluation"] != "table":
            raise ParameterError(
                f"evaluation = {kwargs['evaluation']!r}: WeldingCellVectorEnv evaluates "
                "period tables ('table'); make_vector_env gives a SyncVectorEnv for 'exact'"
            )
        env = WeldingCellEnv(**kwargs)  # the template: spaces, maps, tables
        env.reset()
        self._batch(env, num_envs, max_episode_steps, CELL_MAX_EPISODE_STEPS)
        self.n_robots = n = env.n_robots
        N = self.num_envs
        self.variability = env.variability
        self._map = env._actions  # its hi, names and invalid-action rule (lo: per env)
        self._T_b = np.full((N, n), float(env.brake_delay))
        self._beta_floor = env._scale_lo - 1e-12
        self._penalty_rate = env.late_penalty_kJ_per_s
        self._high = env._obs_high
        # each env's cell timing: the template's, until an env draws its own
        self._lo = np.tile(self._map.lo, (N, 1))
        self._supply_ok = np.tile(env._supply_ok, (N, 1))
        self._timing_obs = np.tile(env._timing_obs, (N, 1, 1))  # (N, n, 6)
        tm = env.cell.timing
        self._t_gc = np.full(N, tm.t_gc_s)
        self._t_t = np.full(N, tm.t_t_s)
        self._nominal = np.full(N, tm.t_gc_s + tm.t_t_s)
        if self.variability.enabled:
            self._tables = DrawnTables(env.base_tables(), N)
        else:
            self._tables = env._tables
        self._last_kJ = np.zeros((N, n))

    # --- Gymnasium API ----------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        mask = self._reset_envs(seed, options, "WeldingCell-v0")
        self._draw(mask)
        self._last_kJ[mask] = 0.0
        self._begin(mask)
        info = self._reset_info(mask)
        return self._observe(), info

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        self._check_started()
        N, n = self.num_envs, self.n_robots
        resetting = self._autoreset.copy()  # NEXT_STEP: these reset now, their actions unused
        stepping = ~resetting
        x, clipped = _decode_batch(self._map, actions, stepping, N, self._lo)
        beta = x[:, :n]
        c = self._tables.evaluate(beta)
        values = c.values
        parts = exact_parts(values[:, :, : len(ROBOT_PARTS)] / -1000.0)  # (N, n, 4) kJ
        penalty = np.zeros(N)
        if self._penalty_rate != 0.0:
            late_ones = c.excess_s != 0.0
            penalty = np.where(late_ones, exact_parts(-self._penalty_rate * c.excess_s) + 0.0, 0.0)
        energy = -parts.sum(axis=2)  # (N, n) exact (multiples of 2^-36)
        reward = parts.sum(axis=(1, 2)) + penalty
        violation = c.late.any(axis=1)
        terminated, truncated = self._episodes(resetting, reward, violation)
        self._last_kJ = np.where(stepping[:, None], energy, 0.0)  # reset: 0
        info = self._step_info(stepping, x, clipped, parts, penalty, energy, values, c, violation)
        # the next cycle's timing: the stepping envs' (resample="cycle"), the resetting ones'
        if self.variability.resample == "cycle":
            self._draw(stepping)
        self._draw(resetting)
        self._begin(resetting)
        if resetting.any():
            info.update(_overlay(info, self._reset_info(resetting)))
        return self._observe(), reward, terminated, truncated, info

    # --- internals --------------------------------------------------------------------

    def _draw(self, mask: np.ndarray) -> None:
        """The masked envs' next cell timings, each from its own generator (with
        variability; else nothing to draw)."""
        if not self.variability.enabled:
            return
        env, n = self.env, self.n_robots
        for e in np.flatnonzero(mask).tolist():
            cell = self.variability.draw_cell(env.base_cell, self._generator(e))
            draw = env.draw_state(cell)
            self._tables.set(e, draw.tables)
            if not env.allow_late:
                self._lo[e, :n] = draw.beta_lo
            self._supply_ok[e] = draw.supply_ok
            self._timing_obs[e] = draw.timing_obs
            tm = cell.timing
            self._t_gc[e], self._t_t[e] = tm.t_gc_s, tm.t_t_s
            self._nominal[e] = tm.t_gc_s + tm.t_t_s

    def _observe(self) -> np.ndarray:
        N, n = self.num_envs, self.n_robots
        obs = np.empty((N, n, self._timing_obs.shape[2] + 1))
        obs[:, :, :-1] = self._timing_obs
        obs[:, :, -1] = self._last_kJ
        obs = obs.astype(np.float32)
        return np.minimum(obs, self._high, out=obs)

    def _reset_info(self, mask: np.ndarray) -> dict[str, Any]:
        values = (self._t_gc, self._t_t, self._nominal)
        return _masked(dict(zip(RESET_KEYS, values, strict=True)), mask)

    def _step_info(
        self, stepping, x, clipped, parts, penalty, energy, values, c, violation
    ) -> dict:
        """The step's ``info`` as Gymnasium's vector envs build it: every key of a single
        env's step info, an array over the envs, masked to the stepping ones (the
        resetting envs' reset keys are laid over it after their draw)."""
        if not stepping.any():  # every env resets: the reset's keys only
            return {}
        n = self.n_robots
        rows = {
            "t_gc_s": self._t_gc,
            "t_t_s": self._t_t,
            "nominal_cycle_time_s": self._nominal,
            "beta": x[:, :n],
            "T_b_s": self._T_b,
            "action_clipped": clipped,
            "energy_kJ": energy,
            "cell_energy_kJ": energy.sum(axis=1),
            "period_s": c.period_s,
            "late": c.late,
            "brake_cycles": c.brake_cycles,
            "cycle_time_s": c.cycle_time_s,
            "cycle_time_excess_s": c.excess_s,
            "cycle_time_violation": violation,
            "feasible": self.env._reference_ok & self._supply_ok & (x[:, :n] >= self._beta_floor),
        }
        info = _masked(rows, stepping)
        parts_kJ = {name: parts[:, :, j] for j, name in enumerate(ROBOT_PARTS)}
        info["reward_parts_kJ"] = _masked({**parts_kJ, "late_penalty": penalty}, stepping)
        P = len(ROBOT_PARTS)
        ledger = {name: values[:, :, P + j] for j, name in enumerate(_LEDGER_FIELDS)}
        info["ledger_J"] = _masked(ledger, stepping)
        info["_reward_parts_kJ"], info["_ledger_J"] = stepping.copy(), stepping.copy()
        return info


def _overlay(info: dict[str, Any], reset: dict[str, Any]) -> dict[str, Any]:
    """The reset keys of the resetting envs laid over a step's ``info`` (Gymnasium's
    vector info: a key both have holds each env's own value, its mask the union)."""
    out = {}
    for key in RESET_KEYS:
        mask = reset[f"_{key}"]
        if key in info:
            out[key] = np.where(mask, reset[key], info[key])
            out[f"_{key}"] = info[f"_{key}"] | mask
        else:
            out[key], out[f"_{key}"] = reset[key], mask.copy()
    return out


# --- the Cartesian axis --------------------------------------------------------------


def make_axis_vector_env(
    num_envs: int, *, max_episode_steps: int | None = None, **kwargs
) -> VectorEnv:
    """The vector entry point of ``energy_sim/CartesianAxis-v0``: a
    :class:`CartesianAxisVectorEnv` with the closed-form energy, else (the MuJoCo
    simulation per move) a ``SyncVectorEnv`` over single environments."""
    _check_count("num_envs", num_envs, 1)
    limit = episode_limit(max_episode_steps, AXIS_MAX_EPISODE_STEPS)
    probe = CartesianAxisEnv(**kwargs)  # the options checked once
    if probe.energy_model == "closed_form":
        return CartesianAxisVectorEnv(num_envs, max_episode_steps=max_episode_steps, **kwargs)
    return _sync(CartesianAxisEnv, num_envs, limit, kwargs)


class CartesianAxisVectorEnv(_Episodes):
    """N Carabin axes, one round trip each per step, the closed form (7)/(8) over arrays.

    Takes :class:`~energy_sim.envs.cartesian_axis.CartesianAxisEnv`'s arguments
    (with ``energy_model="closed_form"``) plus ``num_envs`` and
    ``max_episode_steps``. Each environment draws its path lengths from its own
    generator, seeded as Gymnasium's vector envs seed their copies
    (``reset(seed=s)``: environment i gets s + i), so the numbers equal N single
    environments' in a ``SyncVectorEnv`` bit for bit (NEXT_STEP autoreset).
    """

    def __init__(self, num_envs: int, *, max_episode_steps: int | None = None, **kwargs) -> None:
        env = CartesianAxisEnv(**kwargs)
        if env.energy_model != "closed_form":
            raise ParameterError(
                f"energy_model = {env.energy_model!r}: CartesianAxisVectorEnv evaluates the "
                "closed form; make_axis_vector_env gives a SyncVectorEnv for the simulation"
            )
        self._batch(env, num_envs, max_episode_steps, AXIS_MAX_EPISODE_STEPS)
        self._map = env._actions
        N = self.num_envs
        self._L = np.full(N, math.nan)
        self._last_J = np.zeros(N)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        mask = self._reset_envs(seed, options, "CartesianAxis-v0")
        self._restart(mask)
        return self._observe(), {"L_m": np.where(mask, self._L, 0.0), "_L_m": mask.copy()}

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        self._check_started()
        env, N = self.env, self.num_envs
        resetting = self._autoreset.copy()
        stepping = ~resetting
        x, clipped = _decode_batch(self._map, actions, stepping, N)
        T, r, L = x[:, 0], x[:, 1], self._L
        lo, hi = PtpProfile.LIMITS["L_m"].low, PtpProfile.LIMITS["L_m"].high
        bad = stepping & ~((L >= lo) & (L <= hi))
        if bad.any():  # the single env's profile check, with its message
            i = int(np.flatnonzero(bad)[0])
            PtpProfile(
                env.profile, float(L[i]), float(T[i]), float(r[i] * T[i]), float(r[i] * T[i])
            )
        p, kind = env.params, env.profile
        t1 = r * T
        out_J = move_energies(kind, p, 1, L, T, t1, t1)
        back_J = move_energies(kind, p, -1, L, T, t1, t1)
        trip = 2.0 * T
        bound = env.max_round_trip_s
        excess = np.zeros(N)
        if bound is not None:
            excess = np.where(trip > bound * (1 + 1e-12), trip - bound, 0.0)
        parts = exact_parts(np.stack([-out_J, -back_J, -env.late_penalty_J_per_s * excess], 1))
        parts = parts + 0.0
        reward = parts.sum(axis=1)
        v0 = cruise_speed(L, T, t1, t1)
        w_out, tau_out = motor_peaks_of(kind, p, 1, v0, t1, t1)
        w_back, tau_back = motor_peaks_of(kind, p, -1, v0, t1, t1)
        rpm = np.maximum(w_out, w_back) * 60.0 / (2.0 * math.pi)
        tau = np.maximum(tau_out, tau_back)
        energy = -(parts[:, 0] + parts[:, 1])
        violation = excess > 0.0
        terminated, truncated = self._episodes(resetting, reward, violation)
        self._last_J = np.where(stepping, energy, 0.0)
        L_used = L.copy()
        self._draw(stepping)  # the next round trip's length
        self._restart(resetting)
        info: dict[str, Any] = {
            "L_m": np.where(stepping, L_used, self._L),
            "_L_m": np.ones(N, bool),
        }
        if stepping.any():
            rows = {
                "T_s": T,
                "t1_over_T": r,
                "action_clipped": clipped,
                "energy_J": energy,
                "round_trip_time_s": trip,
                "cycle_time_excess_s": excess,
                "cycle_time_violation": violation,
                "peak_motor_speed_rpm": rpm,
                "peak_motor_torque_Nm": tau,
                "within_motor_limits": (rpm <= p.max_motor_speed_rpm)
                & (tau <= p.max_motor_torque_Nm),
            }
            info.update(_masked(rows, stepping))
            names = ("out", "back", "late_penalty")
            info["reward_parts_J"] = _masked(
                {name: parts[:, j] for j, name in enumerate(names)}, stepping
            )
            info["_reward_parts_J"] = stepping.copy()
        return self._observe(), reward, terminated, truncated, info

    def _restart(self, mask: np.ndarray) -> None:
        """A reset of the masked envs: a new path length, no last energy, no steps."""
        self._draw(mask)
        self._last_J[mask] = 0.0
        self._begin(mask)

    def _draw(self, mask: np.ndarray) -> None:
        """The masked envs' next path lengths, each from its own generator."""
        rng = self.env.path_length_range_m
        if rng is None:
            self._L[mask] = float(self.env.setup.L_m)
            return
        for i in np.flatnonzero(mask).tolist():
            self._L[i] = float(self._generator(i).uniform(*rng))

    def _observe(self) -> np.ndarray:
        N = self.num_envs
        obs = np.empty((N, 3), dtype=np.float32)
        obs[:, 0] = self._L
        obs[:, 1] = self.env._bound_obs
        obs[:, 2] = self._last_J
        return np.minimum(np.maximum(obs, 0.0), self.env._obs_high)

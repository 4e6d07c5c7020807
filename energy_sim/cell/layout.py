"""The four-robot welding cell composed in code with ``dm_control.mjcf``.

One robot file (``mjcf/kr210/kr210.xml``) is attached once per
:class:`RobotPlacement` under the prefix ``<name>/`` (joints ``r1/A1`` …) at
the base pose of the scenario, each with its own payload and balancer, into
``mjcf/cell/cell.xml`` (floor, lights, car-body placeholder, skid). The
robots' own ``home`` keys are replaced by one cell key ``home`` with every
robot at KUKA HOME.

:func:`min_robot_distance` measures the clearance between the robots' link
geoms with MuJoCo distance queries (``mj_geomDistance``) over sets of poses;
:func:`representative_poses` gives generic poses of each robot's working
sector; a welding-cell scenario checks every pair of its robots' program poses
(``clearance_m``, :func:`energy_sim.scenario.build.check_cell_clearance`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import mujoco
import numpy as np

from energy_sim.checks import SCHEMA_CONFIG, Limit, check_limits
from energy_sim.exceptions import ModelError, ParameterError
from energy_sim.paths import mjcf_path
from energy_sim.robot.kr210 import (
    KR210_BALANCER,
    KR210_HOME_RAD,
    KR210_RANGE_DEG,
    PAYLOAD_VALIDATION,
    BalancerParams,
    PayloadParams,
    axis_indices,
    compile_mjcf,
    import_mjcf,
    load_kr210,
)

if TYPE_CHECKING:
    from dm_control import mjcf

#: Minimum distance the robots' link and tool geoms must keep from each other [m]
#: at every pose of the cell programs (estimate: a margin for the coarse
#: primitive geometry and for path deviation between the checked poses).
CELL_CLEARANCE_M = 0.30

#: Arm poses [deg] of the cell until the programs exist; A1 is replaced by
#: samples of each robot's working sector. Estimates, checked in
#: tests/test_cell_layout.py (KUKA HOME; a weld on the side sill, tool tilted
#: down; a weld on the roof edge from above).
CELL_ARM_POSES_DEG = {
    "home": (0.0, -90.0, 90.0, 0.0, 0.0, 0.0),
    "weld_side": (0.0, -60.0, 120.0, 0.0, -60.0, 0.0),
    "weld_roof": (0.0, -70.0, 50.0, 0.0, 70.0, 0.0),
}

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class RobotPlacement:
    """One robot of the cell: name (joint prefix), base pose, tool and balancer.

    ``payload=None``: bare flange; ``balancer=None``: no weight balancing.

    The base frame is turned by ``yaw_deg`` about the world z axis; at yaw 0
    the robot faces +x. ``a1_sector_deg`` is the A1 working sector (joint
    values), used for the clearance check.
    """

    __pydantic_config__ = SCHEMA_CONFIG

    LIMITS: ClassVar[dict[str, Limit]] = {
        "pos_m": Limit(-1e3, 1e3, "m"),
        "yaw_deg": Limit(-3600.0, 3600.0, "deg"),
    }

    name: str
    pos_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    payload: PayloadParams | None = PAYLOAD_VALIDATION
    balancer: BalancerParams | None = KR210_BALANCER
    a1_sector_deg: tuple[float, float] = (-45.0, 45.0)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ParameterError(
                f"name = {self.name!r}: must start with a letter and contain only letters, "
                "digits and '_' (it becomes the prefix '<name>/')"
            )
        check_limits(self)
        try:
            pos = tuple(float(v) for v in self.pos_m)
        except (TypeError, ValueError):
            pos = ()
        if len(pos) != 3 or not all(math.isfinite(v) for v in pos):
            raise ParameterError(f"pos_m = {self.pos_m!r}: must be 3 finite numbers [m]")
        object.__setattr__(self, "pos_m", pos)
        if not math.isfinite(self.yaw_deg):
            raise ParameterError(f"yaw_deg = {self.yaw_deg!r} deg: must be finite")
        lo, hi = KR210_RANGE_DEG[0]
        sector = tuple(float(v) for v in self.a1_sector_deg)
        if len(sector) != 2 or not lo <= sector[0] <= sector[1] <= hi:
            raise ParameterError(
                f"a1_sector_deg = {self.a1_sector_deg!r} deg: must be (low, high) with "
                f"{lo:g} <= low <= high <= {hi:g}"
            )
        object.__setattr__(self, "a1_sector_deg", sector)

    @property
    def prefix(self) -> str:
        """Name prefix of this robot's elements in the cell, e.g. ``"r1/"``."""
        return f"{self.name}/"

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)

    @property
    def a1_sector_rad(self) -> tuple[float, float]:
        return (math.radians(self.a1_sector_deg[0]), math.radians(self.a1_sector_deg[1]))


#: Default cell (estimate, no public layout): two robots on each side of the
#: car, bases 2.8 m from the car's centre line (1.9 m from its sides) and 4.4 m
#: apart along it, all facing the car; every robot carries Meike's 154 kg
#: validation load (a spot-welding gun). The scenario replaces these.
DEFAULT_CELL = (
    RobotPlacement("r1", pos_m=(-2.2, 2.8, 0.0), yaw_deg=-90.0),
    RobotPlacement("r2", pos_m=(2.2, 2.8, 0.0), yaw_deg=-90.0),
    RobotPlacement("r3", pos_m=(-2.2, -2.8, 0.0), yaw_deg=90.0),
    RobotPlacement("r4", pos_m=(2.2, -2.8, 0.0), yaw_deg=90.0),
)


def compose_cell(
    placements: Sequence[RobotPlacement] = DEFAULT_CELL, *, with_static_parts: bool = True
) -> mjcf.RootElement:
    """The cell as a dm_control element: ``cell.xml`` plus one KR 210 per placement.

    ``with_static_parts=False`` leaves out the car body and the skid (floor
    and lights stay).
    """
    mjcf = import_mjcf()
    if not placements:
        raise ParameterError("placements = (): the cell needs at least one robot")
    names = [p.name for p in placements]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ParameterError(f"placements: robot names must be unique, repeated: {dupes}")
    cell = mjcf.from_path(str(mjcf_path("cell", "cell.xml")))
    if not with_static_parts:
        for body in ("car_body", "skid"):
            cell.find("body", body).remove()
    for p in placements:
        robot = load_kr210(p.payload, p.balancer, name=p.name)
        # dm_control keeps an attached model's keys as separate keys that set
        # the first qpos entries of the whole cell; one cell key replaces them.
        for key in robot.keyframe.get_children("key"):
            key.remove()
        half = 0.5 * p.yaw_rad
        quat = (math.cos(half), 0.0, 0.0, math.sin(half))
        mount = cell.worldbody.add("site", name=f"{p.name}_mount", pos=p.pos_m, quat=quat, group=4)
        mount.attach(robot)
    # attached robots come after the static parts (no joints) in tree order
    cell.keyframe.add("key", name="home", qpos=np.tile(KR210_HOME_RAD, len(placements)))
    return cell


def build_cell_model(
    placements: Sequence[RobotPlacement] = DEFAULT_CELL, *, with_static_parts: bool = True
) -> mujoco.MjModel:
    """Compiled cell (:func:`compose_cell`); checks that key ``home`` puts every robot home."""
    model = compile_mjcf(compose_cell(placements, with_static_parts=with_static_parts))
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    for p in placements:
        idx = axis_indices(model, p.prefix)
        if not np.allclose(model.key_qpos[key, idx.qpos], KR210_HOME_RAD, rtol=0, atol=1e-12):
            raise ModelError(f"cell key 'home' does not put robot {p.name!r} at HOME")
    return model


def representative_poses(placement: RobotPlacement, n_a1: int = 9) -> np.ndarray:
    """Poses (N, 6) [rad] of one robot for the clearance check until programs exist.

    Every arm pose of :data:`CELL_ARM_POSES_DEG` with A1 at ``n_a1`` samples
    of the robot's working sector, plus HOME itself. Program poses must be
    added here (or passed to :func:`min_robot_distance`) once they exist.
    """
    if n_a1 < 1:
        raise ParameterError(f"n_a1 = {n_a1!r}: must be >= 1")
    a1 = np.linspace(*placement.a1_sector_rad, n_a1)
    poses = [np.asarray(KR210_HOME_RAD)]
    for arm in CELL_ARM_POSES_DEG.values():
        base = np.radians(arm)
        for angle in a1:
            q = base.copy()
            q[0] = angle
            poses.append(q)
    return np.array(poses)


class Clearance(NamedTuple):
    """Closest approach of two robots over the checked poses."""

    distance_m: float  # smallest geom-geom distance (negative: penetration)
    robot_a: str
    robot_b: str
    pose_a: np.ndarray  # (6,) [rad]
    pose_b: np.ndarray  # (6,) [rad]
    geom_a: str
    geom_b: str


def min_robot_distance(
    model: mujoco.MjModel, poses: Mapping[str, np.ndarray], distmax_m: float = 1.0
) -> Clearance:
    """Smallest distance between the colliding geoms of different robots.

    ``poses`` maps robot name → poses (N, 6) [rad]; every pose of one robot is
    combined with every pose of each other robot (the robots move
    independently). Pairs farther than ``distmax_m`` are reported as
    ``distmax_m``. Bounding spheres prune the pairs, ``mj_geomDistance`` gives
    the exact distance of the rest.
    """
    if len(poses) < 2:
        raise ParameterError(f"poses: need at least two robots, got {list(poses)}")
    data = mujoco.MjData(model)
    frames = {name: _geom_frames(model, data, name, np.atleast_2d(q)) for name, q in poses.items()}
    best = Clearance(float(distmax_m), "", "", np.zeros(6), np.zeros(6), "", "")
    fromto = np.zeros(6)
    for a, b in combinations(poses, 2):
        ga, pa, ma = frames[a]
        gb, pb, mb = frames[b]
        # lower bound of each geom pair distance, shape (Na, Nb, ga, gb)
        centre = np.linalg.norm(pa[:, None, :, None, :] - pb[None, :, None, :, :], axis=-1)
        bound = centre - model.geom_rbound[ga][:, None] - model.geom_rbound[gb][None, :]
        for i, j, k, l in np.argwhere(bound < min(best.distance_m, distmax_m)):
            data.geom_xpos[ga[k]], data.geom_xmat[ga[k]] = pa[i, k], ma[i, k]
            data.geom_xpos[gb[l]], data.geom_xmat[gb[l]] = pb[j, l], mb[j, l]
            dist = mujoco.mj_geomDistance(model, data, ga[k], gb[l], distmax_m, fromto)
            if dist < best.distance_m:
                best = Clearance(
                    float(dist),
                    a,
                    b,
                    np.atleast_2d(poses[a])[i].copy(),
                    np.atleast_2d(poses[b])[j].copy(),
                    model.geom(ga[k]).name,
                    model.geom(gb[l]).name,
                )
    return best


def _geom_frames(
    model: mujoco.MjModel, data: mujoco.MjData, name: str, poses: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Colliding geoms of robot ``name`` and their world frames for each pose."""
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{name}/")
    if root < 0:
        raise ModelError(f"model has no robot {name!r} (no attachment body '{name}/')")
    collide = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    geoms = np.flatnonzero((model.body_rootid[model.geom_bodyid] == root) & collide)
    idx = axis_indices(model, f"{name}/")
    pos = np.empty((len(poses), len(geoms), 3))
    mat = np.empty((len(poses), len(geoms), 9))
    for i, q in enumerate(poses):
        data.qpos[idx.qpos] = q
        mujoco.mj_kinematics(model, data)
        pos[i] = data.geom_xpos[geoms]
        mat[i] = data.geom_xmat[geoms]
    return geoms, pos, mat

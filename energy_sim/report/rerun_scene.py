"""MuJoCo models as rerun 3D entities: static geometry per body, body poses over time.

Every body with a drawable geom becomes an entity ``<base>/<body name>``
(names with ``/`` nest) whose transform is the body's pose; below it, one
static entity per shape kind holds the body's geoms as rerun primitives, each
instance posed in the body frame and labelled with the geom's name:
``<body>/boxes`` (``Boxes3D``), ``<body>/capsules`` (``Capsules3D``),
``<body>/cylinders`` (``Cylinders3D``), ``<body>/ellipsoids`` (spheres and
ellipsoids, ``Ellipsoids3D``), ``<body>/mesh_<geom>`` (``Mesh3D``, the
compiled vertices and faces). Planes (floors; the 3D view draws a grid),
height fields and SDFs are left out, as are geoms in groups ≥ 3 (MuJoCo's
viewer hides them too). Colours are the material's, else the geom's rgba.

Body poses come from forward kinematics (``mujoco.mj_kinematics``) of the
simulated trajectory, decimated to ``rate_hz`` by picking samples (never
interpolating): a frame is the first sample at or after each 1/rate_hz
instant, plus the last sample. Bodies welded to the world are logged once,
statically. Poses are relative to the model's world frame; a
:func:`log_mount` transform on ``<base>`` places it in a larger scene (a
robot of the welding cell at its base pose).

rerun is imported only by the functions that log.
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np

from energy_sim.exceptions import ParameterError
from energy_sim.report.rerun_series import time_column

if TYPE_CHECKING:
    import rerun as rr

#: Geom groups drawn (MuJoCo's viewer shows groups 0-2 by default).
VISIBLE_GROUPS = (0, 1, 2)
#: Default rate of the body poses [Hz]: smooth playback, a small fraction of the 1 kHz samples.
POSE_RATE_HZ = 30.0

# geom types as plain ints (mujoco's enums do not compare equal to numpy integers)
_BOX, _CAPSULE, _CYLINDER, _SPHERE, _ELLIPSOID, _MESH = (
    int(mujoco.mjtGeom.mjGEOM_BOX),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER),
    int(mujoco.mjtGeom.mjGEOM_SPHERE),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID),
    int(mujoco.mjtGeom.mjGEOM_MESH),
)
_KIND_NAMES = {
    _BOX: "boxes",
    _CAPSULE: "capsules",
    _CYLINDER: "cylinders",
    _SPHERE: "ellipsoids",
    _ELLIPSOID: "ellipsoids",
    _MESH: "mesh",
}
_DRAWN = tuple(_KIND_NAMES)
_UNSAFE = re.compile(r"[^A-Za-z0-9_/.\-]")


class Body(NamedTuple):
    """A drawable body: MuJoCo id, entity path below the scene base, whether it moves."""

    id: int
    path: str
    moving: bool  #: False for bodies welded to the world (one static pose)


def drawable_bodies(model: mujoco.MjModel, prefix: str = "") -> list[Body]:
    """Bodies whose name starts with ``prefix`` and that carry a drawable geom, in id order.

    The entity path is the body name without ``prefix`` (``R1/link_2`` →
    ``link_2``); an unnamed body is ``body_<id>``, the world body ``world``.
    """
    out = []
    for b in range(model.nbody):
        name = model.body(b).name if b else "world"
        if not name.startswith(prefix) or not _geoms_of(model, b):
            continue
        path = _safe(name[len(prefix) :].strip("/")) or f"body_{b}"
        out.append(Body(b, path, bool(model.body_weldid[b] != 0)))
    return out


def log_geometry(
    rec: rr.RecordingStream, base: str, model: mujoco.MjModel, bodies, cache: dict | None = None
) -> int:
    """Log the drawable geoms of ``bodies`` below ``base`` (static); returns their number.

    One entity per body and shape kind (``<body>/boxes``, ``<body>/capsules``,
    ``<body>/cylinders``, ``<body>/ellipsoids``, ``<body>/mesh_<geom>``), each
    instance posed in the body frame and labelled with its geom's name.
    ``cache``: a dict kept across calls with the same ``model`` (alive), so that a
    model drawn in several places is converted once.
    """
    cache = {} if cache is None else cache
    n = 0
    for body in bodies:
        groups: dict[str, list[int]] = {}
        for g in _geoms_of(model, body.id):
            kind = _KIND_NAMES[int(model.geom_type[g])]
            key = kind if kind != "mesh" else f"mesh_{_geom_name(model, g)}"
            groups.setdefault(key, []).append(g)
        for key, geoms in groups.items():
            memo = (id(model), tuple(geoms))
            if memo not in cache:
                cache[memo] = _shapes(model, geoms)
            rec.log(f"{base}/{body.path}/{key}", cache[memo], static=True)
            n += len(geoms)
    return n


def log_poses(
    rec: rr.RecordingStream,
    base: str,
    model: mujoco.MjModel,
    bodies,
    t_s: np.ndarray,
    q: np.ndarray,
    qpos_adr: np.ndarray,
    rate_hz: float = POSE_RATE_HZ,
) -> np.ndarray:
    """Log the bodies' poses along the trajectory (times ``t_s`` (N,), joints ``q`` (N, n)).

    ``qpos_adr`` (n,): where the n joint values go in ``qpos`` (the rest stays
    at ``qpos0``). Moving bodies get one ``Transform3D`` column each on the
    frames of :func:`frame_indices`; welded ones one static pose. Returns the
    frame indices into ``t_s``.
    """
    import rerun as rr

    frames = frame_indices(t_s, rate_hz)
    pos, quat = body_poses(model, [b.id for b in bodies], q[frames], qpos_adr)
    index = [time_column(np.asarray(t_s)[frames])]
    for j, body in enumerate(bodies):
        path = f"{base}/{body.path}"
        if body.moving:
            cols = rr.Transform3D.columns(translation=pos[:, j], quaternion=quat[:, j])
            rec.send_columns(path, indexes=index, columns=cols)
        else:
            rec.log(path, rr.Transform3D(translation=pos[0, j], quaternion=quat[0, j]), static=True)
    return frames


def body_poses(
    model: mujoco.MjModel, body_ids, q: np.ndarray, qpos_adr: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World positions (F, B, 3) [m] and quaternions (F, B, 4) (x, y, z, w) of the bodies.

    One ``mj_kinematics`` per row of ``q`` (F, n), its values at ``qpos_adr``.
    """
    data = mujoco.MjData(model)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qpos = np.repeat(model.qpos0[None, :], len(q), axis=0)
    qpos[:, qpos_adr] = q
    xpos = np.empty((len(q), model.nbody, 3))
    xquat = np.empty((len(q), model.nbody, 4))
    for f in range(len(q)):  # whole rows: ~2 us per frame
        data.qpos[:] = qpos[f]
        mujoco.mj_kinematics(model, data)
        xpos[f] = data.xpos
        xquat[f] = data.xquat
    ids = np.asarray(body_ids, dtype=int)
    return xpos[:, ids], xquat[:, ids][:, :, [1, 2, 3, 0]]


def frame_indices(t_s: np.ndarray, rate_hz: float = POSE_RATE_HZ) -> np.ndarray:
    """Sample indices at about ``rate_hz``: the first sample at or after each 1/rate instant,
    and the last sample. ``t_s`` must be non-decreasing."""
    t = np.asarray(t_s, dtype=float)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ParameterError(f"pose_rate_hz = {rate_hz!r} Hz: must be > 0")
    grid = t[0] + np.arange(math.floor((t[-1] - t[0]) * rate_hz) + 1) / rate_hz
    idx = np.searchsorted(t, grid, side="left")
    return np.unique(np.append(idx[idx < len(t)], len(t) - 1))


def log_mount(rec: rr.RecordingStream, path: str, pos_m, yaw_deg: float) -> None:
    """Static pose of a sub-scene (e.g. a robot's base frame) in its parent: a yaw about z."""
    import rerun as rr

    half = 0.5 * math.radians(yaw_deg)
    quat = [0.0, 0.0, math.sin(half), math.cos(half)]
    rec.log(path, rr.Transform3D(translation=list(pos_m), quaternion=quat), static=True)


def xyzw(wxyz) -> np.ndarray:
    """MuJoCo's (w, x, y, z) quaternion in rerun's (x, y, z, w) order."""
    w, x, y, z = np.asarray(wxyz, dtype=float)
    return np.array([x, y, z, w])


def _geoms_of(model: mujoco.MjModel, b: int) -> list[int]:
    start, num = model.body_geomadr[b], model.body_geomnum[b]
    if start < 0:
        return []
    return [
        g
        for g in range(start, start + num)
        if int(model.geom_type[g]) in _DRAWN
        and model.geom_group[g] in VISIBLE_GROUPS
        and _rgba(model, g)[3] > 0
    ]


def _rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    m = model.geom_matid[g]
    return model.mat_rgba[m] if m >= 0 else model.geom_rgba[g]


def _geom_name(model: mujoco.MjModel, g: int) -> str:
    return _safe(model.geom(g).name.split("/")[-1]) or f"geom_{g}"


def _shapes(model: mujoco.MjModel, geoms: list[int]):
    """One rerun archetype for geoms of one kind, posed in their body's frame."""
    import rerun as rr

    kind = int(model.geom_type[geoms[0]])
    size, pos = model.geom_size[geoms], model.geom_pos[geoms]
    quat = np.array([xyzw(model.geom_quat[g]) for g in geoms])
    common = {
        "colors": [[round(255 * float(c)) for c in _rgba(model, g)] for g in geoms],
        "labels": [_geom_name(model, g) for g in geoms],
        "show_labels": False,
        "fill_mode": rr.components.FillMode.Solid,
    }
    if kind == _BOX:
        return rr.Boxes3D(half_sizes=size, centers=pos, quaternions=quat, **common)
    if kind == _CAPSULE:  # MuJoCo: centred, half-length size[1]; rerun: from 0 along +z
        mats = np.array([_rotation(model.geom_quat[g]) for g in geoms])
        start = pos - mats[:, :, 2] * size[:, 1:2]
        return rr.Capsules3D(
            lengths=2 * size[:, 1], radii=size[:, 0], translations=start, quaternions=quat, **common
        )
    if kind == _CYLINDER:
        return rr.Cylinders3D(
            lengths=2 * size[:, 1], radii=size[:, 0], centers=pos, quaternions=quat, **common
        )
    if kind in (_SPHERE, _ELLIPSOID):
        sphere = model.geom_type[geoms] == _SPHERE  # spheres and ellipsoids share an entity
        half = np.where(sphere[:, None], size[:, :1], size)
        return rr.Ellipsoids3D(half_sizes=half, centers=pos, quaternions=quat, **common)
    (g,) = geoms  # a mesh: its compiled vertices, moved from the geom frame into the body's
    mesh = model.geom_dataid[g]
    v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    verts = model.mesh_vert[v0 : v0 + nv] @ _rotation(model.geom_quat[g]).T + model.geom_pos[g]
    return rr.Mesh3D(
        vertex_positions=verts,
        triangle_indices=model.mesh_face[f0 : f0 + nf],
        albedo_factor=common["colors"][0],
    )


def _rotation(wxyz) -> np.ndarray:
    """Rotation matrix (3, 3) of a MuJoCo quaternion (w, x, y, z)."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(wxyz, dtype=float))
    return mat.reshape(3, 3)


def _safe(name: str) -> str:
    """An entity path from a MuJoCo name: characters rerun would escape become '_'."""
    return _UNSAFE.sub("_", name).strip("/")

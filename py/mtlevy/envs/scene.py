"""Host side of a task scene (MuJoCo C): model loading and the per-variation reset table.

Meta-World's reset is deterministic given the variation vector: restore the model's initial
state, drive the mocap to the hand's initial pose for 50 x frame_skip steps with the gripper
open, then apply the task's own placement. We run exactly that once per variation on the host
and keep the resulting state, the first observation and the episode constants in a table; a
reset on the device is then a gather from that table (cheap enough to do inside `step`).
"""

from __future__ import annotations

import copy
import hashlib
import os
import tempfile
import threading
import zipfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from .assets import metaworld_dir, xml_path
from .tasks import TASKS
from .types import CST_DIM, FRAME_DIM, FRAME_SKIP, Cst, TaskSpec
from .variations import benchmark_variations

HAND_RESET_STEPS = 50
# The mocap weld as Meta-World sets it (SawyerMocapBase.reset_mocap_welds): zero anchor and
# relative position, relative quaternion (-1, 0, 0, 0), torque scale 5.
_WELD_DATA = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 5.0])
MOCAP_QUAT = np.array([1.0, 0.0, 1.0, 0.0])  # as Meta-World writes it (MuJoCo normalises it)


def load_model(spec: TaskSpec) -> mujoco.MjModel:
    """The task's MJCF with the weld as Meta-World sets it, and one CCD contact per convex pair
    (multiccd off) as in Meta-World's mujoco 3.3.0, where more were an opt-in (mjENBL_MULTICCD).
    mujoco 4 makes them the default (4 contacts instead of 1 for the puck on the table), and
    MuJoCo Warp makes them where C does not (2 per pad and claw on the door's handle). The body
    pairs of `spec.inert_contacts` are excluded from colliding."""
    if spec.inert_contacts:
        model = _with_excludes(xml_path(spec.xml), spec.inert_contacts)
    else:
        model = mujoco.MjModel.from_xml_path(xml_path(spec.xml))
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
            model.eq_data[i, : _WELD_DATA.size] = _WELD_DATA
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_MULTICCD
    return model


def _with_excludes(path: str, pairs: tuple[tuple[str, str], ...]) -> mujoco.MjModel:
    """The MJCF at `path` compiled with an `<exclude>` per body pair (`TaskSpec.inert_contacts`)."""
    s = mujoco.MjSpec.from_file(path)

    def body(name: str) -> str:
        b = s.body(name) or s.geom(name).parent
        if not b.name:  # an unnamed body (Meta-World's plate): a name for the exclude to use
            b.name = f"{name}_body"
        return b.name

    for a, b in pairs:
        s.add_exclude(bodyname1=body(a), bodyname2=body(b))
    return s.compile()


def warp_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` for `mujoco_warp.put_model` that collides boxes as C MuJoCo does.

    C MuJoCo collides two boxes with mjc_BoxBox (face clipping, up to 8 contacts); MuJoCo Warp
    by default runs GJK/EPA with its own polygon clipping (up to 4 contacts, at other points) and
    takes its port of mjc_BoxBox only when NATIVECCD is disabled, a flag it reads for nothing
    else (in C it would select libccd, hence a copy). The gripper's pads and claws, the peg and
    the peg's box are boxes.
    """
    out = copy.copy(model)
    out.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_NATIVECCD
    return out


def quat_xyzw_from_mat(m: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) of a rotation matrix, with scipy's sign convention (Shepperd:
    the branch on the largest of the diagonal and the trace has a positive leading term)."""
    m = np.asarray(m, dtype=np.float64).reshape(3, 3)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    choice = int(np.argmax([m[0, 0], m[1, 1], m[2, 2], tr]))
    if choice == 3:
        q = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1], 1.0 + tr])
    else:
        i, j, k = choice, (choice + 1) % 3, (choice + 2) % 3
        q = np.empty(4)
        q[i] = 1.0 - tr + 2.0 * m[i, i]
        q[j] = m[j, i] + m[i, j]
        q[k] = m[k, i] + m[i, k]
        q[3] = m[k, j] - m[j, k]
    return q / np.linalg.norm(q)


class HostCtx:
    """What a task's `prepare` may read and do, mirroring Meta-World's helpers."""

    def __init__(self, spec: TaskSpec, model: mujoco.MjModel, data: mujoco.MjData):
        self.spec, self.model, self.data = spec, model, data
        self.init_tcp = self.tcp()

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def body_xpos(self, name: str) -> np.ndarray:
        return self.data.body(name).xpos.copy()

    def site_xpos(self, name: str) -> np.ndarray:
        return self.data.site(name).xpos.copy()

    def tcp(self) -> np.ndarray:
        return (self.site_xpos("rightEndEffector") + self.site_xpos("leftEndEffector")) / 2.0

    def set_obj_xyz(self, pos) -> None:
        """SawyerXYZEnv._set_obj_xyz: free object's position, its velocity zeroed, mj_forward."""
        self.data.qpos[9:12] = pos
        self.data.qvel[9:15] = 0.0
        self.forward()

    def set_joint_qpos(self, joint: str, value: float, zero_vel: bool, forward: bool = True) -> None:
        j = self.model.joint(joint)
        self.data.qpos[j.qposadr[0]] = value
        if zero_vel:
            self.data.qvel[j.dofadr[0]] = 0.0
        if forward:
            self.forward()

    def obs_pos(self, pos=None) -> np.ndarray:
        """An observed object's position (default: the first object's, with its dial offset)."""
        kind, name, offset = self.spec.obs_pos if pos is None else pos
        src = {"body": self.data.body, "geom": self.data.geom, "site": self.data.site}[kind]
        out = src(name).xpos.copy() + np.asarray(offset)
        if pos is None and self.spec.obs_dial is not None:
            joint, radius = self.spec.obs_dial
            angle = float(self.data.joint(joint).qpos[0])
            out += radius * np.array([np.sin(angle), -np.cos(angle), 0.0])
        return out

    def obs_quat(self, quat=None) -> np.ndarray:
        """An observed object's quaternion, as Meta-World writes it (default: the first object's)."""
        kind, name = self.spec.obs_quat if quat is None else quat
        if kind == "zero":
            return np.zeros(4)
        if kind == "identity":
            return np.array([1.0, 0.0, 0.0, 0.0])
        if kind == "body_quat":
            return self.data.body(name).xquat.copy()
        src = {"geom_mat": self.data.geom, "site_mat": self.data.site, "body_mat": self.data.body}[kind]
        return quat_xyzw_from_mat(src(name).xmat)

    def frame(self) -> np.ndarray:
        """Meta-World's 18-value frame from the data as it stands (no mj_forward)."""
        d = self.data
        gripper = np.clip(np.linalg.norm(d.body("rightclaw").xpos - d.body("leftclaw").xpos) / 0.1, 0.0, 1.0)
        out = np.zeros(FRAME_DIM)
        out[0:3] = d.body("hand").xpos
        out[3] = gripper
        out[4:7] = self.obs_pos()
        out[7:11] = self.obs_quat()
        if self.spec.obs_pos2 is not None:
            out[11:14] = self.obs_pos(self.spec.obs_pos2)
            out[14:18] = self.obs_quat(self.spec.obs_quat2)
        return out


def hand_reset(spec: TaskSpec, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """mj_resetData, then SawyerXYZEnv._reset_hand: mocap held at the hand's start pose."""
    mujoco.mj_resetData(model, data)
    for _ in range(HAND_RESET_STEPS):
        data.mocap_pos[0] = spec.hand_init
        data.mocap_quat[0] = MOCAP_QUAT
        data.ctrl[:] = (-1.0, 1.0)
        mujoco.mj_step(model, data, nstep=FRAME_SKIP)


def static_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Geoms MuJoCo Warp poses only once (welded to the world, not under a mocap body)."""
    ids = []
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        if model.body_weldid[b] == 0 and model.body_mocapid[model.body_rootid[b]] == -1:
            ids.append(g)
    return np.array(ids, dtype=np.int32)


@dataclass(frozen=True)
class ResetTable:
    """Per-variation reset data of one task (first axis: the 50 variations)."""

    vecs: np.ndarray  # (V, d) Meta-World rand_vec
    qpos: np.ndarray  # (V, nq)
    qvel: np.ndarray  # (V, nv)
    qacc_warmstart: np.ndarray  # (V, nv)
    frame: np.ndarray  # (V, 18) first observation's frame, as Meta-World computes it
    cst: np.ndarray  # (V, CST_DIM) episode constants (target, obj_init, init_tcp, extras)
    body_pos: np.ndarray  # (V, 3) moved body's position (zeros if none)
    sgeom_ids: np.ndarray  # (G,) static geoms
    sgeom_xpos: np.ndarray  # (V, G, 3)
    sgeom_xmat: np.ndarray  # (V, G, 9)


def build_reset_table(spec: TaskSpec, vecs: np.ndarray) -> ResetTable:
    model = load_model(spec)
    data = mujoco.MjData(model)
    body_id = model.body(spec.moved_body).id if spec.moved_body else -1
    sg = static_geom_ids(model)
    rows: dict[str, list] = {k: [] for k in ("qpos", "qvel", "warm", "frame", "cst", "body", "sx", "sm")}
    for vec in vecs:
        vec = np.asarray(vec, dtype=np.float64)
        if body_id >= 0:
            # Meta-World moves the body in its first reset_model call, so the hand reset of
            # the second call already runs in the placed scene.
            model.body_pos[body_id] = vec[-3:] if spec.moved_body_pos is None else spec.moved_body_pos(vec)
        hand_reset(spec, model, data)
        ctx = HostCtx(spec, model, data)
        out = spec.prepare(ctx, vec)
        cst = np.zeros(CST_DIM)
        cst[Cst.TARGET : Cst.TARGET + 3] = out["target"]
        cst[Cst.OBJ_INIT : Cst.OBJ_INIT + 3] = out["obj_init"]
        cst[Cst.INIT_TCP : Cst.INIT_TCP + 3] = ctx.init_tcp
        cst[Cst.EXTRA : Cst.EXTRA + len(out["extra"])] = out["extra"]
        rows["frame"].append(ctx.frame())
        rows["qpos"].append(data.qpos.copy())
        rows["qvel"].append(data.qvel.copy())
        rows["warm"].append(data.qacc_warmstart.copy())
        rows["cst"].append(cst)
        rows["body"].append(model.body_pos[body_id].copy() if body_id >= 0 else np.zeros(3))
        scratch = mujoco.MjData(model)
        scratch.qpos[:] = data.qpos
        scratch.mocap_pos[:] = data.mocap_pos
        scratch.mocap_quat[:] = data.mocap_quat
        mujoco.mj_kinematics(model, scratch)
        rows["sx"].append(scratch.geom_xpos[sg].copy())
        rows["sm"].append(scratch.geom_xmat[sg].copy())
    return ResetTable(
        vecs=np.asarray(vecs, dtype=np.float64),
        qpos=np.stack(rows["qpos"]),
        qvel=np.stack(rows["qvel"]),
        qacc_warmstart=np.stack(rows["warm"]),
        frame=np.stack(rows["frame"]),
        cst=np.stack(rows["cst"]),
        body_pos=np.stack(rows["body"]),
        sgeom_ids=sg,
        sgeom_xpos=np.stack(rows["sx"]).reshape(len(vecs), len(sg), 3),
        sgeom_xmat=np.stack(rows["sm"]).reshape(len(vecs), len(sg), 9),
    )


@cache
def reset_table(benchmark: str, name: str, seed: int) -> ResetTable:
    """Task ``name``'s reset table for the variations ``metaworld.<benchmark>(seed)`` gives it."""
    return stored_reset_table(TASKS[name], benchmark_variations(benchmark, seed)[name])


def cache_dir() -> Path | None:
    """Where reset tables are kept between processes: $MTLEVY_CACHE_DIR (empty: nowhere), else
    $XDG_CACHE_HOME/mtlevy or ~/.cache/mtlevy."""
    if "MTLEVY_CACHE_DIR" in os.environ:
        return Path(os.environ["MTLEVY_CACHE_DIR"]) if os.environ["MTLEVY_CACHE_DIR"] else None
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mtlevy"


@cache
def _inputs_digest() -> bytes:
    """Everything a reset table is computed from besides its task and variations: MuJoCo's and
    numpy's versions, mtlevy.envs' source and Meta-World's assets (the MJCF files' bytes, the
    meshes' sizes). A change to any of them is another key, so a stored table is never stale."""
    h = hashlib.sha256(f"{mujoco.__version__} {np.__version__}".encode())
    source, assets = Path(__file__).parent, Path(metaworld_dir()) / "assets"
    for root, paths in ((source, source.rglob("*.py")), (assets, assets.rglob("*"))):
        for path in sorted(p for p in paths if p.is_file()):
            h.update(path.relative_to(root).as_posix().encode())
            read = path.suffix in (".py", ".xml")
            h.update(path.read_bytes() if read else str(path.stat().st_size).encode())
    return h.digest()


# np.load parses each array's header with ast.literal_eval, and CPython 3.11's compiler is not safe to
# enter from several threads at once (SystemError: AST constructor recursion depth mismatch), so the
# tables, built one task per thread, are read back one at a time.
_READ_LOCK = threading.Lock()


def stored_reset_table(spec: TaskSpec, vecs: np.ndarray) -> ResetTable:
    """``build_reset_table(spec, vecs)``, read from the cache folder when an earlier process built
    it from the same inputs (an MT50 job's tables take ~20 s to build on 2 cores), else built and
    stored there. A file that does not read back (truncated, corrupt, another layout) is built again."""
    folder = cache_dir()
    if folder is None:
        return build_reset_table(spec, vecs)
    vecs = np.ascontiguousarray(vecs, dtype=np.float64)
    key = hashlib.sha256(_inputs_digest() + spec.name.encode() + str(vecs.shape).encode() + vecs.tobytes())
    path = folder / "reset_tables" / f"{spec.name}-{key.hexdigest()[:32]}.npz"
    try:
        with _READ_LOCK, np.load(path, allow_pickle=False) as z:
            table = ResetTable(**{f: z[f] for f in ResetTable.__dataclass_fields__})
        if np.array_equal(table.vecs, vecs):  # not another table under this key
            return table
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
        pass  # not stored yet, or unreadable: build it
    table = build_reset_table(spec, vecs)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".tmp", delete=False) as f:
            tmp = Path(f.name)
            np.savez(f, **{k: getattr(table, k) for k in ResetTable.__dataclass_fields__})
        os.replace(tmp, path)  # whole or not at all, also beside another process writing it
    except OSError:  # a read-only or full disk: the table still serves this process
        if tmp is not None:
            tmp.unlink(missing_ok=True)
    return table


def given_reset_table(name: str, vecs: np.ndarray) -> ResetTable:
    """Task ``name``'s reset table for variation vectors of its own (computed once per process)."""
    vecs = np.ascontiguousarray(vecs, dtype=np.float64)
    return _given_table(name, vecs.tobytes(), vecs.shape)


@cache
def _given_table(name: str, data: bytes, shape: tuple[int, ...]) -> ResetTable:
    return stored_reset_table(TASKS[name], np.frombuffer(data).reshape(shape))


def stack_reset_tables(tables: list[ResetTable]) -> ResetTable:
    """One table of several tables' variations, one after the other (row ``s * V + k``: table s's k)."""
    if len(tables) == 1:
        return tables[0]
    fields = {f: np.concatenate([getattr(t, f) for t in tables]) for f in ResetTable.__dataclass_fields__}
    fields["sgeom_ids"] = tables[0].sgeom_ids  # the scene's, the same in every table
    return ResetTable(**fields)

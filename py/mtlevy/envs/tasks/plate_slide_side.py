"""plate-slide-side-v3: slide a plate sideways into a goal net (the net stays where the scene has it)."""

import numpy as np
import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_TARGET, TaskSpec
from ..wpmath import as_float32, row3, tol_long_tail
from .plate_slide import INERT_CONTACTS

TARGET_RADIUS = 0.05


def place_plate(ctx, vec, joints):
    """The reset of the plate-slide variants beyond plate-slide itself: the plate's two slide joints
    set (Meta-World's `_set_obj_xyz`, velocities kept, then mj_forward); the margins measured from
    the nominal start rand_vec[:3], not the plate's position."""
    obj_init, target = vec[:3], vec[3:6]
    ctx.data.qpos[9:11] = joints
    ctx.forward()
    in_place_margin = np.linalg.norm(obj_init - target) - TARGET_RADIUS
    grasp_margin = np.linalg.norm(ctx.init_tcp - obj_init) - TARGET_RADIUS
    return {"target": target, "obj_init": obj_init, "extra": [in_place_margin, grasp_margin]}


def prepare(ctx, vec):
    # Meta-World writes the target into the net's data.xpos, which the next mj_forward overwrites
    return place_plate(ctx, vec, (0.0, 0.0))


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    tcp = row3(aux, i, AUX_TCP)
    obj_to_target = wp.length(obj - row3(cst, i, CST_TARGET))
    tcp_to_obj = wp.length(tcp - obj)
    in_place = tol_long_tail(obj_to_target, 0.0, TARGET_RADIUS, cst[i, CST_EXTRA])
    grasped = tol_long_tail(tcp_to_obj, 0.0, TARGET_RADIUS, cst[i, CST_EXTRA + 1])
    r = 1.5 * grasped
    if tcp[2] <= 0.03 and tcp_to_obj < 0.07:
        r = 2.0 + 7.0 * in_place
    if obj_to_target < TARGET_RADIUS:
        r = 10.0
    return wp.vec4(r, wp.where(obj_to_target <= 0.07, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="plate-slide-side",
    xml="sawyer_plate_slide_sideway.xml",
    hand_init=as_float32((0.0, 0.6, 0.2)),  # Meta-World stores it as float32
    reset_low=(0.0, 0.6, 0.0, -0.3, 0.54, 0.0),
    reset_high=(0.0, 0.6, 0.0, -0.25, 0.66, 0.0),
    goal_low=(-0.3, 0.54, 0.0),
    goal_high=(-0.25, 0.66, 0.0),
    obs_pos=("geom", "puck", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "puck"),
    prepare=prepare,
    reward=reward,
    inert_contacts=INERT_CONTACTS,
)

"""sweep-into-v3: sweep a block into a hole in the table."""

import numpy as np
import warp as wp

from ..types import AUX_LPAD, AUX_RPAD, AUX_TCP, CST_INIT_TCP, CST_OBJ_INIT, CST_TARGET, TaskSpec
from ..wpmath import caging_reward_pads, hamacher, row3, tol_long_tail

OBJ_RADIUS = 0.02
TARGET_RADIUS = 0.05
HOLE = np.array([0.0, 0.84, 0.02])  # Meta-World's fixed goal: rand_vec[3:] is drawn but not used


def prepare(ctx, vec):
    # the block keeps its settled height (after the hand reset)
    obj_init = np.array([vec[0], vec[1], ctx.body_xpos("obj")[2]])
    ctx.set_obj_xyz(obj_init)
    return {"target": HOLE, "obj_init": obj_init, "extra": []}


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    tcp = row3(aux, i, AUX_TCP)
    obj_init = row3(cst, i, CST_OBJ_INIT)
    target = wp.vec3(cst[i, CST_TARGET], cst[i, CST_TARGET + 1], obj[2])  # at the block's height
    obj_to_target = wp.length(obj - target)
    tcp_to_obj = wp.length(obj - tcp)
    in_place = tol_long_tail(obj_to_target, 0.0, TARGET_RADIUS, wp.length(obj_init - target))
    grasped = caging_reward_pads(
        obj, obj_init, tcp, row3(cst, i, CST_INIT_TCP), aux[i, AUX_LPAD + 1], aux[i, AUX_RPAD + 1],
        OBJ_RADIUS, OBJ_RADIUS + 0.005, 0.01,
    )  # fmt: skip
    r = 2.0 * grasped + 6.0 * hamacher(grasped, in_place)
    if obj_to_target < TARGET_RADIUS:
        r = 10.0
    return wp.vec4(r, wp.where(obj_to_target <= 0.05, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="sweep-into",
    xml="sawyer_table_with_hole.xml",
    hand_init=(0.0, 0.6, 0.2),
    reset_low=(-0.1, 0.6, 0.02, -0.001, 0.8399, 0.0199),
    reset_high=(0.1, 0.7, 0.02, 0.001, 0.8401, 0.0201),
    goal_low=(-0.001, 0.8399, 0.0199),
    goal_high=(0.001, 0.8401, 0.0201),
    obs_pos=("body", "obj", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "objGeom"),
    prepare=prepare,
    reward=reward,
    # Meta-World redraws while the block starts within 0.15 of the hole (in xy)
    redraw=lambda vec: bool(np.linalg.norm(vec[:2] - HOLE[:2]) < 0.15),
)

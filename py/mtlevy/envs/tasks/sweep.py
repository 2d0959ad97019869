"""sweep-v3: sweep a block off the table's right edge."""

import numpy as np
import warp as wp

from ..types import AUX_LPAD, AUX_RPAD, AUX_TCP, CST_INIT_TCP, CST_OBJ_INIT, CST_TARGET, TaskSpec
from ..wpmath import caging_reward_pads, hamacher, row3, tol_long_tail

OBJ_RADIUS = 0.02
TARGET_RADIUS = 0.05


def prepare(ctx, vec):
    # Meta-World's nominal block height 0.02; the target is past the edge, level with the block's y
    obj_init = np.array([vec[0], vec[1], 0.02])
    target = np.array([0.5, vec[1], 0.01])
    ctx.set_obj_xyz(obj_init)
    return {"target": target, "obj_init": obj_init, "extra": []}


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    tcp = row3(aux, i, AUX_TCP)
    obj_init = row3(cst, i, CST_OBJ_INIT)
    target = row3(cst, i, CST_TARGET)
    obj_to_target = wp.length(obj - target)
    tcp_to_obj = wp.length(obj - tcp)
    in_place = tol_long_tail(obj_to_target, 0.0, TARGET_RADIUS, wp.length(obj_init - target))
    grasped = caging_reward_pads(
        obj, obj_init, tcp, row3(cst, i, CST_INIT_TCP), aux[i, AUX_LPAD + 1], aux[i, AUX_RPAD + 1],
        OBJ_RADIUS, OBJ_RADIUS + 0.01, 0.005,
    )  # fmt: skip
    r = 2.0 * grasped + 6.0 * hamacher(grasped, in_place)
    if obj_to_target < TARGET_RADIUS:
        r = 10.0
    return wp.vec4(r, wp.where(obj_to_target <= 0.05, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="sweep",
    xml="sawyer_sweep_v3.xml",
    hand_init=(0.0, 0.6, 0.2),
    reset_low=(-0.1, 0.6, 0.02),
    reset_high=(0.1, 0.7, 0.02),
    goal_low=(0.49, 0.6, 0.0),
    goal_high=(0.51, 0.7, 0.02),
    obs_pos=("body", "obj", (0.0, 0.0, 0.0)),
    obs_quat=("body_quat", "obj"),
    prepare=prepare,
    reward=reward,
)

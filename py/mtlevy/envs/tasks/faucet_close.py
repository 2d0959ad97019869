"""faucet-close-v3: turn a faucet's handle closed (clockwise) (the faucet is placed per episode)."""

import numpy as np
import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_TARGET, TaskSpec
from ..wpmath import row3, tol_gaussian, tol_long_tail

HANDLE_LENGTH = 0.175
TARGET_RADIUS = 0.07
REACH_RADIUS = 0.01


def prepare(ctx, vec):
    target = vec + [-HANDLE_LENGTH, 0.0, 0.125]
    ctx.forward()  # Meta-World runs mj_forward after placing the faucet (again)
    in_place_margin = abs(np.linalg.norm(vec - target) - TARGET_RADIUS)
    reach_margin = abs(np.linalg.norm(vec - ctx.init_tcp) - REACH_RADIUS)
    return {"target": target, "obj_init": vec, "extra": [in_place_margin, reach_margin]}


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    target_to_obj = wp.length(obj - row3(cst, i, CST_TARGET))
    in_place = tol_long_tail(target_to_obj, 0.0, TARGET_RADIUS, cst[i, CST_EXTRA])
    tcp_to_obj = wp.length(obj - row3(aux, i, AUX_TCP))
    reach = tol_gaussian(tcp_to_obj, 0.0, REACH_RADIUS, cst[i, CST_EXTRA + 1])
    r = 2.0 * (2.0 * reach + 3.0 * in_place)
    ok = target_to_obj <= TARGET_RADIUS
    if ok:
        r = 10.0
    return wp.vec4(r, wp.where(ok, 1.0, 0.0), tcp_to_obj, target_to_obj)


SPEC = TaskSpec(
    name="faucet-close",
    xml="sawyer_faucet.xml",
    hand_init=(0.0, 0.4, 0.2),
    reset_low=(-0.1, 0.8, 0.0),
    reset_high=(0.1, 0.85, 0.0),
    goal_low=(-0.5, 0.40, -0.15),
    goal_high=(0.5, 1.0, 0.5),
    obs_pos=("site", "handleStartClose", (0.0, 0.0, -0.01)),
    obs_quat=("body_quat", "faucetBase"),
    prepare=prepare,
    reward=reward,
    moved_body="faucetBase",
    hand_low=(-0.5, 0.40, -0.15),
    hand_high=(0.5, 1.0, 0.5),
)

"""coffee-button-v3: push the coffee machine's button in along +y (the machine is placed per episode)."""

import numpy as np
import warp as wp

from ..types import AUX_TCP, CST_INIT_TCP, CST_TARGET, TaskSpec
from ..wpmath import hamacher, row3, tol_long_tail

MAX_DIST = 0.03  # the button's travel to the goal (Meta-World's max_dist)


def set_mug_xyz(ctx, pos) -> None:
    """The coffee tasks' _set_obj_xyz: the mug's free joint comes first in this scene (qpos 0:3), and
    Meta-World zeroes qvel 9:15 (the arm's last joints and the fingers, not the mug), then mj_forward."""
    ctx.data.qpos[0:3] = pos
    ctx.data.qvel[9:15] = 0.0
    ctx.forward()


def prepare(ctx, vec):
    set_mug_xyz(ctx, vec + np.array([0.0, -0.22, 0.0]))
    button = vec + np.array([0.0, -0.22, 0.3])
    target = button + np.array([0.0, MAX_DIST, 0.0])
    return {"target": target, "obj_init": vec, "extra": []}


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    tcp = row3(aux, i, AUX_TCP)
    tcp_to_obj = wp.length(obj - tcp)
    # Meta-World measures the initial reach from the *current* button position
    tcp_to_obj_init = wp.length(obj - row3(cst, i, CST_INIT_TCP))
    obj_to_target = wp.abs(cst[i, CST_TARGET + 1] - obj[1])
    near = tol_long_tail(tcp_to_obj, 0.0, 0.05, tcp_to_obj_init)
    pressed = tol_long_tail(obj_to_target, 0.0, 0.005, MAX_DIST)
    r = 2.0 * hamacher(wp.max(obs[i, 3], 0.0), near)
    if tcp_to_obj <= 0.05:
        r = r + 8.0 * pressed
    return wp.vec4(r, wp.where(obj_to_target <= 0.02, 1.0, 0.0), tcp_to_obj, obj_to_target)


_RESET_LOW, _RESET_HIGH = np.array([-0.1, 0.8, -0.001]), np.array([0.1, 0.9, 0.001])

SPEC = TaskSpec(
    name="coffee-button",
    xml="sawyer_coffee.xml",
    hand_init=(0.0, 0.4, 0.2),
    reset_low=tuple(_RESET_LOW),
    reset_high=tuple(_RESET_HIGH),
    # Meta-World's goal space: the reset space moved to the button's goal
    goal_low=tuple(_RESET_LOW + np.array([-0.001, -0.22 + MAX_DIST, 0.299])),
    goal_high=tuple(_RESET_HIGH + np.array([0.001, -0.22 + MAX_DIST, 0.301])),
    obs_pos=("site", "buttonStart", (0.0, 0.0, 0.0)),
    obs_quat=("identity", ""),
    prepare=prepare,
    reward=reward,
    moved_body="coffee_machine",
)

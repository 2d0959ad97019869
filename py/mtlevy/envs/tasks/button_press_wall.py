"""button-press-wall-v3: press a button in along -y, reaching round a wall (the button box is placed
per episode). Meta-World's scene reset is button-press's."""

import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_INIT_TCP, CST_TARGET, TaskSpec
from ..wpmath import as_float32, hamacher, row3, tol_long_tail
from .button_press import prepare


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
    near = tol_long_tail(tcp_to_obj, 0.0, 0.01, tcp_to_obj_init)
    pressed = tol_long_tail(obj_to_target, 0.0, 0.005, cst[i, CST_EXTRA])
    r = float(0.0)  # noqa: UP018 (warp: a dynamic variable)
    if tcp_to_obj > 0.07:
        # far from the button: reach with the gripper closed
        r = 2.0 * hamacher((1.0 - obs[i, 3]) / 2.0, near)
    else:
        r = 2.0 + 2.0 * (1.0 + obs[i, 3]) + 4.0 * pressed * pressed
    return wp.vec4(r, wp.where(obj_to_target <= 0.03, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="button-press-wall",
    xml="sawyer_button_press_wall.xml",
    hand_init=as_float32((0.0, 0.4, 0.2)),  # Meta-World stores it as float32
    reset_low=(-0.05, 0.85, 0.1149),
    reset_high=(0.05, 0.9, 0.1151),
    goal_low=(-0.5, 0.40, 0.05),
    goal_high=(0.5, 1.0, 0.5),
    obs_pos=("body", "button", (0.0, -0.193, 0.0)),
    obs_quat=("body_quat", "button"),
    prepare=prepare,
    reward=reward,
    moved_body="box",
)

"""button-press-v3: press a button in along -y from the front (the button box is placed per episode)."""

import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_INIT_TCP, CST_TARGET, TaskSpec
from ..wpmath import as_float32, hamacher, row3, tol_long_tail


def prepare(ctx, vec):
    ctx.set_joint_qpos("btnbox_joint", 0.0, zero_vel=True)  # _set_obj_xyz(0): set_state runs mj_forward
    target = ctx.site_xpos("hole")
    press_init = abs(target[1] - ctx.site_xpos("buttonStart")[1])
    return {"target": target, "obj_init": vec, "extra": [press_init]}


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
    pressed = tol_long_tail(obj_to_target, 0.0, 0.005, cst[i, CST_EXTRA])
    r = 2.0 * hamacher(wp.max(obs[i, 3], 0.0), near)
    if tcp_to_obj <= 0.05:
        r = r + 8.0 * pressed
    return wp.vec4(r, wp.where(obj_to_target <= 0.02, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="button-press",
    xml="sawyer_button_press.xml",
    hand_init=as_float32((0.0, 0.4, 0.2)),  # Meta-World stores it as float32
    reset_low=(-0.1, 0.85, 0.115),
    reset_high=(0.1, 0.9, 0.115),
    goal_low=(-0.5, 0.40, 0.05),
    goal_high=(0.5, 1.0, 0.5),
    obs_pos=("body", "button", (0.0, -0.193, 0.0)),
    obs_quat=("body_quat", "button"),
    prepare=prepare,
    reward=reward,
    moved_body="box",
)

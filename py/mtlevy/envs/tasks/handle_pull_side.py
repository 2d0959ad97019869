"""handle-pull-side-v3: pull up a pressed-down handle that points sideways (its box is placed per episode)."""

import warp as wp

from ..types import AUX_LPAD, AUX_RPAD, AUX_TCP, CST_INIT_TCP, CST_OBJ_INIT, CST_TARGET, TaskSpec
from ..wpmath import caging_reward_high_density, hamacher, row3, tol_long_tail
from .handle_press import set_handle

TARGET_RADIUS = 0.05  # SawyerXYZEnv.TARGET_RADIUS (handle-press's own is 0.02)


def prepare(ctx, vec):
    set_handle(ctx, -0.1)
    return {"target": ctx.site_xpos("goalPull"), "obj_init": ctx.obs_pos(), "extra": []}


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    obj = row3(obs, i, 4)
    obj_init = row3(cst, i, CST_OBJ_INIT)
    target = row3(cst, i, CST_TARGET)
    target_to_obj = wp.length(obj - target)
    in_place = tol_long_tail(target_to_obj, 0.0, TARGET_RADIUS, wp.length(obj_init - target))
    tcp = row3(aux, i, AUX_TCP)
    grasped = caging_reward_high_density(
        act[i, 3], obj, obj_init, tcp, row3(cst, i, CST_INIT_TCP),
        aux[i, AUX_LPAD + 1], aux[i, AUX_RPAD + 1], 0.032, 0.06, 0.01,
    )  # fmt: skip
    r = hamacher(grasped, in_place)
    tcp_to_obj = wp.length(obj - tcp)
    if tcp_to_obj < 0.035 and obs[i, 3] > 0.0 and obj[2] - 0.01 > obj_init[2]:
        r = r + 1.0 + 5.0 * in_place
    if target_to_obj < TARGET_RADIUS:
        r = 10.0
    # success is looser than the reward's full-marks radius
    return wp.vec4(r, wp.where(target_to_obj <= 0.08, 1.0, 0.0), tcp_to_obj, target_to_obj)


SPEC = TaskSpec(
    name="handle-pull-side",
    xml="sawyer_handle_press_sideways.xml",
    hand_init=(0.0, 0.6, 0.2),
    reset_low=(-0.35, 0.65, 0.0),
    reset_high=(-0.25, 0.75, 0.0),
    goal_low=(-0.5, 0.40, 0.05),
    goal_high=(0.5, 1.0, 0.5),
    obs_pos=("site", "handleCenter", (0.0, 0.0, 0.0)),
    obs_quat=("zero", ""),
    prepare=prepare,
    reward=reward,
    moved_body="box",
)

"""handle-press-v3: press a handle down (the handle's box is placed per episode).

Measured residual (golden expert trajectory of tests/envs/test_mt50.py, Warp's CPU device, 2026-12-18):
the expert's pads rest on the handle's lever (a thin box) from the reset on, and C MuJoCo's box-box
collider gives other contacts in 4.0.1 than in 3.3.0 at the same state (11 mm deep instead of 6 mm
after the first step), so the handle goes down faster: obs 6.2e-3 from Meta-World's by step 9 (early
tolerance 5e-3), success 6 steps earlier (17 steps differ, reward up to 9.9 on those). C MuJoCo 4.0.1
replaying the same actions gives the port's trajectory and rewards. The random-action trajectory is
within every tolerance.
"""

import numpy as np
import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_TARGET, TaskSpec
from ..wpmath import hamacher, row3, tol_long_tail

TARGET_RADIUS = 0.02  # the class's own (SawyerXYZEnv's is 0.05)
HANDLE_RADIUS = 0.02


def set_handle(ctx, value: float) -> None:
    """Meta-World's _set_obj_xyz for the handle: its (unnamed) slide joint, qpos[9], velocity zeroed,
    then set_state's mj_forward."""
    ctx.data.qpos[9] = value
    ctx.data.qvel[9] = 0.0
    ctx.forward()


def prepare_press(ctx, vec):
    """reset_model of handle-press and handle-press-side (they differ in scene and ranges only)."""
    set_handle(ctx, -0.001)
    target = ctx.site_xpos("goalPress")
    handle_init = ctx.site_xpos("handleStart")
    in_place_margin = abs(abs(handle_init[2] - target[2]) - TARGET_RADIUS)
    reach_margin = abs(np.linalg.norm(handle_init - ctx.init_tcp) - HANDLE_RADIUS)
    return {"target": target, "obj_init": handle_init, "extra": [in_place_margin, reach_margin]}


@wp.func
def reward_press(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    handle = row3(obs, i, 4)
    target_to_obj = wp.abs(handle[2] - cst[i, CST_TARGET + 2])
    in_place = tol_long_tail(target_to_obj, 0.0, TARGET_RADIUS, cst[i, CST_EXTRA])
    tcp_to_obj = wp.length(handle - row3(aux, i, AUX_TCP))
    reach = tol_long_tail(tcp_to_obj, 0.0, HANDLE_RADIUS, cst[i, CST_EXTRA + 1])
    r = hamacher(reach, in_place)
    ok = target_to_obj <= TARGET_RADIUS
    if ok:
        r = 1.0
    return wp.vec4(10.0 * r, wp.where(ok, 1.0, 0.0), tcp_to_obj, target_to_obj)


SPEC = TaskSpec(
    name="handle-press",
    xml="sawyer_handle_press.xml",
    hand_init=(0.0, 0.6, 0.2),
    reset_low=(-0.1, 0.8, -0.001),
    reset_high=(0.1, 0.9, 0.001),
    goal_low=(-0.1, 0.55, 0.04),
    goal_high=(0.1, 0.70, 0.08),
    obs_pos=("site", "handleStart", (0.0, 0.0, 0.0)),
    obs_quat=("zero", ""),
    prepare=prepare_press,
    reward=reward_press,
    moved_body="box",
)

"""assembly-v3: pick up a nut by its handle and drop it over a peg (the peg is placed per episode).

Meta-World also moves the peg's top site to the goal; nothing but rendering reads that site.
"""

import numpy as np
import warp as wp

from ..types import AUX_LPAD, AUX_RPAD, AUX_SITE0, AUX_TCP, CST_INIT_TCP, CST_OBJ_INIT, CST_TARGET, TaskSpec
from ..wpmath import DENSITY_MEDIUM, as_float32, gripper_caging_reward, row3, tol_long_tail

HANDLE_HALF_LENGTH = 0.01  # WRENCH_HANDLE_LENGTH / 2


def prepare(ctx, vec):
    obj_init, target = vec[:3], vec[3:6]
    ctx.set_obj_xyz(obj_init)
    return {"target": target, "obj_init": obj_init, "extra": []}


@wp.func
def wrench_quat_reward(obs: wp.array2d[float], i: int, ideal: wp.vec4) -> float:
    """Meta-World's _reward_quat: 1 at the ideal quaternion, 0 beyond 0.4 from it."""
    q = wp.vec4(obs[i, 7], obs[i, 8], obs[i, 9], obs[i, 10])
    return wp.max(1.0 - wp.length(q - ideal) / 0.4, 0.0)


@wp.func
def handle_threshed(obj: wp.vec3, hand: wp.vec3, half_length: float) -> wp.vec3:
    """The handle's position with x snapped to the hand's while the hand is over the handle
    (the caging reward treats the object as a sphere)."""
    out = obj
    if wp.abs(obj[0] - hand[0]) < half_length:
        out = wp.vec3(hand[0], obj[1], obj[2])
    return out


@wp.func
def reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    hand = row3(obs, i, 0)
    wrench = row3(obs, i, 4)
    center = row3(aux, i, AUX_SITE0)
    tcp = row3(aux, i, AUX_TCP)
    target = row3(cst, i, CST_TARGET)
    quat = wrench_quat_reward(obs, i, wp.vec4(0.707, 0.0, 0.0, 0.707))
    grab = gripper_caging_reward(
        act[i, 3], handle_threshed(wrench, hand, HANDLE_HALF_LENGTH), row3(cst, i, CST_OBJ_INIT), tcp,
        row3(cst, i, CST_INIT_TCP), aux[i, AUX_LPAD + 1], aux[i, AUX_RPAD + 1], 0.015, 0.02, 0.01, 0.01, 1.0,
        DENSITY_MEDIUM,
    )  # fmt: skip
    # _reward_pos: a funnel around the peg, its neck widened once the nut is over the peg
    e = target - center
    radius = wp.length(wp.vec2(e[0], e[1]))
    success = radius < 0.02 and e[2] > 0.0
    threshold = wp.where(success, 0.02, 0.01)
    target_height = float(0.0)  # noqa: UP018 (warp: a dynamic variable)
    if radius > threshold:
        target_height = 0.02 * wp.log(radius - threshold) + 0.2
    e = wp.vec3(e[0], e[1], 3.0 * (target_height - center[2]))
    lifted = center[2] > 0.02 or radius < threshold
    in_place = 0.1 * wp.where(lifted, 1.0, 0.0) + 0.9 * tol_long_tail(wp.length(e), 0.0, 0.02, 0.4)
    r = (2.0 * grab + 6.0 * in_place) * quat
    if success:
        r = 10.0
    return wp.vec4(r, wp.where(success, 1.0, 0.0), wp.length(wrench - tcp), wp.length(target - center))


SPEC = TaskSpec(
    name="assembly",
    xml="sawyer_assembly_peg.xml",
    hand_init=as_float32((0.0, 0.6, 0.2)),  # Meta-World stores it as float32
    reset_low=(0.0, 0.6, 0.02, -0.1, 0.75, 0.1),
    reset_high=(0.0, 0.6, 0.02, 0.1, 0.85, 0.1),
    goal_low=(-0.1, 0.75, 0.1),
    goal_high=(0.1, 0.85, 0.1),
    obs_pos=("site", "RoundNut-8", (0.0, 0.0, 0.0)),
    obs_quat=("body_quat", "RoundNut"),
    prepare=prepare,
    reward=reward,
    moved_body="peg",
    moved_body_pos=lambda vec: np.asarray(vec[3:6]) - [0.0, 0.0, 0.05],
    min_separation=0.1,
    aux_sites=("RoundNut",),
)

"""plate-slide-v3: slide a plate on its two slide joints into a goal net placed per episode."""

import numpy as np
import warp as wp

from ..types import AUX_TCP, CST_EXTRA, CST_TARGET, TaskSpec
from ..wpmath import as_float32, hamacher, row3, tol_long_tail

TARGET_RADIUS = 0.05
# The plate (on x and y slide joints) rests flush on the table: C MuJoCo's contacts there are at
# exactly zero distance, never active (all 1000 of them on each golden trajectory of the four
# plate tasks); float32 MuJoCo Warp puts them at -1.4e-8, active, and its friction held the plate
# back (0.04 m short after 50 expert steps). Excluding the pair is exact.
INERT_CONTACTS = (("puck", "tablelink"),)


def prepare(ctx, vec):
    # the net (`puck_goal`, the moved body) sits at the target; the plate starts at its joints' zero
    obj_init, target = vec[:3], vec[3:6]
    ctx.data.qpos[9:11] = 0.0  # _set_obj_xyz: the plate's two slide joints (velocities kept)
    ctx.forward()
    # the margins use Meta-World's nominal start (rand_vec[:3]), not the plate's position
    in_place_margin = np.linalg.norm(obj_init - target)
    grasp_margin = np.linalg.norm(ctx.init_tcp - obj_init)
    return {"target": target, "obj_init": obj_init, "extra": [in_place_margin, grasp_margin]}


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
    r = 8.0 * hamacher(grasped, in_place)
    if obj_to_target < TARGET_RADIUS:
        r = 10.0
    return wp.vec4(r, wp.where(obj_to_target <= 0.07, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="plate-slide",
    xml="sawyer_plate_slide.xml",
    hand_init=as_float32((0.0, 0.6, 0.2)),  # Meta-World stores it as float32
    reset_low=(0.0, 0.6, 0.0, -0.1, 0.85, 0.0),
    reset_high=(0.0, 0.6, 0.0, 0.1, 0.9, 0.0),
    goal_low=(-0.1, 0.85, 0.0),
    goal_high=(0.1, 0.9, 0.0),
    obs_pos=("geom", "puck", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "puck"),
    prepare=prepare,
    reward=reward,
    inert_contacts=INERT_CONTACTS,
    moved_body="puck_goal",
)

"""coffee-pull-v3: pull a mug out from under the coffee machine to a goal (the machine is placed behind
the mug per episode).

A residual against Meta-World (here and in coffee-push, the same scene and reset): the mug's tilt.
The hand reset drops the mug 0.1 m onto the table (its position, not its orientation or velocity, is
then set), where it rocks on one contact point of its flat mesh bottom (multiccd off, as in
Meta-World's mujoco 3.3.0). The first contact is the same to 9 digits in mujoco 3.3.0 and 4.0.1
(this project's host engine, which runs the hand reset); the second has the same depth but its point
2.6e-4 m apart on the bottom's rim, where a flat face on the table leaves the convex collider's
witness point ill-determined (mujoco 3.3.0 given 4.0.1's compiled mesh, geom and inertial frames
still makes its own point, bit for bit: the collider differs, not the model), and the rocking grows
the difference.

Measured on the golden trajectories (tests/envs/test_mt50.py, variations 3 and 17 of seed 0): the
reset observation's mug quaternion (obs[7:11]) 3.21e-3 off (every other value within 3.1e-4, the
hand's engine offset of every task), steps 1-10 6.42e-3, later steps 5.36e-3 / 6.77e-3 (random
actions, pull / push) and 4.58e-3 / 2.70e-2 (expert); positions within 2.0e-3, rewards within 0.009,
success flags identical. MT10's obs tolerances (1e-3 at reset, 5e-3 for random actions) hold for
every value but that quaternion.
"""

import numpy as np
import warp as wp

from ..types import AUX_LPAD, AUX_RPAD, AUX_TCP, CST_EXTRA, CST_INIT_TCP, CST_OBJ_INIT, CST_TARGET, TaskSpec
from ..wpmath import DENSITY_MEDIUM, gripper_caging_reward, hamacher, row3, tol_long_tail
from .coffee_button import set_mug_xyz

MACHINE_OFFSET = np.array([0.0, 0.22, 0.0])  # the machine from the mug under its spout


def prepare(ctx, vec):
    obj_init, target = vec[:3], vec[3:]
    set_mug_xyz(ctx, obj_init)
    scale = np.array([2.0, 2.0, 1.0])
    return {"target": target, "obj_init": obj_init, "extra": [np.linalg.norm((obj_init - target) * scale)]}


@wp.func
def mug_reward(
    i: int, obs: wp.array2d[float], act: wp.array2d[float], aux: wp.array2d[float], cst: wp.array2d[float]
) -> wp.vec4:
    """coffee-pull's and coffee-push's reward (the same in Meta-World): the mug to the goal, x and y
    weighed double, after caging it."""
    obj = row3(obs, i, 4)
    tcp = row3(aux, i, AUX_TCP)
    target = row3(cst, i, CST_TARGET)
    e = obj - target
    target_to_obj = wp.length(wp.vec3(2.0 * e[0], 2.0 * e[1], e[2]))
    in_place = tol_long_tail(target_to_obj, 0.0, 0.05, cst[i, CST_EXTRA])
    tcp_to_obj = wp.length(obj - tcp)
    grasped = gripper_caging_reward(
        act[i, 3], obj, row3(cst, i, CST_OBJ_INIT), tcp, row3(cst, i, CST_INIT_TCP),
        aux[i, AUX_LPAD + 1], aux[i, AUX_RPAD + 1], 0.02, 0.05, 0.04, 0.05, 0.7, DENSITY_MEDIUM,
    )  # fmt: skip
    r = hamacher(grasped, in_place)
    if tcp_to_obj < 0.04 and obs[i, 3] > 0.0:
        r = r + 1.0 + 5.0 * in_place
    if target_to_obj < 0.05:
        r = 10.0
    obj_to_target = wp.length(e)
    return wp.vec4(r, wp.where(obj_to_target <= 0.07, 1.0, 0.0), tcp_to_obj, obj_to_target)


SPEC = TaskSpec(
    name="coffee-pull",
    xml="sawyer_coffee.xml",
    hand_init=(0.0, 0.4, 0.2),
    reset_low=(-0.05, 0.7, -0.001, -0.1, 0.55, -0.001),
    reset_high=(0.05, 0.75, 0.001, 0.1, 0.65, 0.001),
    goal_low=(-0.1, 0.55, -0.001),
    goal_high=(0.1, 0.65, 0.001),
    obs_pos=("body", "obj", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "mug"),
    prepare=prepare,
    reward=mug_reward,
    moved_body="coffee_machine",
    min_separation=0.15,
    moved_body_pos=lambda vec: vec[:3] + MACHINE_OFFSET,
)

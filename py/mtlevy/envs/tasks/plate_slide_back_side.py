"""plate-slide-back-side-v3: slide a plate sideways back out of a goal net."""

from ..types import TaskSpec
from ..wpmath import as_float32
from .plate_slide import INERT_CONTACTS
from .plate_slide_side import place_plate, reward


def prepare(ctx, vec):
    # the plate starts -0.15 along its x joint, inside the net, which sits at rand_vec[:3]
    return place_plate(ctx, vec, (-0.15, 0.0))


SPEC = TaskSpec(
    name="plate-slide-back-side",
    xml="sawyer_plate_slide_sideway.xml",
    hand_init=as_float32((0.0, 0.6, 0.2)),  # Meta-World stores it as float32
    reset_low=(-0.25, 0.6, 0.0, -0.05, 0.6, 0.015),
    reset_high=(-0.25, 0.6, 0.0, 0.15, 0.6, 0.015),
    goal_low=(-0.05, 0.6, 0.015),
    goal_high=(0.15, 0.6, 0.015),
    obs_pos=("geom", "puck", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "puck"),
    prepare=prepare,
    reward=reward,
    inert_contacts=INERT_CONTACTS,
    moved_body="puck_goal",
    moved_body_pos=lambda vec: vec[:3],
)

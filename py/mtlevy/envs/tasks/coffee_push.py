"""coffee-push-v3: push a mug along the table under the coffee machine's spout (the machine is placed
behind the goal per episode). Reset, reward and success are coffee-pull's, and so is its residual against
Meta-World, the mug's tilt (coffee_pull.py's docstring)."""

from ..types import TaskSpec
from .coffee_pull import MACHINE_OFFSET, mug_reward, prepare

SPEC = TaskSpec(
    name="coffee-push",
    xml="sawyer_coffee.xml",
    hand_init=(0.0, 0.4, 0.2),
    reset_low=(-0.1, 0.55, -0.001, -0.05, 0.7, -0.001),
    reset_high=(0.1, 0.65, 0.001, 0.05, 0.75, 0.001),
    goal_low=(-0.05, 0.7, -0.001),
    goal_high=(0.05, 0.75, 0.001),
    obs_pos=("body", "obj", (0.0, 0.0, 0.0)),
    obs_quat=("geom_mat", "mug"),
    prepare=prepare,
    reward=mug_reward,
    moved_body="coffee_machine",
    min_separation=0.15,
    moved_body_pos=lambda vec: vec[3:] + MACHINE_OFFSET,
)

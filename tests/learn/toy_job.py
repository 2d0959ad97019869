"""The tiny toy-env training job the learner tests share: 3 tasks, 2 envs each, 16-unit networks."""

from __future__ import annotations

from pathlib import Path

from mtlevy.train import TrainConfig


def toy_job(out: Path, **kw) -> TrainConfig:
    """A job small enough for a test, written to ``out``; ``kw`` sets its methods, seeds and schedule."""
    base = dict(
        env="toy",
        toy_tasks=3,
        envs_per_task=2,
        horizon=10,
        hidden=(16, 16),
        batch_size=24,
        eval_episodes=2,
        progress=False,
        plot=False,
        out=out,
    )
    base.update(kw)
    return TrainConfig(**base)

"""The toy-env training jobs the tests share (through the fixtures of ``conftest.py``): a tiny one
(3 tasks, 2 envs each, 16-unit networks) and one that learns to reach (2 tasks, 4 envs each, 64-unit
networks)."""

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


def toy_reaching(tmp_path: Path, **kw) -> TrainConfig:
    """A job that learns toy point-mass reaching in a few thousand vector steps, written to
    ``tmp_path/run``; ``kw`` sets its methods and schedule."""
    base = dict(
        method=("mhsac",),
        seeds=(0,),
        env="toy",
        toy_tasks=2,
        envs_per_task=4,
        horizon=20,
        hidden=(64, 64),  # a smaller width than the paper's 3 x 400 keeps the test fast
        batch_size=128,
        warmup_steps=100,
        eval_episodes=8,
        checkpoint_every=0,
        progress=False,
        plot=False,
        out=tmp_path / "run",
    )
    base.update(kw)
    return TrainConfig(**base)

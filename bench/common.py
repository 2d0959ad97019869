"""What the benchmarks in this folder share: JAX started on the card they time (and their output's
header line), a Trainer past its warm-up, and timed vector steps.

Importing it imports mtlevy first, so mtlevy's process environment (:data:`mtlevy.PROCESS_ENV`) is set
before JAX starts the GPU. The scripts run as ``python bench/<script>.py``, which puts this folder on
the path.
"""

from __future__ import annotations

import os
import platform
import time

import mtlevy  # noqa: F401  (before JAX starts the GPU: mtlevy.PROCESS_ENV)


def start_jax(device: str) -> str:
    """Starts JAX on ``device`` (cpu or cuda), prints the header line of a benchmark's output (card,
    versions, the settings that change timings) and returns the card's name."""
    import jax

    if device == "cpu":
        jax.config.update("jax_platforms", "cpu")
    dev = jax.devices()[0]
    card = getattr(dev, "device_kind", str(dev))
    env = {k: os.environ.get(k, "-") for k in ("CUDA_DEVICE_MAX_CONNECTIONS", "XLA_FLAGS")}
    print(f"device: {card} ({dev.platform}); jax {jax.__version__}; python {platform.python_version()}; "
          + "; ".join(f"{k}={v}" for k, v in env.items()))  # fmt: skip
    return card


def warm_trainer(cfg, extra_steps: int):
    """A Trainer of ``cfg`` stepped past its random-action warm-up (``extra_steps`` more), so the
    add-only and the update paths are compiled; returns it and the seconds that took."""
    import jax

    from mtlevy.train import Trainer

    t0 = time.perf_counter()
    tr = Trainer(cfg)
    tr.start()
    for _ in range(cfg.warmup_steps + extra_steps):
        tr.step()
    jax.block_until_ready(tr.states)
    return tr, time.perf_counter() - t0


def timed_steps(tr, steps: int, sync: bool):
    """Wall seconds of ``steps`` vector steps and the stage timers (``sync``: a device sync after
    each stage, so the timers split the step exactly)."""
    import jax

    tr.sync = sync
    for k in tr.timers:
        tr.timers[k] = 0.0
    t = time.perf_counter()
    for _ in range(steps):
        tr.step()
    jax.block_until_ready(tr.states)
    return time.perf_counter() - t, dict(tr.timers)

"""Training: multi-head SAC with an exploration method on MT10, many runs side by side.

One job trains ``len(method) x len(seeds)`` independent runs. Every run has its own learner, replay
buffer and PRNG key, stacked on one leading run axis and updated with ``jax.vmap`` (methods differ on
the device only in QMP's action selection, a per-run flag); all runs' envs step together in one
batched simulation per device. One vector step is :meth:`Trainer.step` (``loop.py``).

Several devices (``devices``, ``shard``): a ``jax.sharding.Mesh`` with one axis over the local
devices and the step functions under ``jax.shard_map``. ``shard="runs"``: device d holds runs
``[d R/D, (d+1) R/D)`` with their own env, eval env and explorers, and nothing is communicated.
``shard="envs"`` (data parallel): every device holds every run's learner (replicated) and
``envs_per_task / D`` of each run's envs per task with their replay shard; each update draws
``batch / D`` rows per device and ``pmean``'s the gradients. The host reads only the small per-step
rows of :meth:`Trainer.step`; an env's resets depend only on (run, task, env index), so a sharded run
of independent runs gives the same results as the unsharded one.

Outputs under ``out/``: ``config.json``, ``checkpoint.npz`` (atomic; everything needed to resume
exactly), ``summary.txt``, and per run ``<method>/seed<k>/{metrics.csv,eval.csv,tb/}``.

The parts, in the order a job uses them:

- ``config.py``: :class:`TrainConfig`, the presets, :func:`job_config` (fresh, overwrite or resume);
- ``placement.py``: devices, shard sizes, the simulation <-> run layout, the per-device envs as one;
- ``step_fns.py``: :class:`RunState` and the pure jitted step functions (act, learn, eval_act, to_host);
- ``episodes.py``: episode statistics, key-state distances, evaluation;
- ``logs.py``: the CSV/TensorBoard columns and rows, the progress bar, the summary;
- ``job_files.py``: the output folder's file names, the checkpoint's metadata;
- ``job_state.py``: :class:`HostState` and :class:`EnvStates`, the host's and the simulations' state;
- ``checkpoints.py``: the checkpoint's layout, save and restore of those values, :func:`load_actor`;
- ``loop.py``: :class:`Trainer` (one job) with its vector step, and :func:`train`.

Only ``loop.py`` knows the :class:`Trainer`; the others take and return values. ``config.py`` and
``checkpoints.py`` both read ``job_files.py``, and ``checkpoints.py`` reads ``config.py``, not the
other way round.
"""

# Where each public name lives. They load on first use, so that ``mtlevy train --help`` reads
# TrainConfig (config.py, no JAX) without loading JAX, flax and the simulation.
_WHERE = {
    "RunActor": "checkpoints",
    "load_actor": "checkpoints",
    "PRESETS": "config",
    "TrainConfig": "config",
    "job_config": "config",
    "task_neighbors": "config",
    "episodes_before_threshold": "episodes",
    "format_summary": "logs",
    "TIMERS": "loop",
    "Trainer": "loop",
    "train": "loop",
    "layout": "placement",
    "make_env": "placement",
    "pick_devices": "placement",
}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"mtlevy.train.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'mtlevy.train' has no attribute {name!r}")

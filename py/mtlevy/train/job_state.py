"""A job's state beside the device's :class:`mtlevy.train.step_fns.RunState`, as values: the host's
(:class:`HostState`) and the simulation's (:class:`EnvStates`). The loop makes them from its parts
and sets its parts from them; :mod:`mtlevy.train.checkpoints` saves and restores them."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np


class HostState(NamedTuple):
    """What the loop keeps on the host between vector steps."""

    t: int  # vector steps done
    elapsed: float  # wall seconds of the job so far, across resumes
    obs: Any  # the simulation's last observation (each shard's simulation order)
    episodes: dict[str, np.ndarray]  # the episode statistics: Episodes.state_dict()
    methods: dict  # the exploration methods' state: MethodGroups.state_dict()
    last_eval: np.ndarray | None  # (R, T) success of the latest evaluation; None before the first
    eval_env_used: bool  # the eval env has been reset: its reset draws have advanced


class EnvStates(NamedTuple):
    """The simulations' state (each env's ``state_dict``)."""

    train: dict | None  # the training env's; None: it has none to save or restore
    eval: dict | None  # the eval env's; None: it has none, or has never been reset

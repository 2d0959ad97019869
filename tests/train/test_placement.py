"""The layout of a sharded job (``mtlevy.train.placement.sim_layout``), by hand: 2 tasks x 2 runs x 2
envs per task over 2 devices, split by runs and by envs."""

from __future__ import annotations

import numpy as np

from mtlevy.train.placement import sim_layout


def test_layout_split_by_runs_by_hand():
    lay = sim_layout(2, 2, 2, shards=2, split="runs")
    # device d simulates run d: task 0's two envs, then task 1's; world id (run T + task) E + env
    np.testing.assert_array_equal(lay.world_ids, [[0, 1, 2, 3], [4, 5, 6, 7]])
    np.testing.assert_array_equal(lay.world_runs, [[0, 0, 0, 0], [1, 1, 1, 1]])
    np.testing.assert_array_equal(lay.perm, [[0, 1, 2, 3]])  # one run per device: run order = sim order
    np.testing.assert_array_equal(lay.inv, [0, 1, 2, 3])


def test_layout_split_by_envs_by_hand():
    lay = sim_layout(2, 2, 2, shards=2, split="envs")
    # device d simulates env d of every run and task, grouped by task, then run
    np.testing.assert_array_equal(lay.world_ids, [[0, 4, 2, 6], [1, 5, 3, 7]])
    np.testing.assert_array_equal(lay.world_runs, [[0, 1, 0, 1], [0, 1, 0, 1]])
    # run r's env of task k sits at simulation index k R + r
    np.testing.assert_array_equal(lay.perm, [[0, 2], [1, 3]])
    np.testing.assert_array_equal(lay.inv[lay.perm.ravel()], np.arange(4))
    # the host's columns, device by device: device 0 holds each run's envs 0 (task 0) and 2 (task 1)
    np.testing.assert_array_equal(lay.cols, [0, 2, 1, 3])


def test_every_world_once_whatever_the_split():
    one = sim_layout(3, 4, 2).world_ids.ravel()
    np.testing.assert_array_equal(np.sort(one), np.arange(24))
    for shards, split in ((2, "runs"), (4, "runs"), (2, "envs")):
        ids = sim_layout(3, 4, 2, shards, split).world_ids.ravel()
        np.testing.assert_array_equal(np.sort(ids), np.arange(24), err_msg=f"{shards} {split}")

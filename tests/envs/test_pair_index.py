"""MT10 replaces mujoco_warp's host-side geom-pair index (a Warp function called from Python at every
physics step) by plain Python: it must give the library's index for every pair of geom types."""

from mujoco_warp._src import collision_convex, collision_primitive
from mujoco_warp._src.math import upper_trid_index
from mujoco_warp._src.types import GeomType

from mtlevy.envs import benchmark


def test_pair_index_is_mujoco_warps_for_every_geom_pair():
    n = len(GeomType)
    for i in range(n):
        for j in range(n):
            assert benchmark._pair_index(n, i, j) == upper_trid_index(n, i, j), (i, j)
    # every index of the upper triangle once: the pair counts' table of n (n + 1) / 2 entries
    indices = {benchmark._pair_index(n, i, j) for i in range(n) for j in range(n)}
    assert sorted(indices) == list(range(n * (n + 1) // 2))


def test_the_narrowphases_use_it_once_mujoco_warp_is_loaded():
    benchmark._mjw()
    assert collision_convex.upper_trid_index is benchmark._pair_index
    assert collision_primitive.upper_trid_index is benchmark._pair_index

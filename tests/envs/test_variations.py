"""The 50 variations per task match metaworld.MT10(seed) exactly, and the host reset reproduces
Meta-World's first observation."""

import numpy as np
import pytest

from mtlevy.envs import MT10_ENV_IDS, MT10_TASKS, mt10_variations
from mtlevy.envs.scene import quat_xyzw_from_mat, reset_table

# Meta-World's reset ends after 250 mocap-driven physics steps. Run on mujoco 3.3.0 our host
# reset reproduces Meta-World's first observation to 2.4e-8 (float32 constants); on mujoco
# 4.0.1 (what mtlevy runs) the engine change leaves up to 5.7e-4 (push's settled puck height).
RESET_OBS_TOL = 1e-3


@pytest.mark.parametrize("seed", [0, 1])
def test_variations_match_metaworld(seed, rand_vecs):
    ref = rand_vecs
    ours = mt10_variations(seed)
    for name, env_id in zip(MT10_TASKS, MT10_ENV_IDS, strict=True):  # the fixture keys are Meta-World's ids
        np.testing.assert_array_equal(ours[name], ref[f"{env_id}__seed{seed}"], err_msg=name)
        assert len(np.unique(ours[name], axis=0)) == 50


def test_variations_depend_on_seed():
    a, b = mt10_variations(0), mt10_variations(1)
    assert not np.allclose(a["reach"], b["reach"])


@pytest.mark.parametrize("name", MT10_TASKS)
def test_reset_table_matches_metaworld_first_obs(name, golden, golden_kinds):
    table = reset_table("mt10", name, 0)
    for kind in golden_kinds:
        key = f"{name}-v3__{kind}"
        k = int(golden[key + "__variation"])
        first = golden[key + "__obs"][0]
        np.testing.assert_allclose(table.frame[k], first[:18], atol=RESET_OBS_TOL, rtol=0, err_msg=key)
        np.testing.assert_allclose(table.cst[k, :3], first[36:], atol=RESET_OBS_TOL, rtol=0, err_msg=key)


def test_quaternion_convention_matches_scipy():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    rots = Rotation.random(200, random_state=rng)
    mats = np.concatenate([rots.as_matrix(), np.eye(3)[None], np.diag([1.0, -1.0, -1.0])[None]])
    for m in mats:
        np.testing.assert_allclose(quat_xyzw_from_mat(m), Rotation.from_matrix(m).as_quat(), atol=1e-12)

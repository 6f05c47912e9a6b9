"""ManiSkill3 envs on generated assets (the real loaders, self-made meshes)."""

import numpy as np
import pytest
from helpers import run_episode

from focus.envs import make_env
from focus.envs.assets import check_assets
from focus.envs.config import load_env_config
from focus.envs.scripted import still
from focus.errors import MissingAssetsError

pytestmark = pytest.mark.slow

MS_ENVS = ["ms_banana", "ms_can", "ms_faucet"]


@pytest.mark.parametrize("name", MS_ENVS)
def test_make_reset_step_full_observations(name):
    env = make_env(name)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        assert obs["proprio"].shape == (25,)
        assert (obs["segmentation"] == 0).sum() > 0, "object visible at reset"
        assert set(np.unique(obs["segmentation"])) == {0, 1}
        assert np.isfinite(obs["depth"]).all() and obs["depth"].max() > 0.1
        for _ in range(5):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs)
            assert np.isfinite(reward) and not terminated and not truncated
        assert set(info["sparse"]) == set(env.tasks)
    finally:
        env.close()


def test_still_robot_leaves_faucet_and_banana_alone():
    for name, key in (("ms_faucet", "ang_disp"), ("ms_banana", "pos_disp")):
        env = make_env(name, episode_steps=15)
        try:
            row, _, _ = run_episode(env, still)
        finally:
            env.close()
        assert row[key] < 1e-3
        assert all(row[k] == 0 for k in row if k.startswith("sparse_found"))


@pytest.mark.parametrize("name", MS_ENVS)
def test_missing_assets_give_a_clear_error(name, tmp_path, monkeypatch):
    monkeypatch.setenv("MS_ASSET_DIR", str(tmp_path))
    with pytest.raises(MissingAssetsError, match="focus assets download"):
        make_env(name)
    with pytest.raises(MissingAssetsError, match=str(tmp_path)):
        check_assets(load_env_config(name))

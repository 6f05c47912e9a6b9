"""ManiSkill3 envs on generated assets (the real loaders, self-made meshes)."""

import subprocess
import sys

import numpy as np
import pytest
import torch
from helpers import (
    CLOSED_BELOW,
    OPEN_ABOVE,
    YAW,
    assert_card,
    openings_after_gripper,
    run_episode,
    still_rotation_after_yaw,
)
from mani_skill.utils.structs.pose import Pose

from focus.cli import main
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


_HELD_ENGINE_SCRIPT = """
import gc, sys
import numpy as np
from focus.envs import make_env, maniskill

def images():
    env = make_env("ms_can")
    seen = [env.reset(seed=3)[0]]
    for _ in range(3):
        seen.append(env.step(np.full(4, 0.3, dtype=np.float32))[0])
    env.close()
    return seen

first = images()  # the process's first env: SAPIEN starts its render engine
gc.collect()  # that env, and its render system, freed
assert maniskill._HELD_RENDERER, "no render system held"
for step, (a, b) in enumerate(zip(first, images(), strict=True)):
    for key in ("rgb", "depth", "segmentation"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=f"{key}, {step}")
"""


def test_check_env_writes_card(tmp_path):
    """`focus check-env` of a ManiSkill env writes its card (robosuite's: the ci pipeline
    test's env check). Here rather than in tests/test_cli.py, so that it renders on the
    engine this module's worker has started already, not on one of its own (10-13 s)."""
    assert main(["check-env", "ms_can", "--out", str(tmp_path)]) == 0
    assert_card(tmp_path)


def test_an_env_built_after_the_last_is_freed_renders_what_a_fresh_engine_does():
    """In a process of its own, so that its first env starts SAPIEN's render engine: after
    that env is freed, the engine is held (`_hold_renderer`), and the next env, which reuses
    it, renders the first env's images bit for bit over a reset and three steps."""
    result = subprocess.run(
        [sys.executable, "-c", _HELD_ENGINE_SCRIPT], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr[-3000:]


def test_gripper_closes_at_plus_one_and_opens_at_minus_one():
    """The env's gripper convention in ManiSkill, whose own action opens at +1: +1 closes the
    fingers, -1 opens them."""
    env = make_env("ms_banana")
    robot = env.backend._env.agent.robot
    names = [joint.name for joint in robot.get_active_joints()]
    fingers = [names.index(f"panda_finger_joint{i}") for i in (1, 2)]

    def opening() -> float:
        return float(robot.get_qpos()[0, fingers].sum())

    try:
        closed, opened = openings_after_gripper(env, opening)
    finally:
        env.close()
    assert closed < CLOSED_BELOW, closed
    assert opened > OPEN_ABOVE, opened


def test_still_robot_leaves_faucet_and_banana_alone():
    for name, key in (("ms_faucet", "ang_disp"), ("ms_banana", "pos_disp")):
        env = make_env(name, episode_steps=15)
        try:
            row, _, _ = run_episode(env, still)
        finally:
            env.close()
        assert row[key] < 1e-3
        assert all(row[k] == 0 for k in row if k.startswith("sparse_found"))


@pytest.mark.parametrize("name", ["ms_banana", "ms_can"])
def test_resting_object_rotation_is_measured_exactly(name):
    """A yaw set between two steps is measured to 1e-4 rad, and the object then lying still
    for the rest of the episode adds below 1e-4 rad (its float32 quaternion is a little
    shorter than unit length at this yaw)."""
    env = make_env(name)
    obj = env.backend._env.obj

    def set_orientation(q: np.ndarray) -> None:
        q = torch.as_tensor(q[None], dtype=torch.float32)
        obj.set_pose(Pose.create_from_pq(p=obj.pose.p, q=q))

    try:
        rotation = still_rotation_after_yaw(env, set_orientation)
    finally:
        env.close()
    assert rotation[0] == pytest.approx(YAW, abs=1e-4)
    assert rotation[1:].sum() < 1e-4, rotation[1:].sum()


def test_faucet_starts_every_episode_at_its_start_angle():
    """A handle left past its target and turning is back at TurnFaucet's start angle, at rest,
    after reset; a still robot then never scores `turn` in a (short) episode."""
    env = make_env("ms_faucet", episode_steps=25)
    sim = env.backend._env
    joint = int(sim.target_switch_link.joint.active_index[0])
    start = float(sim.init_angle[0])

    def turn_past_target() -> None:
        qpos, qvel = sim.faucet.get_qpos(), sim.faucet.get_qvel()
        qpos[:, joint] = float(sim.target_angle[0]) + 0.05
        qvel[:, joint] = 1.0
        sim.faucet.set_qpos(qpos)
        sim.faucet.set_qvel(qvel)

    try:
        env.reset(seed=0)
        turn_past_target()
        _, info = env.reset(seed=1)
        assert info["joint_angle"] == pytest.approx(start, abs=1e-6)
        assert float(sim.faucet.get_qvel()[0, joint]) == 0.0
        turn_past_target()
        row, infos, _ = run_episode(env, still, seed=2)
    finally:
        env.close()
    assert infos[0]["joint_angle"] == pytest.approx(start, abs=1e-6)
    assert all(info["sparse"]["turn"] == 0 for info in infos)
    assert row["ang_disp"] < 1e-4


@pytest.mark.parametrize("name", MS_ENVS)
def test_missing_assets_give_a_clear_error(name, tmp_path, monkeypatch):
    monkeypatch.setenv("MS_ASSET_DIR", str(tmp_path))
    with pytest.raises(MissingAssetsError, match="focus assets download"):
        make_env(name)
    with pytest.raises(MissingAssetsError, match=str(tmp_path)):
        check_assets(load_env_config(name))


def test_faucet_dense_reward_follows_reach_and_turn():
    """The shaped reward in the real simulator: it rises as the gripper nears the handle,
    rises again as the handle turns towards its target, and is the success reward (1 per
    frame, normalised) once the handle is past the target."""
    env = make_env("ms_faucet")
    sim = env.backend._env
    try:
        env.reset(seed=0)
        hold = np.zeros(4, dtype=np.float32)
        start_distance = float(sim.finger_handle_distance()[0])
        _, start_reward, *_ = env.step(hold)
        for _ in range(15):
            state = env.backend.object_state()
            above = state.position[0] + np.array([0.0, 0.0, 0.05]) - state.gripper_position
            action = np.append(np.clip(above / 0.2, -0.5, 0.5), 0.0).astype(np.float32)
            env.step(action)
        near_distance = float(sim.finger_handle_distance()[0])
        _, near_reward, *_ = env.step(hold)
        assert near_distance < start_distance - 0.05, (start_distance, near_distance)
        assert near_reward > start_reward + 0.05, (start_reward, near_reward)

        joint = sim.target_switch_link.joint.active_index[0]
        target = float(sim.target_angle[0])
        qpos = sim.faucet.get_qpos()
        qpos[:, joint] = target / 2
        sim.faucet.set_qpos(qpos)
        _, half_reward, *_ = env.step(hold)
        _, held_reward, *_ = env.step(hold)
        assert half_reward > held_reward > near_reward, (near_reward, held_reward, half_reward)

        qpos[:, joint] = target + 0.05
        sim.faucet.set_qpos(qpos)
        _, success_reward, _, _, info = env.step(hold)
        assert info["sparse"]["turn"] > 0
        assert success_reward == pytest.approx(env.config.action_repeat * 1.0)
    finally:
        env.close()

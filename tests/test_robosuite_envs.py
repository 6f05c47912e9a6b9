"""robosuite envs in the real simulator: observations, scripted grasp/push, masks, errors."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import (
    CLOSED_BELOW,
    OPEN_ABOVE,
    YAW,
    count_compiles,
    openings_after_gripper,
    run_episode,
    still_rotation_after_yaw,
)

from focus.envs import make_env
from focus.envs.model_cache import CACHE_ENV
from focus.envs.scripted import GraspLift, Push, still
from focus.errors import InvalidActionError

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def lift_env():
    env = make_env("rs_lift")
    yield env
    env.close()


@pytest.fixture(scope="module")
def stack_env():
    env = make_env("rs_stack")
    yield env
    env.close()


def test_observation_spec(lift_env):
    obs, info = lift_env.reset(seed=0)
    assert obs["rgb"].shape == (64, 64, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (64, 64, 1) and obs["depth"].dtype == np.float32
    assert obs["segmentation"].shape == (64, 64) and obs["segmentation"].dtype == np.uint8
    assert obs["proprio"].dtype == np.float32 and obs["proprio"].shape == (25,)
    assert lift_env.observation_space.contains(obs)
    # The camera sees the table 0.5-1.5 m away; the cube is large enough to learn from.
    assert 0.3 < float(np.median(obs["depth"])) < 2.0
    assert (obs["segmentation"] == 0).sum() >= 20
    assert set(np.unique(obs["segmentation"])) == {0, 1}
    assert info["object_pos"].shape == (1, 3)


def test_episode_is_truncated_at_125_agent_steps(lift_env):
    _, infos, _ = run_episode(lift_env, still)
    assert len(infos) == 126
    _, _, terminated, truncated, _ = lift_env.step(np.zeros(4))
    assert not terminated and truncated


def test_same_seed_same_observations(lift_env):
    a, _ = lift_env.reset(seed=3)
    b, _ = lift_env.reset(seed=3)
    np.testing.assert_array_equal(a["proprio"], b["proprio"])
    np.testing.assert_array_equal(a["rgb"], b["rgb"])


def test_gripper_closes_at_plus_one_and_opens_at_minus_one(lift_env):
    """The env's gripper convention in robosuite: +1 closes the fingers, -1 opens them."""

    def opening() -> float:
        left, right = lift_env.backend._last_obs["robot0_gripper_qpos"]  # finger joints
        return float(left - right)

    closed, opened = openings_after_gripper(lift_env, opening)
    assert closed < CLOSED_BELOW, closed
    assert opened > OPEN_ABOVE, opened


def test_grasp_and_lift_red_cube(lift_env):
    row, infos, observations = run_episode(lift_env, GraspLift())
    assert row["contact"] > 0
    assert row["pos_disp"] > 0.05
    assert row["place_up"] > 0
    assert max(info["object_pos"][0, 2] for info in infos) > 0.15
    # The mask follows the cube: its centroid moves up in the image as the cube rises.
    rows_start = np.nonzero(observations[0]["segmentation"] == 0)[0]
    rows_end = np.nonzero(observations[-1]["segmentation"] == 0)[0]
    assert rows_start.size > 0 and rows_end.size > 0
    assert rows_end.mean() < rows_start.mean() - 3
    # Background is everything that is not the cube.
    seg = observations[-1]["segmentation"]
    assert ((seg == 0) | (seg == 1)).all()


def test_still_robot_moves_nothing(lift_env):
    row, _, _ = run_episode(lift_env, still)
    assert row["pos_disp"] < 1e-3
    assert row["contact"] == 0
    assert row["sparse_found_push"] == 0


def test_push_into_right_area_fires_push_reward(lift_env):
    row, infos, _ = run_episode(lift_env, Push(direction=(0.0, -1.0), goal=-0.3))
    assert row["place_right"] > 0
    assert row["sparse_found_push"] == 1.0
    assert infos[-1]["object_pos"][0, 1] < -0.25


def test_stack_lift_red_cube(stack_env):
    obs, _ = stack_env.reset(seed=0)
    assert (obs["segmentation"] == 0).sum() >= 20 and (obs["segmentation"] == 1).sum() >= 20
    row, infos, _ = run_episode(stack_env, GraspLift())
    assert row["contact"] > 0 and row["pos_disp"] > 0.05 and row["place_up"] > 0
    assert row["sparse_found_lift"] == 1.0
    # The green cube stays where it was.
    green = [info["object_pos"][1] for info in infos]
    assert np.linalg.norm(green[-1] - green[0]) < 0.01


@pytest.mark.parametrize("name", ["rs_lift", "rs_stack"])
def test_fresh_instances_replay_the_same_episode(name, tmp_path, monkeypatch):
    """Two fresh instances reset with one seed and fed the same actions (a grasp and lift
    driven by the first) give identical observations for a full episode: the cube size
    robosuite draws when it builds the model is seeded too. The first compiles its model and
    keeps it in an empty model cache; the second loads it from there, compiling nothing, so
    a cached model steps as a compiled one."""
    compiled = count_compiles(monkeypatch)
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    first = make_env(name)
    assert len(compiled) == 1 and len(list(tmp_path.glob("*.mjb"))) == 1
    envs = [first, make_env(name)]
    assert len(compiled) == 1
    try:
        (obs, info), (other, _) = (env.reset(seed=11) for env in envs)
        policy = GraspLift()
        for step in range(envs[0].config.episode_steps + 1):
            for key in obs:
                np.testing.assert_array_equal(obs[key], other[key], err_msg=f"{key}, {step}")
            action = policy(info)
            (obs, _, _, _, info), (other, *_) = (env.step(action) for env in envs)
    finally:
        for env in envs:
            env.close()


@pytest.mark.parametrize("name", ["rs_lift", "rs_stack"])
def test_building_an_env_compiles_one_mujoco_model(name, monkeypatch):
    """robosuite compiles each robot's model on its own before the env's, unread; the env
    skips that compile (`_no_robot_only_models`), which the replay test above shows changes
    no observation. (No model cache here: with one, a model compiled before is loaded.)"""
    monkeypatch.setenv(CACHE_ENV, "")
    compiled = count_compiles(monkeypatch)
    make_env(name).close()
    assert len(compiled) == 1, compiled


@pytest.mark.parametrize("fixture", ["lift_env", "stack_env"])
def test_resting_cube_rotation_is_measured_exactly(fixture, request):
    """A yaw set between two steps is measured to 1e-4 rad; the cubes then lying still for
    the rest of the episode add below 1e-4 rad."""
    env = request.getfixturevalue(fixture)
    backend = env.backend
    joint = backend._objects[0].joints[0]
    sim = backend._env.sim

    def set_orientation(q: np.ndarray) -> None:
        position = sim.data.get_joint_qpos(joint)[:3]
        sim.data.set_joint_qpos(joint, np.concatenate([position, q]))
        sim.forward()

    rotation = still_rotation_after_yaw(env, set_orientation)
    assert rotation[0] == pytest.approx(YAW, abs=1e-4)
    assert rotation[1:].sum() < 1e-4, rotation[1:].sum()


@pytest.mark.parametrize(
    ("action", "message"),
    [(np.zeros(3), "shape"), (np.zeros(7), "shape"), (np.array([0.0, np.nan, 0, 0]), "NaN")],
)
def test_bad_actions_raise(lift_env, action, message):
    lift_env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=message):
        lift_env.step(action)


def test_envs_left_open_exit_cleanly():
    """The render contexts of envs never closed (one dropped, one alive at exit) are freed
    before EGL is torn down: no `GLContext.__del__` traceback at interpreter exit."""
    code = (
        "import gc; from focus.envs import make_env;"
        "dropped = make_env('rs_stack'); dropped.reset(); del dropped; gc.collect();"
        "env = make_env('rs_lift'); env.reset()"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Traceback" not in result.stderr and "Exception ignored" not in result.stderr

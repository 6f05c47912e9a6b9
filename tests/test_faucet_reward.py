"""The shaped TurnFaucet reward's terms against closed-form values, and its geometry."""

import math

import numpy as np
import pytest
import torch

from focus.envs.config import load_env_config
from focus.envs.faucet_reward import FaucetReward, min_distance, transform
from focus.errors import ConfigError


@pytest.fixture
def reward() -> FaucetReward:
    reward = load_env_config("ms_faucet").sim.dense_reward
    assert reward is not None
    return reward


def test_terms_match_closed_form(reward):
    distance = torch.tensor([0.0, 0.1, 0.1, 0.2])
    to_go = torch.tensor([1.0, 0.5, -0.1, 0.3])
    previous = torch.tensor([1.0, 0.6, 0.0, 0.2])
    success = torch.tensor([False, False, True, False])
    got = reward(distance, to_go, previous, success)
    expected = [
        1 + 3 * (1 - math.tanh(2.0)),  # touching, no progress
        (1 - math.tanh(0.5)) + 3 * (1 - math.tanh(1.0)) + 5 * math.tanh(0.2),  # turning on
        10.0,  # past the target
        (1 - math.tanh(1.0)) + 3 * (1 - math.tanh(0.6)) - 5 * math.tanh(0.2),  # turning back
    ]
    assert got.tolist() == pytest.approx(expected, rel=1e-6)


def test_past_the_target_growing_is_progress(reward):
    """Beyond the target (angle left < 0) the turn term is at its maximum and turning further
    (the angle left falling further below 0) is rewarded as progress."""
    to_go, previous = torch.tensor([-0.2]), torch.tensor([-0.1])
    got = reward(torch.zeros(1), to_go, previous, torch.tensor([False]))
    assert float(got) == pytest.approx(1 + 3 + 5 * math.tanh(-0.2))


def test_point_geometry_against_numpy():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(50, 3))
    angle = 0.7
    matrix = np.eye(4)
    matrix[:3, :3] = [
        [math.cos(angle), -math.sin(angle), 0],
        [math.sin(angle), math.cos(angle), 0],
        [0, 0, 1],
    ]
    matrix[:3, 3] = [0.1, -0.2, 0.3]
    moved = transform(torch.tensor(points), torch.tensor(matrix)[None])
    expected = points @ matrix[:3, :3].T + matrix[:3, 3]
    assert np.allclose(moved[0].numpy(), expected)
    other = rng.normal(size=(30, 3))
    brute = np.linalg.norm(expected[:, None] - other[None], axis=-1).min()
    assert float(min_distance(moved, torch.tensor(other)[None])[0]) == pytest.approx(brute)


def test_dense_reward_keys_are_checked():
    with pytest.raises(ConfigError, match=r"dense_reward\.reach_scal'; known: \['angle_scale"):
        load_env_config("ms_faucet", {"dense_reward": {"reach_scal": 5.0}})

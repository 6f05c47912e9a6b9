"""Chunked particle-based entropy against brute force, its growth, and its memory bound."""

import subprocess
import sys

import pytest
import torch

from focus.agents.actor_critic import lambda_returns
from focus.agents.entropy import chunk_rows, pbe_reward, pbe_reward_bruteforce


@pytest.mark.parametrize("k", [1, 5, 12, 30])
def test_chunked_equals_bruteforce(k):
    torch.manual_seed(k)
    points = torch.randn(700, 33)
    # A budget so small that the computation runs in many chunks.
    assert chunk_rows(700, 1) < 700
    torch.testing.assert_close(pbe_reward(points, k, budget_mb=1), pbe_reward_bruteforce(points, k))


def test_closed_form_on_a_line():
    points = torch.tensor([[0.0], [1.0], [3.0]])
    # k = 2: itself (0) and the nearest other point.
    expected = torch.log1p(torch.tensor([0.5, 0.5, 1.0]))
    torch.testing.assert_close(pbe_reward(points, 2, budget_mb=1), expected)


def test_reward_grows_when_points_spread():
    torch.manual_seed(0)
    points = torch.randn(512, 16)
    assert pbe_reward(3 * points, 12, 8).mean() > pbe_reward(points, 12, 8).mean()


@pytest.mark.slow
def test_memory_stays_far_below_a_full_distance_matrix():
    """M = 16,384 points: an M x M float32 matrix is 1 GiB; the chunked version must stay
    within 256 MB of extra resident memory."""
    code = """
import resource, torch
from focus.agents.entropy import pbe_reward
torch.set_num_threads(2)
points = torch.randn(16384, 64)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
rewards = pbe_reward(points, 30, budget_mb=64)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
assert rewards.shape == (16384,)
print((after - before) / 1024)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    extra_mb = float(result.stdout.strip().splitlines()[-1])
    assert extra_mb < 256, f"{extra_mb:.0f} MB extra"


def test_lambda_returns_closed_forms():
    reward = torch.tensor([[0.0], [1.0], [2.0], [3.0]])
    value = torch.tensor([[10.0], [20.0], [30.0], [40.0]])
    g = 0.9
    one_step = lambda_returns(reward, value, g, 0.0)
    torch.testing.assert_close(one_step[:, 0], torch.tensor([1 + g * 20, 2 + g * 30, 3 + g * 40]))
    monte_carlo = lambda_returns(reward, value, g, 1.0)
    assert monte_carlo[0, 0].item() == pytest.approx(1 + g * 2 + g**2 * 3 + g**3 * 40)

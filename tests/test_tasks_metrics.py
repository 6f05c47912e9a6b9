"""Placement areas, sparse rewards and episode metrics against hand-computed values."""

import math

import numpy as np
import pytest

from focus.envs.config import Areas, load_env_config
from focus.envs.metrics import EpisodeMetrics, quaternion_chord, rotation_angle
from focus.envs.tasks import area_flags, sparse_rewards

RS = Areas(lo=0.25, hi=0.4, up_lo=0.05, left_side="positive_y")
OURS = load_env_config("rs_lift", {"tasks": {"push": "right"}})
AUTHORS = load_env_config(
    "rs_lift",
    {
        "areas": {"left_side": "negative_y"},
        "metrics": {"contact": "per_frame", "placements": "per_frame", "angle": "chord"},
    },
)


@pytest.mark.parametrize(
    ("position", "expected"),
    [
        ((0.0, 0.0, 0.02), set()),
        ((0.0, -0.3, 0.02), {"right"}),
        ((0.0, 0.3, 0.02), {"left"}),
        ((0.3, 0.0, 0.02), {"far"}),
        ((-0.3, 0.0, 0.02), {"close"}),
        ((0.0, 0.0, 0.06), {"up"}),
        ((0.0, -0.45, 0.02), set()),  # beyond hi
        ((0.3, 0.3, 0.1), {"far", "left", "up"}),
        ((0.0, 0.0, 0.45), set()),  # above hi
    ],
)
def test_area_flags(position, expected):
    flags = area_flags(np.array(position), RS)
    assert {k for k, v in flags.items() if v} == expected


def test_sparse_rewards_push_lift_turn():
    flags = area_flags(np.array([0.0, -0.3, 0.1]), RS)
    tasks = {"push": "right", "lift": "up"}
    assert sparse_rewards(tasks, flags, grasped=False, success=False) == {"push": 1.0, "lift": 0.0}
    assert sparse_rewards(tasks, flags, grasped=True, success=False) == {"push": 1.0, "lift": 1.0}
    assert sparse_rewards({"turn": "success"}, flags, False, True) == {"turn": 1.0}


def test_rotation_angle_closed_form():
    theta = 0.7
    q1 = np.array([[1.0, 0.0, 0.0, 0.0]])
    q2 = np.array([[math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)]])
    assert rotation_angle(q1, q2)[0] == pytest.approx(theta)
    assert rotation_angle(q2, -q2)[0] == pytest.approx(0.0, abs=1e-6)


def test_rotation_angle_near_zero_and_off_unit_length():
    """Tiny rotations keep their size; float32 quaternions a little off unit length (as
    ManiSkill reports them) give no rotation when identical and their true angle otherwise."""
    yaw = np.linspace(0.0, math.pi, 201)
    q = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], axis=-1)
    q32 = q.astype(np.float32)
    assert np.linalg.norm(q32.astype(np.float64), axis=-1).min() < 1.0  # arccos's bad case
    np.testing.assert_array_equal(rotation_angle(q32, q32), 0.0)
    identity = np.array([[1.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(rotation_angle(identity, q32), yaw, atol=1e-6)
    np.testing.assert_allclose(rotation_angle(1.5 * identity, -0.5 * q), yaw, atol=1e-12)
    tiny = np.array([[math.cos(5e-7), 0.0, math.sin(5e-7), 0.0]])
    assert rotation_angle(identity, tiny)[0] == pytest.approx(1e-6, rel=1e-9)


def _info(pos, contact=False, areas=(), sparse=0.0, angle=0.0, quat=(1.0, 0, 0, 0), task="push"):
    flags = {a: a in areas for a in ("up", "far", "close", "left", "right")}
    return {
        "object_pos": np.array([pos], dtype=float),
        "object_quat": np.array([quat], dtype=float),
        "contact": contact,
        "joint_angle": angle,
        "areas": flags,
        "sparse": {task: sparse},
    }


def _trajectory(config):
    """Four agent steps: two in contact, the cube pushed to y = -0.3 (our right, the
    authors' left) for three of them, and turned 0.2 rad about z on the last."""
    turned = (math.cos(0.1), 0.0, 0.0, math.sin(0.1))
    m = EpisodeMetrics(config, movable=True)
    m.reset(_info((0.0, 0.0, 0.0)))
    m.step(_info((0.0, -0.1, 0.0), contact=True))
    m.step(_info((0.0, -0.3, 0.0), contact=True, sparse=1.0))
    m.step(_info((0.0, -0.3, 0.0), sparse=1.0))
    m.step(_info((0.0, -0.3, 0.0), quat=turned))
    return m.row()


def test_episode_metrics_scripted_trajectory():
    row = _trajectory(OURS)
    assert row["contact"] == pytest.approx(0.5)
    assert row["pos_disp"] == pytest.approx(0.3)
    assert row["ang_disp"] == pytest.approx(0.2)
    assert row["place_right"] == 3 and row["place_left"] == 0 and row["place_up"] == 0
    assert row["sparse_push"] == 2 and row["sparse_found_push"] == 1.0


def test_episode_metrics_hold_both_definitions():
    """Four agent steps of 2 frames: contact 2 / 4 steps (ours) or 2 / 8 frames (theirs);
    3 steps at y = -0.3: our right, their left, 3 / 8 per frame; a 0.2 rad turn: chord
    2 sin(0.05). The plain columns follow the config."""
    ours, authors = _trajectory(OURS), _trajectory(AUTHORS)
    for row in (ours, authors):
        assert row["contact_ours"] == pytest.approx(0.5)
        assert row["contact_authors"] == pytest.approx(0.25)
        assert row["place_right_ours"] == 3 and row["place_left_ours"] == 0
        assert row["place_left_authors"] == pytest.approx(3 / 8)
        assert row["place_right_authors"] == 0
        assert row["ang_disp_ours"] == pytest.approx(0.2)
        assert row["ang_disp_authors"] == pytest.approx(2 * math.sin(0.05))
    assert authors["contact"] == pytest.approx(0.25)
    assert authors["place_left"] == pytest.approx(3 / 8) and authors["place_right"] == 0
    assert authors["ang_disp"] == pytest.approx(2 * math.sin(0.05))


def test_quaternion_chord_is_about_half_the_angle():
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    for angle in (1e-3, 0.1, 1.0):
        q = np.array([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])
        assert quaternion_chord(identity, q) == pytest.approx(2 * math.sin(angle / 4))
        assert quaternion_chord(identity, -q) == pytest.approx(2 * math.sin(angle / 4))
    # Off unit length (ManiSkill's float32 quaternions): normalised first.
    q = 1.01 * np.array([math.cos(0.05), math.sin(0.05), 0.0, 0.0])
    assert quaternion_chord(identity, q) == pytest.approx(2 * math.sin(0.025))


def test_left_side_mirrors_the_areas():
    assert area_flags(np.array([0.0, 0.3, 0.02]), RS, "negative_y")["right"]
    assert area_flags(np.array([0.0, -0.3, 0.02]), RS, "negative_y")["left"]


def test_episode_metrics_faucet_uses_joint_angle():
    m = EpisodeMetrics(load_env_config("ms_faucet"), movable=False)
    m.reset(_info((0, 0, 0), angle=0.0, task="turn"))
    m.step(_info((0, 0, 0), angle=0.3, task="turn"))
    m.step(_info((0, 0, 0), angle=0.1, task="turn"))
    row = m.row()
    assert row["ang_disp"] == pytest.approx(0.5) and row["ang_disp_authors"] == pytest.approx(0.5)
    assert math.isnan(row["pos_disp"]) and math.isnan(row["place_far"])
    assert row["sparse_found_turn"] == 0.0


def test_step_before_reset_is_an_error():
    with pytest.raises(RuntimeError):
        EpisodeMetrics(OURS, movable=True).step(_info((0, 0, 0)))

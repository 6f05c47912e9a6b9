"""Env names, overrides and config errors (no simulator needed)."""

import pytest

from focus.envs import env_names, make_env
from focus.envs.config import load_env_config
from focus.errors import ConfigError, UnknownEnvError

ALL_ENVS = ["rs_lift", "rs_stack", "ms_faucet", "ms_banana", "ms_can"]


def test_env_names():
    assert env_names() == ALL_ENVS


def test_unknown_env_lists_valid_names():
    with pytest.raises(UnknownEnvError) as err:
        make_env("rs_lfit")
    for name in ALL_ENVS:
        assert name in str(err.value)


def test_paper_defaults():
    lift = load_env_config("rs_lift")
    assert (lift.image_size, lift.action_repeat, lift.episode_steps) == (64, 2, 125)
    assert (lift.areas.lo, lift.areas.hi, lift.areas.up_lo) == (0.25, 0.4, 0.05)
    can = load_env_config("ms_can")
    assert (can.areas.lo, can.areas.hi, can.areas.up_lo) == (0.4, 0.5, 0.1)
    assert load_env_config("ms_faucet").sim.model_id == "5007"
    assert load_env_config("rs_stack").objects == ("cubeA", "cubeB")


def test_overrides_apply_and_unknown_keys_fail():
    assert load_env_config("rs_lift", {"episode_steps": 10}).episode_steps == 10
    assert load_env_config("rs_lift", {"areas": {"lo": 0.2}}).areas.lo == 0.2
    with pytest.raises(ConfigError, match="episode_stpes"):
        load_env_config("rs_lift", {"episode_stpes": 10})
    with pytest.raises(ConfigError, match="episode_steps"):
        load_env_config("rs_lift", {"episode_steps": -1})


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"preset": "huge"}, "probe.preset must be one of paper, medium, small"),
        ({"context": 16}, "probe.context must lie in 1..episode_steps-1"),
        ({"updates": 0}, "'probe.updates' must be >= 1, got 0"),
        ({"eval_every": 7}, "probe.eval_every must not exceed updates"),
        ({"action_noise": -0.1}, "'probe.action_noise' must be >= 0 and <= 1, got -0.1"),
        ({"moved_angle": 0.0}, "'probe.moved_angle' must be > 0, got 0.0"),
    ],
)
def test_probe_settings_are_range_checked(override, message):
    from focus.runner.config import load_run_config

    with pytest.raises(ConfigError, match=message):
        load_run_config("ci", {"probe": override})


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"context": 16}, "offline.context must lie in 1..window-1"),
        ({"checkpoint_every": 0}, "'offline.checkpoint_every' must be >= 1, got 0"),
        ({"moved_pixels": -1.0}, "'offline.moved_pixels' must be > 0, got -1.0"),
        ({"record": {"image_size": 8}}, "'offline.record.image_size' must be >= 16, got 8"),
        ({"preset": "huge"}, "offline.preset must be one of paper, medium, small"),
    ],
)
def test_offline_settings_are_range_checked(override, message):
    from focus.runner.config import load_run_config

    with pytest.raises(ConfigError, match=message):
        load_run_config("ci", {"offline": override})


@pytest.mark.parametrize(
    ("description", "message"),
    [
        ({"objects": []}, "objects must be a non-empty list"),
        ({"format": "hdf5"}, "'format' must be one of"),
        ({"colour": {"threshold": -1}}, "'colour.threshold' must be > 0, got -1"),
        ({"masks": {"ids": [3]}}, r"masks\.ids needs one distinct label per object"),
        ({"sam2": {"image_size": 32}}, "'sam2.image_size' must be >= 64, got 32"),
    ],
)
def test_recording_descriptions_are_checked(description, message, tmp_path):
    import yaml

    from focus.masks.settings import load_with_sources

    (tmp_path / "recording.yaml").write_text(yaml.safe_dump({"objects": ["a", "b"], **description}))
    with pytest.raises(ConfigError, match=message):
        load_with_sources(tmp_path)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"train_every": 0}, "'train_every' must be >= 1, got 0"),
        ({"checkpoint_every": 0}, "'checkpoint_every' must be >= 1, got 0"),
        ({"eval_episodes": 0}, "'eval_episodes' must be >= 1, got 0"),
        ({"explore": {"frames": 0}}, "'explore.frames' must be >= 1, got 0"),
        ({"seed_frames": -5}, "'seed_frames' must be >= 0, got -5"),
        ({"milestones": [200, -1]}, r"'milestones\[1\]' must be >= 1, got -1"),
        ({"agent_preset": "huge"}, "'agent_preset' must be one of paper, medium, small"),
        ({"train_every": 2.5}, "'train_every' must be int, got 2.5"),
    ],
)
def test_run_settings_are_range_checked(override, message):
    from focus.runner.config import load_run_config

    with pytest.raises(ConfigError, match=message):
        load_run_config("ci", override)


def test_set_may_add_any_env_key_checked_where_the_env_config_loads():
    from focus.envs.config import load_env_config
    from focus.runner.config import load_run_config

    camera = {"lookat": [-0.19, 0.0, 0.86], "distance": 1.26, "azimuth": 180.0, "elevation": -45}
    config = load_run_config("quick", {"env_overrides": {"camera": camera}})
    assert load_env_config("rs_lift", config.env_overrides).sim.camera.distance == 1.26
    ci = load_run_config("ci", {"env_overrides": {"image_size": 32}})
    assert ci.env_overrides == {"episode_steps": 25, "image_size": 32}  # the budget's kept
    typo = load_run_config("quick", {"env_overrides": {"camrea": camera}})
    with pytest.raises(ConfigError, match="unknown config key 'camrea'"):
        load_env_config("rs_lift", typo.env_overrides)


def test_unknown_budget_lists_valid_budgets():
    from focus.runner.config import load_run_config

    valid = "ci, paper, quick, rehearsal, rehearsal_paper, study"
    with pytest.raises(ConfigError, match=rf"^unknown budget 'qiuck'; valid budgets: {valid}$"):
        load_run_config("qiuck")


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"model_opt": {"lr": -1e-3}}, "'model_opt.lr' must be > 0, got -0.001"),
        ({"ac": {"actor_opt": {"lr": float("nan")}}}, "'ac.actor_opt.lr' must be a finite"),
        ({"batch_size": 0}, "'batch_size' must be >= 1, got 0"),
        ({"batch_length": 1}, "'batch_length' must be >= 2, got 1"),
        ({"ac": {"discount": 1.5}}, "'ac.discount' must be > 0 and <= 1, got 1.5"),
        ({"ac": {"min_std": 2.0}}, "'ac.min_std' .* exceeds 'ac.max_std'"),
        ({"exploration": {"k": 0}}, "'exploration.k' must be >= 1, got 0"),
        ({"device": "gpu"}, "'device' must be auto, cpu, cuda or cuda:N"),
        ({"rssm": {"deter": "big"}}, "'rssm.deter' must be int, got 'big'"),
    ],
)
def test_agent_hyperparameters_are_range_checked(override, message):
    from focus.agents import load_agent_config

    with pytest.raises(ConfigError, match=message):
        load_agent_config("focus", "small", override)


def test_env_counts_are_range_checked_and_rounds_must_divide_the_schedules():
    from focus.runner.config import check_rounds, load_run_config

    assert load_run_config("paper").envs.num == 10
    for num in (0, 257):
        with pytest.raises(ConfigError, match=r"'envs\.num' must be >= 1 and <= 256"):
            load_run_config("ci", {"envs": {"num": num}})
    with pytest.raises(ConfigError, match=r"'envs\.overlap' must be bool"):
        load_run_config("ci", {"envs": {"overlap": "yes"}})
    with pytest.raises(ConfigError, match=r"'envs\.eval_workers' must be >= 0 and <= 256"):
        load_run_config("ci", {"envs": {"eval_workers": -1}})
    with pytest.raises(ConfigError, match=r"'envs\.eval_workers' needs envs\.overlap"):
        load_run_config("ci", {"envs": {"overlap": False, "eval_workers": 1}})
    lift = load_env_config("rs_lift")  # 250-frame episodes
    for budget in ("ci", "quick", "paper"):
        config = load_run_config(budget)
        check_rounds(config, load_env_config("rs_lift", config.env_overrides))
    with pytest.raises(ConfigError, match=r"envs.num=3 on rs_lift: eval_every=10000 .* 750"):
        check_rounds(load_run_config("paper", {"envs": {"num": 3}}), lift)
    with pytest.raises(ConfigError, match=r"seed_frames=4002 is not a multiple of 20 frames"):
        check_rounds(load_run_config("paper", {"seed_frames": 4002}), lift)


def test_a_training_job_declares_the_cores_it_keeps_busy():
    """Env workers and the loop; for an agent that learns, the learner thread (overlap) and
    the evaluation workers it opens (at most eval_episodes); the serial loop is one process."""
    from focus.runner.config import load_run_config

    paper = load_run_config("paper")  # 10 env workers, 5 evaluation workers, overlap
    assert (paper.job_cores(learns=True), paper.job_cores(learns=False)) == (17, 11)
    fewer = load_run_config("paper", {"eval_episodes": 2})
    assert fewer.job_cores(learns=True) == 14
    serial = load_run_config("quick", {"envs": {"num": 1, "overlap": False, "eval_workers": 0}})
    assert (serial.job_cores(learns=True), serial.job_cores(learns=False)) == (1, 1)
    lockstep = load_run_config("ci", {"envs": {"num": 2}})  # 2 workers, no threads
    assert lockstep.job_cores(learns=True) == 3


def test_a_node_gets_as_many_evaluation_workers_as_its_cores_leave_room_for():
    """The budget's evaluation workers are the most a job opens: beside the paper's 10 env
    workers, the loop and the learner, a 16-core node has room for 4, a 32-core node for all 5;
    a node too small for even the env workers gets none (and the plan refuses the job)."""
    from focus.runner.config import load_run_config

    paper = load_run_config("paper")
    assert paper.within(32) is paper
    sixteen = paper.within(16)
    assert sixteen.envs.eval_workers == 4 and sixteen.job_cores(learns=True) == 16
    assert sixteen.job_cores(learns=False) == 11  # the control opens no evaluation workers
    assert paper.within(17).envs.eval_workers == 5
    assert paper.within(8).envs.eval_workers == 0 and paper.within(8).job_cores(learns=True) == 12
    serial = load_run_config("quick")
    assert serial.within(1) is serial

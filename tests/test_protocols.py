"""The `code` protocol (config/protocols/code.yaml) against the `text` one: each group of its
values changes what it names and nothing else; object positions from masks against the
simulator's; the authors' actor std; both metric definitions on scripted episodes in the
real simulator; the cameras' view of the placement areas; adaptation's fresh start."""

import json
import math

import numpy as np
import pytest
import torch

from focus.agents import load_agent_config, make_agent
from focus.config import union
from focus.envs import make_env
from focus.envs.check import area_centres, areas_in_view
from focus.envs.config import load_env_config, protocol_overrides
from focus.envs.driver import run_episode
from focus.envs.scripted import Push
from focus.errors import ConfigError, FocusError
from focus.geometry import MaskPositions
from focus.nets.dists import TruncNormalActor
from focus.protocols import load_protocol, protocols
from focus.runner.loop import RunSpec, run_stage

TEXT, CODE = load_protocol("text"), load_protocol("code")


def test_protocols_are_text_first_then_code():
    assert protocols() == ["text", "code"]
    assert TEXT.run == TEXT.agents == TEXT.sizes == TEXT.envs == {}
    with pytest.raises(ConfigError, match="unknown protocol 'paper'; valid protocols: text, code"):
        load_protocol("paper")


def test_a_protocol_naming_an_unknown_key_is_an_error():
    bad = load_protocol("code")
    object.__setattr__(bad, "agents", {"all": {"encoder": {"object_positions": True}}})
    with pytest.raises(ConfigError, match=r"unknown config key 'encoder\.object_positions'"):
        load_agent_config("focus", "small", protocol=bad)
    object.__setattr__(bad, "agents", {"focsu": {}})
    with pytest.raises(ConfigError, match="agents keys must be `all` or agent names"):
        load_agent_config("focus", "small", protocol=bad)


def _spaces(env_name: str):
    env = make_env(env_name, episode_steps=2)
    spaces = env.observation_space, env.action_space
    env.close()
    return spaces


def _parameters(agent) -> dict[str, tuple[int, ...]]:
    named = {f"wm.{k}": tuple(v.shape) for k, v in agent.wm.named_parameters()}
    named |= {f"task.{k}": tuple(v.shape) for k, v in agent.task.named_parameters()}
    return named


@pytest.fixture(scope="module")
def stack_spaces():
    return _spaces("rs_stack")


@pytest.mark.parametrize(
    ("agent", "overrides", "changed"),
    [
        # A1: the encoder's MLP input grows by N x 3 (two cubes: 6), nothing else.
        ("dreamer", {"object_pos": {"encoder": True}}, {"wm.encoder.mlp.0.weight"}),
        # B1: the proprio head's output grows by 6.
        (
            "dreamer",
            {"object_pos": {"decoder": True}},
            {"wm.proprio_head.4.weight", "wm.proprio_head.4.bias"},
        ),
        # A4: the CNN's input and the decoder's output lose the depth channel.
        (
            "dreamer",
            {"depth": False},
            {
                "wm.encoder.cnn.net.0.weight",
                "wm.decoder.net.net.6.weight",
                "wm.decoder.net.net.6.bias",
            },
        ),
        (
            "focus",
            {"depth": False},
            {
                "wm.encoder.cnn.net.0.weight",
                "wm.decoder.net.net.6.weight",
                "wm.decoder.net.net.6.bias",
            },
        ),
        # B2: FOCUS gains its position head, nothing else changes shape.
        ("focus", {"object_pos": {"object_heads": True}}, {"wm.decoder.position_head"}),
        # C2: no linear layer before the object decoder (latent = 32 x depth: the extractor's
        # output layer grows to it).
        (
            "focus",
            {"objects": {"decoder_linear": False, "latent": 256}},
            {"wm.decoder.extractor.4", "wm.decoder.net.linear"},
        ),
        # G1 and C1: no parameter changes shape (the std transform and the activation).
        ("dreamer", {"ac": {"std_form": "softplus_sigmoid", "max_std": 2.0}}, set()),
        ("focus", {"objects": {"extractor_act": "relu"}}, set()),
    ],
)
def test_each_group_of_code_values_changes_what_it_names(stack_spaces, agent, overrides, changed):
    obs_space, act_space = stack_spaces
    text = _parameters(make_agent(agent, obs_space, act_space, load_agent_config(agent, "small")))
    cfg = load_agent_config(agent, "small", overrides)
    other = _parameters(make_agent(agent, obs_space, act_space, cfg))
    differing = {k for k in text.keys() | other.keys() if text.get(k) != other.get(k)}
    prefixes = {name for name in changed if not name.endswith(("weight", "bias"))}
    exact = changed - prefixes
    assert {k for k in differing if not k.startswith(tuple(prefixes))} == exact
    for prefix in prefixes:
        assert any(k.startswith(prefix) for k in differing), prefix


def _batch(rng: np.random.Generator, objects: int, proprio: int) -> dict[str, np.ndarray]:
    b, t = 2, 4
    return {
        "rgb": rng.integers(0, 256, (b, t, 64, 64, 3), dtype=np.uint8),
        "depth": rng.uniform(0.5, 2.0, (b, t, 64, 64, 1)).astype(np.float32),
        "segmentation": rng.integers(0, objects + 1, (b, t, 64, 64), dtype=np.uint8),
        "proprio": rng.standard_normal((b, t, proprio)).astype(np.float32),
        "object_pos": rng.uniform(-0.3, 0.3, (b, t, objects, 3)).astype(np.float32),
        "action": rng.uniform(-1, 1, (b, t, 4)).astype(np.float32),
        "reward": np.zeros((b, t), np.float32),
        "is_first": np.eye(t, dtype=bool)[None, 0].repeat(b, 0),
    }


def _losses(agent_name: str, spaces, overrides: dict, batch: dict) -> dict[str, float]:
    torch.manual_seed(0)
    cfg = load_agent_config(agent_name, "small", {"batch_size": 2, "batch_length": 4, **overrides})
    agent = make_agent(agent_name, *spaces, cfg)
    data = agent.batch_tensors({k: batch[k] for k in agent.batch_keys})
    with torch.no_grad():
        return {k: float(v) for k, v in agent.wm.loss(data).metrics.items()}


def test_positions_reach_only_the_losses_that_read_them(stack_spaces):
    """On one fixed batch: moving the objects' positions changes no loss of the text model,
    and only the position loss (and the total) of a FOCUS model whose heads predict them but
    whose encoder does not read them."""
    rng = np.random.default_rng(0)
    batch = _batch(rng, 2, stack_spaces[0]["proprio"].shape[0])
    moved = {**batch, "object_pos": batch["object_pos"] + 1.0}
    for agent in ("focus", "dreamer"):
        assert _losses(agent, stack_spaces, {}, batch) == _losses(agent, stack_spaces, {}, moved)
    heads = {"object_pos": {"object_heads": True}}
    before = _losses("focus", stack_spaces, heads, batch)
    after = _losses("focus", stack_spaces, heads, moved)
    assert {k for k in before if before[k] != after[k]} == {"object_pos_loss", "model_loss"}
    scale = load_agent_config("focus", "small").loss.object_pos
    change = after["object_pos_loss"] - before["object_pos_loss"]
    assert change != 0
    # model_loss is a float32 sum: each of the two is within one unit in the last place.
    ulp = float(np.spacing(np.float32(before["model_loss"])))
    assert after["model_loss"] - before["model_loss"] == pytest.approx(scale * change, abs=2 * ulp)


def test_a_fresh_actors_std_stays_in_the_authors_range(stack_spaces):
    """Under `code`, std = 2 sigmoid(softplus(x) / 2) + 0.1 lies in [1.1, 2.1) for a fresh
    actor's outputs and for extreme raw inputs; under `text` in [0.1, 1.0]."""
    obs_space, act_space = stack_spaces
    cfg = load_agent_config("focus", "small", protocol=CODE)
    agent = make_agent("focus", obs_space, act_space, cfg)
    ac = cfg.ac
    features = torch.randn(256, agent.wm.rssm.feature_dim) * 10
    for actor in (agent.task, agent.expl):
        std = actor.policy(features).normal.scale.detach()
        assert float(std.min()) >= 1.1 and float(std.max()) < 2.1
    raw = torch.tensor([[0.0, -1e4], [0.0, 0.0], [0.0, 1e4]])
    std = TruncNormalActor.from_raw(raw, ac.min_std, ac.max_std, ac.std_form).normal.scale
    middle = 2 / (1 + math.exp(-math.log(2) / 2)) + 0.1  # softplus(0) = log 2
    assert std[:, 0].tolist() == pytest.approx([1.1, middle, 2.1], abs=1e-6)
    text = load_agent_config("focus", "small").ac
    std = TruncNormalActor.from_raw(raw, text.min_std, text.max_std, text.std_form).normal.scale
    assert float(std.min()) >= 0.1 and float(std.max()) <= 1.0


def _surface_bound(env, half_size: float) -> float:
    """How far a mask's centroid point may lie from the cube's centre: any point of the cube
    is within sqrt(3) h of it, and the centroid pixel (rounded down) is up to one pixel's
    diagonal from the true centroid: at the cube's depth a pixel spans depth / f metres."""
    camera = env.backend.camera()
    depth = camera.project(np.zeros(3))[2]
    return math.sqrt(3) * half_size + math.sqrt(2) * depth / camera.fx


@pytest.mark.parametrize("name", ["rs_lift", "rs_stack"])
def test_positions_from_masks_are_the_visible_cubes_surface(name):
    """The masks source gives, for every visible cube, a point within the bound of
    `_surface_bound` of the simulator's position (both protocols' cameras); measured here:
    2.5 to 3.5 cm under `text`, against bounds of 4.7 and 5.5 cm."""
    for overrides in ({}, protocol_overrides(CODE, name)):
        env = make_env(name, **union(overrides, {"object_pos": {"source": "masks"}}))
        obs, info = env.reset(seed=3)
        half = env.config.sim.cube_half_size or 0.025  # robosuite's: at most 2.5 cm
        error = np.linalg.norm(obs["object_pos"] - info["object_pos"], axis=-1)
        print(
            name, overrides.get("camera", "text camera"), "errors (cm):", np.round(100 * error, 2)
        )
        assert (error < _surface_bound(env, half)).all(), error
        env.close()


def test_a_hidden_object_keeps_its_last_position():
    env = make_env("rs_stack", object_pos={"source": "masks", "visible": 0.4})
    obs, _ = env.reset(seed=0)
    camera = env.backend.camera()
    tracker = MaskPositions(2, 0.4)
    seen = tracker.update(obs["segmentation"], obs["depth"], camera)
    hidden = obs["segmentation"].copy()
    rows, cols = np.nonzero(hidden == 0)
    hidden[rows[: int(0.7 * len(rows))], cols[: int(0.7 * len(rows))]] = 2  # 30% left: hidden
    shifted = np.roll(obs["depth"], 5, axis=1)  # another depth there would move a new estimate
    kept = tracker.update(hidden, shifted, camera)
    assert (kept[0] == seen[0]).all()
    assert not (kept[1] == seen[1]).all()  # cube B is updated, with the shifted depth
    env.close()


def test_offline_positions_match_the_simulators_on_the_recorded_stack_data(stack_recording):
    """The recorded dataset's camera model, its true masks and depth, through the offline
    path's `episode_positions` at the model's 64 x 64, against the simulator's positions:
    within the surface bound wherever the object is visible."""
    from focus.offline.dataset import camera_of, episode_positions
    from focus.offline.record import TRUTH_POSITIONS
    from focus.recordings.episodes import load_recording, open_reader, resize_frames

    recording = load_recording(stack_recording)
    camera = camera_of(recording, 64)
    reader = open_reader(stack_recording, recording)
    truth = np.load(stack_recording / "truth" / TRUTH_POSITIONS)
    bound = math.sqrt(3) * 0.025 + math.sqrt(2) * 0.8 / camera.fx
    try:
        for name in list(reader.episodes)[:2]:
            episode = reader.read(name, 64)
            labels = np.load(stack_recording / "truth" / f"{name}.npz")["labels"]
            labels = resize_frames(labels, 64, smooth=False)
            positions = episode_positions(episode, labels, camera, 2, 0.4)
            for i in range(2):
                pixels = (labels == i).sum((1, 2))
                visible = pixels > 0.4 * pixels.max()  # where the tracker updates
                error = np.linalg.norm(positions[visible, i] - truth[name][visible, i], axis=-1)
                assert error.max() < bound, (name, i, error.max())
    finally:
        reader.close()


def test_the_offline_path_under_code_needs_a_camera(stack_recording, tmp_path):
    import shutil

    import yaml

    from focus.offline.train import run_offline
    from focus.runner.config import load_run_config

    copy = tmp_path / "copy"
    shutil.copytree(stack_recording, copy)
    description = yaml.safe_load((copy / "recording.yaml").read_text())
    description["camera_model"] = None
    (copy / "recording.yaml").write_text(yaml.safe_dump(description))
    # The session's recording holds tests/test_offline.py's colour masks if it ran first here
    (copy / "masks" / "colour").mkdir(parents=True, exist_ok=True)
    (copy / "masks" / "colour" / "masks.json").write_text("{}")
    offline = load_run_config("ci").offline
    with pytest.raises(FocusError, match=r"recording\.yaml needs camera_model and depth: true"):
        run_offline(copy, "colour", tmp_path / "out", offline, 0, 1, protocol=CODE)
    assert not (tmp_path / "out").exists()


def test_metric_definitions_on_a_scripted_push_in_robosuite():
    """A scripted push of the Lift cube to our right (y < 0): the authors' contact is ours
    halved (per frame, 2 frames a step), their left is our right, their chord about half our
    angle; the plain columns follow each protocol's config."""
    rows = {}
    for protocol, overrides in (("text", {}), ("code", protocol_overrides(CODE, "rs_lift"))):
        env = make_env("rs_lift", **overrides)
        push = Push(direction=(0.0, -1.0), goal=-0.3)
        rows[protocol] = run_episode(env, 0, lambda obs, info, push=push: push(info))
        env.close()
    for row in rows.values():
        assert row["contact_ours"] > 0.1
        assert row["contact_authors"] == pytest.approx(row["contact_ours"] / 2)
        frames = 2 * row["steps"]
        assert row["place_right_ours"] == pytest.approx(row["place_left_authors"] * frames)
        assert row["place_left_ours"] == pytest.approx(row["place_right_authors"] * frames)
        assert row["ang_disp_authors"] == pytest.approx(row["ang_disp_ours"] / 2, rel=0.02)
    text, code = rows["text"], rows["code"]
    assert text["place_right"] > 0 and text["place_right"] == text["place_right_ours"]
    assert code["place_left"] == code["place_left_authors"] > 0
    assert code["contact"] == code["contact_authors"] and text["contact"] == text["contact_ours"]
    assert code["ang_disp"] == code["ang_disp_authors"]


@pytest.mark.parametrize("name", ["rs_lift", "rs_stack"])
def test_the_code_camera_sees_the_placement_areas_the_text_camera_hides(name):
    """Under `code` the up, close, left and right centres project inside the image (far lies
    just beyond the view); under `text` the left and right centres do not (printed)."""
    for protocol in ("text", "code"):
        env = make_env(name, **protocol_overrides(load_protocol(protocol), name))
        _, info = env.reset(seed=0)
        seen = areas_in_view(env, info)
        print(name, protocol, {a: bool(v) for a, v in seen.items()}, area_centres(env, info))
        if protocol == "code":
            assert {a for a, v in seen.items() if v} == {"up", "close", "left", "right"}
        else:
            assert not seen["left"] and not seen["right"] and seen["close"]
        env.close()


def test_adaptation_under_code_starts_fresh_with_a_seed_phase(tmp_path):
    """A code-protocol adaptation shorter than its seed phase: no update, its replay only
    its own episodes, its reward head the fresh agent's initial one (not the explorer's)
    and its optimisers without moments."""
    from focus.files import checkpoint

    explored = tmp_path / "explore"
    run_stage(RunSpec("explore", "rs_lift", "dreamer", 0, explored, "ci", protocol="code"))
    overrides = {"adapt": {"frames": 100}, "seed_frames": 100}
    adapted = tmp_path / "adapt"
    summary = run_stage(
        RunSpec(
            "adapt",
            "rs_lift",
            "dreamer",
            0,
            adapted,
            "ci",
            source=explored,
            run_overrides=overrides,
            protocol="code",
        )
    )
    assert summary["updates"] == 0 and summary["protocol"] == "code"
    assert len(list((adapted / "replay").glob("ep_*"))) == summary["episodes"] == 2
    source = checkpoint.load_latest(explored / "checkpoints")["agent"]
    state = checkpoint.load_latest(adapted / "checkpoints")["agent"]
    head = [k for k in state["wm"] if k.startswith("reward_head.")]
    hidden = [k for k in head if k.startswith("reward_head.0.")]
    assert all(not torch.equal(state["wm"][k], source["wm"][k]) for k in hidden)
    assert all(torch.equal(state["wm"][k], source["wm"][k]) for k in state["wm"] if k not in head)
    assert state["model_opt"]["state"] == {} and source["model_opt"]["state"] != {}
    # Under text, adapting this exploration run is refused: it was explored under code.
    with pytest.raises(FocusError, match="explored under the code protocol"):
        run_stage(RunSpec("adapt", "rs_lift", "dreamer", 0, tmp_path / "t", "ci", source=explored))
    assert json.loads((adapted / "summary.json").read_text())["protocol"] == "code"


@pytest.mark.parametrize("agent", ["focus", "dreamer", "p2e", "apt", "random"])
def test_explore_under_code_runs_every_agent(agent, tmp_path):
    overrides = {"explore": {"frames": 100}, "seed_frames": 50, "train_every": 10}
    overrides["envs"] = {"num": 1, "overlap": False, "eval_workers": 0}  # the serial loop
    summary = run_stage(
        RunSpec(
            "explore",
            "rs_stack",
            agent,
            0,
            tmp_path,
            "ci",
            run_overrides=overrides,
            protocol="code",
        )
    )
    assert summary["frames"] == 100 and summary["protocol"] == "code"
    assert (
        summary["metrics"]
        == "contact per_frame, placements per_frame, angle chord, left negative_y"
    )
    if agent != "random":
        assert summary["updates"] > 0
    env_config = load_env_config("rs_stack", protocol_overrides(CODE, "rs_stack"))
    assert env_config.spawn_yaw == (150.0, 71.0) and env_config.sim.cube_half_size == 0.025

"""Recorded robot episodes without a simulator: both readers on small generated files (every
bad-file case), prompts, given masks scored against a truth, the colour tracker through an
occlusion, and the import that never leaves half a dataset."""

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from focus.cli import main
from focus.errors import FocusError
from focus.recordings.episodes import RecordingError, load_recording, open_reader

H, W = 20, 24  # not square: the readers resize to any size


def _arrays(length: int, seed: int, action_dim: int = 4) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    labels = np.zeros((length, H, W), np.uint8)  # the data's own labels: 0 table, 5 and 9 cubes
    labels[:, 2:6, 3:7], labels[:, 10:15, 12:18] = 5, 9
    return {
        "rgb": rng.integers(0, 256, (length, H, W, 3), dtype=np.uint8),
        "depth": rng.uniform(0.5, 1.5, (length, H, W)).astype(np.float32),
        "eef": rng.normal(size=(length, 3)).astype(np.float32),
        "grip": rng.normal(size=length).astype(np.float64),
        "action": rng.uniform(-1, 1, (length, action_dim)).astype(np.float32),
        "seg": labels,
    }


def _describe(directory: Path, **keys) -> None:
    description = {
        "objects": ["red", "green"],
        "proprio_keys": ["eef", "grip"],
        "masks": {"key": "seg", "ids": [5, 9]},
        **keys,
    }
    (directory / "recording.yaml").write_text(yaml.safe_dump(description))


def _robomimic(directory: Path, episodes: dict[str, dict[str, np.ndarray]], drop=()) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    with h5py.File(directory / "episodes.hdf5", "w") as f:
        for name, a in episodes.items():
            group = f.create_group(f"data/{name}")
            arrays = {
                "obs/agentview_image": a["rgb"],
                "obs/agentview_depth": a["depth"],
                "obs/eef": a["eef"],
                "obs/grip": a["grip"],
                "obs/seg": a["seg"],
                "actions": a["action"],
            }
            for key, value in arrays.items():
                if f"{name}/{key}" not in drop:
                    group.create_dataset(key, data=value)
    _describe(directory)


def _npz(directory: Path, episodes: dict[str, dict[str, np.ndarray]]) -> None:
    (directory / "episodes").mkdir(parents=True, exist_ok=True)
    for name, a in episodes.items():
        proprio = np.concatenate([a["eef"], a["grip"][:, None]], 1)
        np.savez(
            directory / "episodes" / f"{name}.npz",
            rgb=a["rgb"],
            depth=a["depth"],
            proprio=proprio,
            action=a["action"],
            seg=a["seg"],
        )
    _describe(directory, format="npz", path="episodes")


def _reader(directory: Path, with_masks: bool = True):
    return open_reader(directory, load_recording(directory), with_masks)


EPISODES = {"demo_10": _arrays(7, 1), "demo_2": _arrays(5, 2), "demo_0": _arrays(6, 0)}


@pytest.mark.parametrize("fmt", ["robomimic", "npz"])
def test_reader_returns_every_array_in_order_and_resized(fmt, tmp_path):
    (_robomimic if fmt == "robomimic" else _npz)(tmp_path, EPISODES)
    reader = _reader(tmp_path)
    assert list(reader.episodes) == ["demo_0", "demo_2", "demo_10"]  # natural order
    assert reader.episodes["demo_10"].length == 7
    assert (reader.episodes["demo_2"].height, reader.episodes["demo_2"].width) == (H, W)
    episode = reader.read("demo_2")
    expected = EPISODES["demo_2"]
    np.testing.assert_array_equal(episode.rgb, expected["rgb"])
    np.testing.assert_array_equal(episode.depth[..., 0], expected["depth"])
    np.testing.assert_allclose(episode.proprio[:, :3], expected["eef"])
    np.testing.assert_allclose(episode.proprio[:, 3], expected["grip"], rtol=1e-6)
    np.testing.assert_array_equal(episode.action, expected["action"])
    assert episode.masks[0, 3, 4] == 0 and episode.masks[0, 12, 14] == 1  # ids 5, 9 -> 0, 1
    assert episode.masks[0, 0, 0] == 2  # background: N
    small = reader.read("demo_2", size=8)
    assert small.rgb.shape == (5, 8, 8, 3) and small.rgb.dtype == np.uint8
    assert small.depth.shape == (5, 8, 8, 1) and small.masks.shape == (5, 8, 8)
    assert set(np.unique(small.masks)) <= {0, 1, 2}  # nearest-neighbour: no blended labels
    assert set(np.unique(small.depth)) <= set(np.unique(expected["depth"]))
    reader.close()


def _error(directory: Path) -> str:
    with pytest.raises(RecordingError) as err:
        _reader(directory)
    return str(err.value)


def test_robomimic_bad_files_get_one_line_naming_the_problem(tmp_path):
    drop = ("demo_2/obs/agentview_depth", "demo_10/actions")
    _robomimic(tmp_path / "missing", EPISODES, drop=drop)
    message = _error(tmp_path / "missing")
    assert "missing keys: data/demo_2/obs/agentview_depth, data/demo_10/actions" in message

    short = {**EPISODES, "demo_2": {**EPISODES["demo_2"], "action": np.zeros((4, 4), "f4")}}
    _robomimic(tmp_path / "lengths", short)
    message = _error(tmp_path / "lengths")
    assert "different lengths in data/demo_2 (" in message and "actions 4" in message
    assert "obs/agentview_image 5" in message and "demo_0" not in message

    wrong = {**EPISODES, "demo_0": {**EPISODES["demo_0"], "rgb": np.zeros((6, H, W), "f4")}}
    _robomimic(tmp_path / "dtype", wrong)
    message = _error(tmp_path / "dtype")
    assert "data/demo_0/obs/agentview_image must be (N, H, W, 3) uint8" in message

    sizes = {**EPISODES, "demo_2": _arrays(5, 2, action_dim=7)}
    _robomimic(tmp_path / "sizes", sizes)
    assert "episodes differ in action size: demo_0 (4,), demo_2 (7,)" in _error(tmp_path / "sizes")

    (tmp_path / "text").mkdir()
    (tmp_path / "text" / "episodes.hdf5").write_text("not hdf5")
    _describe(tmp_path / "text")
    assert "is not a readable HDF5 file" in _error(tmp_path / "text")

    _robomimic(tmp_path / "heldout", {"demo_0": EPISODES["demo_0"]})
    assert "heldout_episodes 1 leaves no training episode among 1" in _error(tmp_path / "heldout")


def test_npz_bad_files_get_one_line_naming_the_problem(tmp_path):
    _npz(tmp_path / "broken", EPISODES)
    (tmp_path / "broken" / "episodes" / "demo_2.npz").write_bytes(b"PK\x03\x04 truncated")
    assert "demo_2.npz is not a readable .npz file" in _error(tmp_path / "broken")

    lengths = {**EPISODES, "demo_0": {**EPISODES["demo_0"], "seg": EPISODES["demo_10"]["seg"]}}
    _npz(tmp_path / "lengths", lengths)
    assert "different lengths in demo_0.npz (" in _error(tmp_path / "lengths")

    _npz(tmp_path / "nomasks", EPISODES)
    _describe(tmp_path / "nomasks", format="npz", path="episodes", masks={"key": "masks"})
    message = _error(tmp_path / "nomasks")
    assert "missing keys: demo_0.npz:masks, demo_2.npz:masks, demo_10.npz:masks" in message
    _describe(tmp_path / "nomasks", format="npz", path="episodes", masks={"key": None})
    with pytest.raises(RecordingError, match=r"names no masks\.key"):
        _reader(tmp_path / "nomasks")
    assert set(_reader(tmp_path / "nomasks", with_masks=False).episodes) == set(EPISODES)


def test_prompts_are_checked_against_every_episode(tmp_path):
    from focus.masks.prompts import load_prompts

    _robomimic(tmp_path, EPISODES)
    recording, episodes = load_recording(tmp_path), _reader(tmp_path).episodes
    good = {"points": [[4.5, 3.5]], "box": [3, 2, 7, 6]}
    prompts = {
        "demo_0": {"frame": 5, "objects": {"red": good, "green": {"box": [12, 10, 18, 15]}}},
        "demo_2": {"frame": 5, "objects": {"red": good, "green": good}},  # 5 frames: 0..4
        "demo_10": {"frame": 0, "objects": {"red": {"points": [[30, 2]]}, "green": {}}},
    }
    (tmp_path / "prompts.json").write_text(json.dumps(prompts))
    with pytest.raises(RecordingError) as err:
        load_prompts(tmp_path, recording, episodes)
    assert "demo_2: frame must lie in 0..4, is 5" in str(err.value)
    assert "demo_10/red: lies outside the 24x20 image" in str(err.value)
    assert "demo_10/green: needs points or a box" in str(err.value)
    prompts["demo_2"]["frame"] = 4
    prompts["demo_10"] = prompts["demo_0"]
    (tmp_path / "prompts.json").write_text(json.dumps(prompts))
    loaded = load_prompts(tmp_path, recording, episodes)
    assert loaded["demo_0"].objects[0].points == ((4.5, 3.5),)
    assert loaded["demo_0"].objects[1].box == (12.0, 10.0, 18.0, 15.0)


def test_given_masks_resume_per_episode_and_score_against_a_truth(tmp_path):
    from focus.masks.files import TRUTH_DIR, mask_dir, save_labels
    from focus.masks.segment import segment_dataset

    _robomimic(tmp_path, EPISODES)
    for name, arrays in EPISODES.items():
        truth = np.where(arrays["seg"] == 5, 0, np.where(arrays["seg"] == 9, 1, 2))
        truth[:, 2:6, 3:5] = 2  # the truth's red object is half as wide: IoU 1/2
        save_labels(tmp_path / TRUTH_DIR / f"{name}.npz", truth)
    masks = mask_dir(tmp_path, "given")
    save_labels(masks / "demo_0.npz", np.full((6, H, W), 2))  # a kept episode is not redone
    summary = segment_dataset(tmp_path, "given")
    assert summary["episodes"] == 3 and summary["frames"] == 18
    red = (4 * 4 * 12) / (18 * H * W)  # demo_0 kept its all-background masks
    assert summary["pixel_share"]["red"] == pytest.approx(red)
    assert summary["iou_vs_truth"]["red"] == pytest.approx((4 * 2 * 12) / (4 * 4 * 12 + 4 * 2 * 6))
    assert summary["iou_vs_truth"]["green"] == pytest.approx(12 / 18)
    _describe(tmp_path, masks={"key": "seg", "ids": [9, 5]})
    with pytest.raises(FocusError, match="holds masks made with other given settings"):
        segment_dataset(tmp_path, "given")


def test_import_is_all_or_nothing_and_cuts_windows(tmp_path):
    from focus.masks.files import mask_dir, save_labels
    from focus.masks.segment import segment_dataset
    from focus.offline.dataset import import_dataset

    _npz(tmp_path, EPISODES)
    segment_dataset(tmp_path, "given")
    manifest = import_dataset(tmp_path, "given", tmp_path / "data", size=16, window=3)
    # windows of 3 frames: 6 frames give two, 5 one (train), 7 two (held out)
    assert manifest["windows"]["train"] == [
        {"episode": "demo_0", "start": 0},
        {"episode": "demo_0", "start": 3},
        {"episode": "demo_2", "start": 0},
    ]
    assert [w["start"] for w in manifest["windows"]["heldout"]] == [0, 3]
    from focus.probe.dataset import load_split

    heldout = load_split(tmp_path / "data" / "heldout", ("shift_0", "shift_1"))
    assert heldout["rgb"].shape == (2, 3, 16, 16, 3)
    assert heldout["is_first"][:, 0].all() and not heldout["is_first"][:, 1:].any()
    actions = EPISODES["demo_10"]["action"]
    np.testing.assert_array_equal(heldout["action"][1, 1:], actions[3:5])  # led to frames 4, 5
    assert not heldout["action"][:, 0].any()
    assert not heldout["shift_0"].any()  # the objects stand still in these episodes

    save_labels(mask_dir(tmp_path, "given") / "demo_10.npz", np.zeros((2, H, W)))
    with pytest.raises(FocusError, match="holds 2 masks for 7 frames"):
        import_dataset(tmp_path, "given", tmp_path / "again", size=16, window=3)
    assert not (tmp_path / "again").exists() and not (tmp_path / "again.partial").exists()


def test_colour_tracker_follows_an_object_through_an_occlusion():
    from focus.masks.colour import ColourTracker
    from focus.masks.prompts import ObjectPrompt, Prompt
    from focus.masks.settings import ColourSettings

    frames = np.full((5, 30, 30, 3), 235, np.uint8)
    frames[:, 20:, :] = 90  # a grey robot part along the bottom
    for t in range(5):
        frames[t, 8:14, 4 + 3 * t : 10 + 3 * t] = (200, 40, 40)  # a red brick moving right
        frames[t, 8:14, 22:27] = (40, 60, 200)  # a blue one standing still
    frames[2, 5:17, 8:16] = 90  # the robot hides the red brick in frame 2
    settings = ColourSettings(2, 9.21, 0.02, 0.1, 4, 0.34)
    prompt = Prompt(0, (ObjectPrompt(((6.5, 10.5),), None), ObjectPrompt((), (22, 8, 27, 14))))
    labels = ColourTracker(settings).segment(frames, prompt)
    for t in (0, 1, 3, 4):
        assert ((labels[t] == 0) == (frames[t, ..., 0] == 200)).all(), t
    assert not (labels[2] == 0).any()  # hidden: no mask, and found again after
    assert ((labels == 1) == (frames[..., 2] == 200)).all()


def test_segment_and_offline_fail_in_one_line_before_writing(tmp_path, capsys):
    assert main(["segment", "--dataset", str(tmp_path), "--source", "colour"]) == 1
    assert capsys.readouterr().err.strip() == (
        f"focus: error: {tmp_path} has no recording.yaml (docs/offline.md)"
    )
    _npz(tmp_path, EPISODES)
    out = tmp_path / "run"
    for source, message in (
        ("colour", f"{tmp_path} has no finished colour masks: run `focus segment --dataset"),
        ("sam3", "unknown mask source 'sam3'; valid sources: given, colour, sam2"),
    ):
        command = ["offline", "--dataset", str(tmp_path), "--source", source, "--out", str(out)]
        assert main([*command, "--budget", "ci"]) == 1
        assert capsys.readouterr().err.startswith(f"focus: error: {message}")
        assert not out.exists()

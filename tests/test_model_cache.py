"""The compiled-model cache (focus/envs/model_cache.py) on a small real MuJoCo model with a
mesh file: kept once, loaded without compiling, recompiled when an asset changes or a file
is not whole, and out of the way where it cannot write."""

import os
from pathlib import Path

import mujoco
import numpy as np
import pytest
from helpers import count_compiles

from focus.envs import model_cache
from focus.envs.model_cache import CACHE_ENV, compiled_model, model_key

# A tetrahedron (OBJ): the compiler reads it and computes its inertia and convex hull.
TETRAHEDRON = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def _xml(mesh: Path) -> str:
    return f"""<mujoco>
  <asset><mesh name="tetra" file="{mesh}"/></asset>
  <worldbody><body><freejoint/><geom type="mesh" mesh="tetra"/></body></worldbody>
</mujoco>"""


@pytest.fixture
def scene(tmp_path, monkeypatch):
    """(xml, mesh path, cache folder, the compiles MuJoCo does from here on)."""
    mesh = tmp_path / "tetra.obj"
    mesh.write_text(TETRAHEDRON)
    cache = tmp_path / "cache"
    monkeypatch.setenv(CACHE_ENV, str(cache))
    return _xml(mesh), mesh, cache, count_compiles(monkeypatch)


def _same_model(a: mujoco.MjModel, b: mujoco.MjModel) -> bool:
    arrays = [n for n in dir(a) if isinstance(getattr(a, n, None), np.ndarray)]
    return len(arrays) > 100 and all(np.array_equal(getattr(a, n), getattr(b, n)) for n in arrays)


def test_kept_once_then_loaded_without_compiling(scene):
    xml, _, cache, compiles = scene
    first = compiled_model(xml)
    (kept,) = cache.glob("*.mjb")
    assert kept.name == f"{model_key(xml)}-{mujoco.mj_sizeModel(first)}.mjb"
    assert len(compiles) == 1
    assert kept.stat().st_size == mujoco.mj_sizeModel(first)
    again = compiled_model(xml)
    assert len(compiles) == 1 and again is not first and _same_model(first, again)
    assert list(cache.iterdir()) == [kept]  # no temporary file left


def test_an_edited_asset_or_model_compiles_afresh(scene):
    xml, mesh, cache, compiles = scene
    compiled_model(xml)
    key = model_key(xml)
    assert model_key(xml) == key  # the same files: the same key
    stat = mesh.stat()
    os.utime(mesh, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    assert model_key(xml) != key
    bigger = compiled_model(xml.replace("<geom ", '<geom size="0.2" '))
    assert len(compiles) == 2 and len(list(cache.glob("*.mjb"))) == 2
    assert bigger.nmesh == 1


@pytest.mark.parametrize("damage", ["cut short", "not a model"])
def test_a_file_that_is_not_a_whole_model_is_compiled_again_and_replaced(
    scene, monkeypatch, tmp_path, damage
):
    xml, _, cache, compiles = scene
    monkeypatch.chdir(tmp_path)  # where MuJoCo's loader would leave a MUJOCO_LOG.TXT
    whole = compiled_model(xml)
    (kept,) = cache.glob("*.mjb")
    data = kept.read_bytes()
    kept.write_bytes(data[:200] if damage == "cut short" else bytes(len(data)))
    again = compiled_model(xml)
    assert len(compiles) == 2 and _same_model(whole, again)
    assert [p.name for p in cache.iterdir()] == [kept.name] and kept.read_bytes() == data
    compiled_model(xml)
    assert len(compiles) == 2
    if damage == "cut short":  # told by its size, never handed to MuJoCo's loader
        assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_no_cache_where_it_is_empty_or_cannot_be_written(scene, monkeypatch, tmp_path):
    xml, _, _, compiles = scene
    monkeypatch.setenv(CACHE_ENV, "")
    assert model_cache.cache_dir() is None
    compiled_model(xml)
    blocked = tmp_path / "a_file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(CACHE_ENV, str(blocked / "cache"))
    assert compiled_model(xml).nmesh == 1
    assert len(compiles) == 2 and blocked.read_text() == "not a folder"


def test_the_default_folder_follows_xdg_cache_home(monkeypatch, tmp_path):
    monkeypatch.delenv(CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert model_cache.cache_dir() == tmp_path / "focus" / "mujoco"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert model_cache.cache_dir() == tmp_path / "home" / ".cache" / "focus" / "mujoco"

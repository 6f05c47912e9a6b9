"""Compiled MuJoCo models kept on disk, so that a process builds an env without compiling.

Compiling robosuite's Lift from its XML takes about 1 s on a CPU (its PNG textures and
meshes decoded, convex hulls computed), more than a third of an env's build, and every
process pays it again: each `focus` job, each env-pool worker, each test building an env.
The compiled model saved as MuJoCo's binary MJB loads in about 0.15 s and is the same
model, array for array.

A model is found by a digest of the MuJoCo version, the XML text and, for every file the
XML names by absolute path (robosuite names all its meshes and textures so), its size and
modification time: an edited asset or another MuJoCo compiles afresh. Files are written
whole (a temporary file renamed into place, once its size is right), so processes building
at once, or one killed while writing or out of disk, leave either a whole model or none; a
file cut short since, or one that does not load, is compiled again and replaced.

`$FOCUS_MODEL_CACHE` names the folder (default `$XDG_CACHE_HOME/focus/mujoco`, else
`~/.cache/focus/mujoco`; Lift's model is about 70 MB); set to an empty string, nothing is
kept. Where the folder cannot be written, models are compiled as without it.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

import mujoco

CACHE_ENV = "FOCUS_MODEL_CACHE"
_FILE_ATTRIBUTE = re.compile(r'\bfile="([^"]+)"')


def cache_dir() -> Path | None:
    """The folder models are kept in, or None where `$FOCUS_MODEL_CACHE` is empty."""
    configured = os.environ.get(CACHE_ENV)
    if configured is not None:
        return Path(configured) if configured else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "focus" / "mujoco"


def model_key(xml: str) -> str:
    """The digest a compiled `xml` is kept under (the module docstring says what it covers)."""
    digest = hashlib.sha256()
    digest.update(f"mujoco {mujoco.__version__}\n".encode())
    digest.update(xml.encode())
    for name in sorted(set(_FILE_ATTRIBUTE.findall(xml))):
        path = Path(name)
        if not path.is_absolute():
            continue  # resolved by the compiler against meshdir/texturedir: the XML says it
        try:
            stat = path.stat()
        except OSError:
            continue  # the compiler reports a missing file
        digest.update(f"\n{name} {stat.st_size} {stat.st_mtime_ns}".encode())
    return digest.hexdigest()


def compiled_model(xml: str) -> mujoco.MjModel:
    """The model of `xml`: loaded from the cache, else compiled (and kept, where it can be)."""
    folder = cache_dir()
    if folder is None:
        return mujoco.MjModel.from_xml_string(xml)
    key = model_key(xml)
    for path in folder.glob(f"{key}-*.mjb"):
        if path.stat().st_size == int(path.stem.rsplit("-", 1)[1]):  # whole: load it
            try:
                return mujoco.MjModel.from_binary_path(str(path))
            except ValueError:
                pass  # not a model of this MuJoCo: compiled again below
        path.unlink(missing_ok=True)
    model = mujoco.MjModel.from_xml_string(xml)
    _keep(model, folder, key)
    return model


def _keep(model: mujoco.MjModel, folder: Path, key: str) -> None:
    """Writes `model` under `key` whole, or not at all. The file's name holds its size (MJB's
    size is known beforehand), so that a file cut short is never handed to MuJoCo, whose
    loader warns into a MUJOCO_LOG.TXT in the working directory."""
    size = mujoco.mj_sizeModel(model)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=folder, prefix=key, suffix=".tmp")
    except OSError:
        return  # a folder that cannot be written: nothing kept
    os.close(handle)
    try:
        mujoco.mj_saveModel(model, temporary, None)  # warns, raises nothing, when it fails
        if os.path.getsize(temporary) == size:
            os.replace(temporary, folder / f"{key}-{size}.mjb")
    except OSError:
        pass
    finally:
        Path(temporary).unlink(missing_ok=True)

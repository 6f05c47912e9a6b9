"""Choose the OpenGL platform for MuJoCo before it is first imported."""

from __future__ import annotations

import os


def select_mujoco_gl(backend: str) -> str:
    """Sets MUJOCO_GL / PYOPENGL_PLATFORM unless the user already did, and returns the platform
    in effect. EGL is the default: it runs on NVIDIA GPUs and on Mesa's llvmpipe alike, and,
    unlike OSMesa, serves several render contexts in one process."""
    os.environ.setdefault("MUJOCO_GL", backend)
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
    return os.environ["MUJOCO_GL"]

"""Choose the OpenGL platform for MuJoCo before it is first imported, and how Mesa's CPU
rasterisers use threads."""

from __future__ import annotations

import os


def select_mujoco_gl(backend: str) -> str:
    """Sets MUJOCO_GL / PYOPENGL_PLATFORM unless the user already did, and returns the platform
    in effect. EGL is the default: it runs on NVIDIA GPUs and on Mesa's llvmpipe alike, and,
    unlike OSMesa, serves several render contexts in one process."""
    os.environ.setdefault("MUJOCO_GL", backend)
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
    return os.environ["MUJOCO_GL"]


def single_threaded_cpu_rasteriser() -> None:
    """Mesa's CPU rasterisers (llvmpipe under EGL, lavapipe under Vulkan) draw in the calling
    thread unless the user set LP_NUM_THREADS: at 64x64 their helper threads cost more CPU
    than they save and the images are the same. No effect on a GPU's own driver."""
    os.environ.setdefault("LP_NUM_THREADS", "0")

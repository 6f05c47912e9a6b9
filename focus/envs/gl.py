"""Choose the OpenGL platform for MuJoCo before it is first imported, and how Mesa's CPU
rasterisers use threads."""

from __future__ import annotations

import os

from focus.errors import FocusError

# The MUJOCO_GL values under which MuJoCo makes a render context on Linux (mujoco.gl_context
# also takes spellings of on and off, and under "off" nothing renders).
RENDERING_PLATFORMS = ("egl", "osmesa", "glfw", "glx")


def select_mujoco_gl(backend: str) -> str:
    """Sets MUJOCO_GL / PYOPENGL_PLATFORM unless the user already did, and returns the platform
    in effect; a value MuJoCo would refuse, or render nothing with, fails here in one line.
    EGL is the default: it runs on NVIDIA GPUs and on Mesa's llvmpipe alike, and, unlike
    OSMesa, serves several render contexts in one process."""
    os.environ.setdefault("MUJOCO_GL", backend)
    chosen = os.environ["MUJOCO_GL"]
    if chosen.lower().strip() not in RENDERING_PLATFORMS:
        raise FocusError(
            f"MUJOCO_GL={chosen!r}: the robosuite envs render with one of "
            f"{', '.join(RENDERING_PLATFORMS)} (egl, the default, needs no display)"
        )
    os.environ.setdefault("PYOPENGL_PLATFORM", chosen)
    return chosen


def single_threaded_cpu_rasteriser() -> None:
    """Mesa's CPU rasterisers (llvmpipe under EGL, lavapipe under Vulkan) draw in the calling
    thread unless the user set LP_NUM_THREADS: at 64x64 their helper threads cost more CPU
    than they save and the images are the same. No effect on a GPU's own driver."""
    os.environ.setdefault("LP_NUM_THREADS", "0")

"""Fast small-image offscreen renderer for MuJoCo models: RGB, metric depth, object masks.

robosuite's own offscreen path renders every modality in a separate, fully lit, multisampled
pass over the whole scene. On a CPU rasteriser the robot's meshes dominate the cost, so here:
  1. one pass draws the whole scene (shadows, reflections, skybox, multisampling off) and
     yields both RGB and the depth buffer;
  2. a second pass draws *only the objects* in segmentation colours; a pixel belongs to
     object i when object i is drawn there and is not behind the scene surface of pass 1.
Images are returned top row first.
"""

from __future__ import annotations

import atexit
import weakref

import mujoco
import numpy as np

from focus.envs.config import FreeCamera
from focus.geometry import Camera, look_at_camera

# Geom group that holds the objects' visible geoms, so the second pass can draw them alone.
OBJECT_GROUP = 5
# Reverse-Z buffer tolerance for "the object is the nearest surface at this pixel".
_DEPTH_MATCH = 1e-6

_EFFECT_FLAGS = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)


class MujocoRenderer:
    """Renders RGB, metric depth and per-object segmentation of one free camera.

    `geom_object` maps every model geom id to an object index; the value `background`
    marks geoms that belong to no object (robot, table, ...). `visible_groups` are the geom
    groups drawn in the image (robosuite: 1 and 2; group 0 holds collision geoms). The
    objects' geoms in those groups are moved to `OBJECT_GROUP`, which only affects drawing.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: FreeCamera,
        size: int,
        geom_object: np.ndarray,
        background: int,
        max_geoms: int,
        visible_groups: tuple[int, ...],
    ) -> None:
        model.vis.quality.offsamples = 0
        model.vis.quality.shadowsize = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, size)
        model.vis.global_.offheight = max(model.vis.global_.offheight, size)
        self._model = model
        self._size = size
        self._background = background
        self._gl = mujoco.gl_context.GLContext(size, size)
        self._gl.make_current()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        # Freed on close(), on garbage collection, or at exit by a hook registered after EGL's
        # own `eglTerminate` hook, so (atexit runs LIFO) before the display is torn down.
        self._release = weakref.finalize(self, _release, self._gl, self._context)
        self._release.atexit = False
        atexit.register(self._release)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=max_geoms)
        for flag in _EFFECT_FLAGS:
            self._scene.flags[flag] = 0
        self._geom_object = np.asarray(geom_object, dtype=np.int64)
        is_object = (self._geom_object != background) & np.isin(model.geom_group, visible_groups)
        model.geom_group[is_object] = OBJECT_GROUP
        self._scene_option = mujoco.MjvOption()
        self._scene_option.geomgroup[:] = 0
        self._scene_option.geomgroup[list(visible_groups)] = 1
        self._scene_option.geomgroup[OBJECT_GROUP] = 1
        self._object_option = mujoco.MjvOption()
        self._object_option.geomgroup[:] = 0
        self._object_option.geomgroup[OBJECT_GROUP] = 1
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.lookat[:] = camera.lookat
        self._camera.distance = camera.distance
        self._camera.azimuth = camera.azimuth
        self._camera.elevation = camera.elevation
        self._rect = mujoco.MjrRect(0, 0, size, size)
        self._rgb = np.empty((size, size, 3), dtype=np.uint8)
        self._ids = np.empty((size, size, 3), dtype=np.uint8)
        self._zbuf = np.empty((size, size), dtype=np.float32)
        self._object_zbuf = np.empty((size, size), dtype=np.float32)
        extent = model.stat.extent
        near = np.float64(model.vis.map.znear * extent)
        far = np.float64(model.vis.map.zfar * extent)
        # Reverse-Z (mjDEPTH_ZEROFAR) buffer value z maps to metric depth d_coef / (z + c_coef).
        c = -(far + near) / (far - near)
        d = -2.0 * far * near / (far - near)
        self._c_coef = -0.5 * c - 0.5
        self._d_coef = -0.5 * d

    def render(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Returns (rgb uint8 HxWx3, depth float32 HxWx1 metres, segmentation uint8 HxW)."""
        self._gl.make_current()
        flags = self._scene.flags
        self._update_scene(data, self._scene_option)
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, self._zbuf, self._rect, self._context)
        self._update_scene(data, self._object_option)
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._ids, self._object_zbuf, self._rect, self._context)
        segmentation = self._segment()
        depth = (self._d_coef / (self._zbuf.astype(np.float64) + self._c_coef)).astype(np.float32)
        return (
            np.flipud(self._rgb).copy(),
            np.flipud(depth)[..., None].copy(),
            np.flipud(segmentation).copy(),
        )

    def camera(self, data: mujoco.MjData) -> Camera:
        """The free camera as a pinhole `Camera` in world coordinates: MuJoCo's scene
        cameras after an update (two stereo eyes an interpupillary distance apart, which mono
        rendering averages), the model's vertical fovy."""
        self._update_scene(data, self._object_option)
        eyes = self._scene.camera
        eye = np.mean([np.asarray(c.pos, dtype=np.float64) for c in eyes], axis=0)
        forward = np.asarray(eyes[0].forward, dtype=np.float64)
        up = np.asarray(eyes[0].up, dtype=np.float64)
        return look_at_camera(
            eye, eye + forward, up, float(self._model.vis.global_.fovy), self._size
        )

    def _update_scene(self, data: mujoco.MjData, option: mujoco.MjvOption) -> None:
        mujoco.mjv_updateScene(
            self._model,
            data,
            option,
            None,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL.value,
            self._scene,
        )

    def _segment(self) -> np.ndarray:
        ids = self._ids.astype(np.int64)
        segid = ids[..., 0] + (ids[..., 1] << 8) + (ids[..., 2] << 16)
        ngeom = self._scene.ngeom
        lut = np.full(ngeom + 1, self._background, dtype=np.uint8)
        geom_type = mujoco.mjtObj.mjOBJ_GEOM
        for geom in self._scene.geoms[:ngeom]:
            if geom.segid >= 0 and geom.objtype == geom_type:
                lut[geom.segid + 1] = self._geom_object[geom.objid]
        segmentation = lut[np.clip(segid, 0, ngeom)]
        hidden = self._object_zbuf < self._zbuf - _DEPTH_MATCH
        segmentation[hidden] = self._background
        return segmentation

    def close(self) -> None:
        self._release()
        atexit.unregister(self._release)


def _release(gl: mujoco.gl_context.GLContext, context: mujoco.MjrContext) -> None:
    """Frees the render context and then its GL context (once; see `MujocoRenderer`)."""
    gl.make_current()
    context.free()
    gl.free()

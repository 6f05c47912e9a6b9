"""robosuite backend (Lift, Stack; Panda with operational-space position control).

Imported only when a robosuite env is made. robosuite itself renders nothing here: images
come from `MujocoRenderer`, once per agent step.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
from collections.abc import Iterator
from importlib.metadata import version
from pathlib import Path

import numpy as np

from focus.envs.base import Frame, Images, ObjectState, SimBackend
from focus.envs.config import EnvConfig, RobosuiteSim
from focus.envs.gl import select_mujoco_gl, single_threaded_cpu_rasteriser
from focus.envs.simlogs import quiet_logger
from focus.geometry import Camera

_GL_BACKEND = "egl"
select_mujoco_gl(_GL_BACKEND)
single_threaded_cpu_rasteriser()
quiet_logger("robosuite_logs")

import mujoco  # noqa: E402
import robosuite  # noqa: E402
from robosuite.controllers import load_composite_controller_config  # noqa: E402
from robosuite.models.robots import RobotModel  # noqa: E402
from robosuite.utils.binding_utils import MjSim  # noqa: E402
from robosuite.utils.transform_utils import mat2quat, quat2axisangle  # noqa: E402

from focus.envs.model_cache import compiled_model  # noqa: E402
from focus.envs.mujoco_render import MujocoRenderer  # noqa: E402

_ARM = "right"


@contextlib.contextmanager
def _no_robot_only_models() -> Iterator[None]:
    """Within it, robosuite compiles no model of each robot on its own: one of the two
    compiles of an env's build (~1.2 s each for Lift), a model robosuite 1.5.2 never reads
    (`RobotModel.mujoco_model`; robosuite compiles it first only so that the env's model is
    MuJoCo's last XML model, which `_release_build_memory` frees anyway)."""
    original = RobotModel.set_mujoco_model
    RobotModel.set_mujoco_model = lambda self, mujoco_model=None: None
    try:
        yield
    finally:
        RobotModel.set_mujoco_model = original


@contextlib.contextmanager
def _models_from_cache() -> Iterator[None]:
    """Within it, robosuite's simulations get their model from `compiled_model` (loaded from
    disk where this XML was compiled before), not from a compile of their own."""
    original = MjSim.__dict__["from_xml_string"]
    MjSim.from_xml_string = classmethod(lambda cls, xml: cls(compiled_model(xml)))
    try:
        yield
    finally:
        MjSim.from_xml_string = original


def _release_build_memory() -> None:
    """Frees the compiler state of the last XML model, which MuJoCo keeps for
    `mj_saveLastXML` (robosuite calls it only to record demonstrations)."""
    (library,) = Path(mujoco.__file__).parent.glob("libmujoco.so.*")  # the one mujoco loaded
    ctypes.CDLL(str(library)).mj_freeLastXML()


class RobosuiteBackend(SimBackend):
    movable = True

    def __init__(self, config: EnvConfig) -> None:
        sim = config.sim
        assert isinstance(sim, RobosuiteSim)
        controller = load_composite_controller_config(controller="BASIC", robot="Panda")
        with _no_robot_only_models(), _models_from_cache():
            self._env = robosuite.make(
                config.task_id,
                robots="Panda",
                controller_configs=controller,
                has_renderer=False,
                has_offscreen_renderer=False,
                use_camera_obs=False,
                reward_shaping=sim.reward_shaping,
                control_freq=sim.control_freq,
                horizon=config.episode_steps * config.action_repeat + 1,
                ignore_done=True,
                hard_reset=False,
                seed=sim.model_seed,
            )
        env = self._env
        _release_build_memory()
        self._robot = env.robots[0]
        self._gripper = self._robot.gripper[_ARM]
        self._controller = self._robot.part_controllers[_ARM]
        self._objects = [getattr(env, name) for name in config.objects]
        self._spawn_xy = np.asarray(config.spawn_xy, dtype=np.float64)
        self._spawn_yaw = np.radians(np.asarray(config.spawn_yaw, dtype=np.float64))
        noise = config.spawn_noise
        self._spawn_noise = np.array([noise.x, noise.y, np.radians(noise.yaw)])
        self._proprio_keys = list(sim.proprio)
        self._orientation_gain = sim.orientation_gain
        model = env.sim.model
        self._object_bodies = [model.body_name2id(obj.root_body) for obj in self._objects]
        self._base_body = model.body_name2id(self._robot.robot_model.root_body)
        self._eef_site = self._robot.eef_site_id[_ARM]
        self._origin = np.asarray(env.model.mujoco_arena.table_top_abs, dtype=np.float64)
        # Each object's height of its centre above the table when resting.
        self._rest_height = [-float(obj.bottom_offset[2]) for obj in self._objects]
        if sim.cube_half_size is not None or sim.cube_rgba is not None:
            self._restyle_cubes(model._model, sim.cube_half_size, sim.cube_rgba)
        self._last_obs = env.reset()
        self.proprio_dim = int(sum(np.size(self._last_obs[k]) for k in self._proprio_keys))
        self._renderer = MujocoRenderer(
            model._model,
            sim.camera,
            size=config.image_size,
            geom_object=self._geom_objects(model._model),
            background=len(self._objects),
            max_geoms=sim.max_scene_geoms,
            visible_groups=sim.visible_geom_groups,
        )
        self._reference_ori = np.eye(3)

    def _restyle_cubes(
        self,
        model: mujoco.MjModel,
        half_size: float | None,
        rgba: tuple[tuple[float, float, float, float], ...] | None,
    ) -> None:
        """Every object's box geoms resized to `half_size` (collision bounds too) and its
        visual geoms drawn in a plain colour (no material), in the compiled model."""
        for index, body in enumerate(self._object_bodies):
            for geom in np.flatnonzero(model.geom_bodyid == body):
                if model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX:
                    continue
                if half_size is not None:
                    model.geom_size[geom] = half_size
                    model.geom_rbound[geom] = half_size * np.sqrt(3.0)
                    model.geom_aabb[geom] = [0.0, 0.0, 0.0, half_size, half_size, half_size]
                if rgba is not None and model.geom_contype[geom] == 0:  # a visual geom
                    model.geom_matid[geom] = -1
                    model.geom_rgba[geom] = rgba[index]
            if half_size is not None:
                self._rest_height[index] = half_size

    def _geom_objects(self, model: mujoco.MjModel) -> np.ndarray:
        """Object index of every geom (background for geoms of no object)."""
        owner = np.full(model.nbody, len(self._objects), dtype=np.int64)
        for index, body in enumerate(self._object_bodies):
            owner[body] = index
        for body in range(1, model.nbody):  # parents precede children in MuJoCo's body order
            parent = model.body_parentid[body]
            if owner[parent] != len(self._objects) and owner[body] == len(self._objects):
                owner[body] = owner[parent]
        return owner[model.geom_bodyid]

    def reset(self, seed: int | None) -> None:
        env = self._env
        env.rng = np.random.default_rng(seed)
        self._last_obs = env.reset()
        noise_rng = np.random.default_rng([0 if seed is None else seed, 1])
        for index, obj in enumerate(self._objects):
            noise = noise_rng.uniform(-1.0, 1.0, 3) * self._spawn_noise
            x, y = self._spawn_xy[index] + noise[:2]
            yaw = self._spawn_yaw[index] + noise[2]
            quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])  # w x y z
            resting = self._origin + np.array([x, y, self._rest_height[index]])
            joint = obj.joints[0]
            env.sim.data.set_joint_qpos(joint, np.concatenate([resting, quat]))
            env.sim.data.set_joint_qvel(joint, np.zeros(6))
        env.sim.forward()
        self._reference_ori = self._eef_orientation()

    def _eef_orientation(self) -> np.ndarray:
        return self._env.sim.data.site_xmat[self._eef_site].reshape(3, 3).copy()

    def _orientation_command(self) -> np.ndarray:
        """Controller input that rotates the end effector back to its orientation at reset."""
        error = self._reference_ori @ self._eef_orientation().T
        axis_angle = quat2axisangle(mat2quat(error))
        base = self._env.sim.data.body_xmat[self._base_body].reshape(3, 3)
        scale = np.asarray(self._controller.output_max[3:6], dtype=np.float64)
        return np.clip(self._orientation_gain * (base.T @ axis_angle) / scale, -1.0, 1.0)

    def frame(self, action: np.ndarray) -> Frame:
        command = np.concatenate([action[:3], self._orientation_command(), action[3:]])
        self._last_obs, reward, _, _ = self._env.step(command)
        contact = any(self._env.check_contact(self._gripper, obj) for obj in self._objects)
        return Frame(reward=float(reward), contact=bool(contact))

    def render(self) -> Images:
        rgb, depth, segmentation = self._renderer.render(self._env.sim.data._data)
        return Images(rgb=rgb, depth=depth, segmentation=segmentation)

    def camera(self) -> Camera:
        """The render camera in the table-centre frame."""
        camera = self._renderer.camera(self._env.sim.data._data)
        return dataclasses.replace(camera, position=camera.position - self._origin)

    def proprio(self) -> np.ndarray:
        return np.concatenate([np.ravel(self._last_obs[k]) for k in self._proprio_keys])

    def object_state(self) -> ObjectState:
        data = self._env.sim.data
        position = np.stack([data.body_xpos[b] for b in self._object_bodies]) - self._origin
        quaternion = np.stack([data.body_xquat[b] for b in self._object_bodies])
        grasped = self._env._check_grasp(gripper=self._gripper, object_geoms=self._objects[0])
        return ObjectState(
            position=position.astype(np.float64),
            quaternion=quaternion.astype(np.float64),
            grasped=bool(grasped),
            success=False,
            joint_angle=0.0,
            gripper_position=data.site_xpos[self._eef_site] - self._origin,
        )

    def versions(self) -> dict[str, str]:
        return {"robosuite": version("robosuite"), "mujoco": version("mujoco")}

    def close(self) -> None:
        self._renderer.close()
        self._env.close()

"""robosuite backend (Lift, Stack; Panda with operational-space position control).

Imported only when a robosuite env is made. robosuite itself renders nothing here: images
come from `MujocoRenderer`, once per agent step.
"""

from __future__ import annotations

import ctypes
from importlib.metadata import version
from pathlib import Path

import numpy as np

from focus.envs.base import Frame, Images, ObjectState, SimBackend
from focus.envs.config import EnvConfig, RobosuiteSim
from focus.envs.gl import select_mujoco_gl, single_threaded_cpu_rasteriser
from focus.envs.simlogs import quiet_logger

_GL_BACKEND = "egl"
select_mujoco_gl(_GL_BACKEND)
single_threaded_cpu_rasteriser()
quiet_logger("robosuite_logs")

import mujoco  # noqa: E402
import robosuite  # noqa: E402
from robosuite.controllers import load_composite_controller_config  # noqa: E402
from robosuite.utils.transform_utils import mat2quat, quat2axisangle  # noqa: E402

from focus.envs.mujoco_render import MujocoRenderer  # noqa: E402

_ARM = "right"
_IDENTITY_QUAT_WXYZ = np.array([1.0, 0.0, 0.0, 0.0])


def _release_build_memory(env: robosuite.environments.base.MujocoEnv) -> None:
    """Frees what building `env` leaves behind and nothing reads again, ~180 MB for Lift:
    the model robosuite compiles of each robot on its own (and never uses), and the compiler
    state of the last XML model, which MuJoCo keeps for `mj_saveLastXML` (robosuite calls it
    only to record demonstrations)."""
    for robot in env.robots:
        robot.robot_model.mujoco_model = None
    (library,) = Path(mujoco.__file__).parent.glob("libmujoco.so.*")  # the one mujoco loaded
    ctypes.CDLL(str(library)).mj_freeLastXML()


class RobosuiteBackend(SimBackend):
    movable = True

    def __init__(self, config: EnvConfig) -> None:
        sim = config.sim
        assert isinstance(sim, RobosuiteSim)
        controller = load_composite_controller_config(controller="BASIC", robot="Panda")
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
        _release_build_memory(env)
        self._robot = env.robots[0]
        self._gripper = self._robot.gripper[_ARM]
        self._controller = self._robot.part_controllers[_ARM]
        self._objects = [getattr(env, name) for name in config.objects]
        self._spawn_xy = np.asarray(config.spawn_xy, dtype=np.float64)
        self._proprio_keys = list(sim.proprio)
        self._orientation_gain = sim.orientation_gain
        model = env.sim.model
        self._object_bodies = [model.body_name2id(obj.root_body) for obj in self._objects]
        self._base_body = model.body_name2id(self._robot.robot_model.root_body)
        self._eef_site = self._robot.eef_site_id[_ARM]
        self._origin = np.asarray(env.model.mujoco_arena.table_top_abs, dtype=np.float64)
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
        for obj, xy in zip(self._objects, self._spawn_xy, strict=True):
            joint = obj.joints[0]
            resting = self._origin + np.array([xy[0], xy[1], -obj.bottom_offset[2]])
            env.sim.data.set_joint_qpos(joint, np.concatenate([resting, _IDENTITY_QUAT_WXYZ]))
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

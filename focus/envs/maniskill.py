"""ManiSkill3 backend: PickSingleYCB (one fixed YCB object) and TurnFaucet (one fixed model).

Imported only when a ManiSkill env is made. Assets are checked before ManiSkill is touched,
so a missing asset gives a clear error instead of ManiSkill's stdin prompt. Frames are
stepped without observations; sensors are captured once per agent step.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import version
from typing import Any

import numpy as np

from focus.envs.assets import check_assets
from focus.envs.base import Frame, Images, ObjectState, SimBackend
from focus.envs.config import FAUCET_TASK, YCB_TASK, EnvConfig, ManiSkillSim
from focus.envs.faucet_reward import FaucetReward, min_distance, transform
from focus.envs.gl import single_threaded_cpu_rasteriser
from focus.envs.simlogs import quiet_logger
from focus.geometry import Camera

single_threaded_cpu_rasteriser()
quiet_logger("mani_skill ")  # sic: ManiSkill's logger name ends with a space
_MM_PER_M = 1000.0
# ManiSkill's Panda gripper opens at +1 and closes at -1; the env layer closes at +1.
_GRIPPER_FLIP = np.array([1.0, 1.0, 1.0, -1.0])
_REGISTERED: dict[str, str] = {}
# A render system held for the life of the process (see `_hold_renderer`).
_HELD_RENDERER: list[Any] = []


@dataclass(frozen=True)
class Spawn:
    """The object's spawn: x, y (metres), yaw (degrees), and the half-ranges of their noise."""

    x: float
    y: float
    yaw: float
    noise: tuple[float, float, float]


def _fixed_pose_envs() -> dict[str, str]:
    """Registers (once) the ManiSkill subclasses that spawn one model at a fixed pose; maps
    each task id of the config to its subclass's id."""
    if _REGISTERED:
        return _REGISTERED
    import torch
    import trimesh
    from mani_skill.envs.tasks.tabletop.pick_single_ycb import PickSingleYCBEnv
    from mani_skill.envs.tasks.tabletop.turn_faucet import TurnFaucetEnv
    from mani_skill.utils.geometry.trimesh_utils import get_component_mesh
    from mani_skill.utils.registration import register_env
    from mani_skill.utils.structs.pose import Pose

    def fixed_pose(env: Any, env_idx: torch.Tensor, z: torch.Tensor) -> Pose:
        """The configured spawn (x, y, yaw) plus its uniform noise, drawn from torch's
        generator, which ManiSkill seeds with the episode's seed around this call."""
        b = len(env_idx)
        spawn = env.focus_spawn
        noise = (torch.rand((b, 3), device=env.device) * 2.0 - 1.0) * torch.tensor(
            spawn.noise, device=env.device
        )
        p = torch.zeros((b, 3), device=env.device)
        p[:, 0] = spawn.x + noise[:, 0]
        p[:, 1] = spawn.y + noise[:, 1]
        p[:, 2] = z
        half = torch.deg2rad(spawn.yaw + noise[:, 2]) / 2.0
        q = torch.stack([half.cos(), torch.zeros_like(half), torch.zeros_like(half), half.sin()], 1)
        return Pose.create_from_pq(p=p, q=q)

    @register_env("FocusPickSingleYCB-v1")
    class FixedPickSingleYCB(PickSingleYCBEnv):
        def __init__(self, *args, model_id: str, spawn: Spawn, **kwargs):
            self.focus_model_id = model_id
            self.focus_spawn = spawn
            super().__init__(*args, **kwargs)

        def _load_scene(self, options: dict) -> None:
            self.all_model_ids = np.array([self.focus_model_id])
            super()._load_scene(options)

        def _initialize_episode(self, env_idx: torch.Tensor, options: dict) -> None:
            super()._initialize_episode(env_idx, options)
            self.obj.set_pose(fixed_pose(self, env_idx, self.object_zs[env_idx]))

    @register_env("FocusTurnFaucet-v1")
    class FixedTurnFaucet(TurnFaucetEnv):
        """TurnFaucet with one model at a fixed pose, and a shaped reward (faucet_reward)."""

        SUPPORTED_REWARD_MODES = ("normalized_dense", "dense", "sparse", "none")

        def __init__(
            self,
            *args,
            model_id: str,
            spawn: Spawn,
            dense_reward: FaucetReward | None = None,
            **kwargs,
        ):
            self.focus_model_id = model_id
            self.focus_spawn = spawn
            self.focus_reward = dense_reward
            self.focus_points: tuple[torch.Tensor, ...] | None = None
            super().__init__(*args, **kwargs)

        def _load_scene(self, options: dict) -> None:
            self.train_info = {self.focus_model_id: self.train_info[self.focus_model_id]}
            self.all_model_ids = np.array([self.focus_model_id])
            super()._load_scene(options)
            # Radians left to the target angle at the previous frame (the progress term).
            self.focus_previous_to_go = torch.zeros(self.num_envs, device=self.device)

        def _after_reconfigure(self, options: dict) -> None:
            super()._after_reconfigure(options)
            # Every episode starts from the joint angles as built, the target switch at
            # TurnFaucet's start angle (ManiSkill2's reset). ManiSkill 3.0.1 sets no angle on
            # reset, so without reconfiguration an episode would start where the last ended.
            start = self.faucet.get_qpos().clone()
            switch = self.target_switch_link.joint.active_index
            start[torch.arange(self.num_envs, device=self.device), switch] = self.init_angle
            self.focus_start_qpos = start

        def _initialize_episode(self, env_idx: torch.Tensor, options: dict) -> None:
            super()._initialize_episode(env_idx, options)
            self.faucet.set_pose(fixed_pose(self, env_idx, self.model_offsets[env_idx, 2]))
            self.faucet.set_qpos(self.focus_start_qpos[env_idx])
            self.faucet.set_qvel(torch.zeros_like(self.focus_start_qpos[env_idx]))
            if self.gpu_sim_enabled:
                self.scene._gpu_apply_all()
                self.scene.px.gpu_update_articulation_kinematics()
                self.scene.px.step()
                self.scene._gpu_fetch_all()
            link = self.target_switch_link
            self.target_link_pos = (link.pose * link.cmass_local_pose).p
            joint_pose = link.joint.get_global_pose().to_transformation_matrix()
            self.target_joint_axis[env_idx] = joint_pose[env_idx, :3, 0]
            to_go = self.target_angle - self.current_angle
            self.focus_previous_to_go[env_idx] = to_go[env_idx]

        def _reward_links(self) -> tuple[Any, Any, Any]:
            return (self.target_switch_link, self.agent.finger1_link, self.agent.finger2_link)

        def _link_points(self) -> tuple[torch.Tensor, ...]:
            """Surface points, in link frames, of the handle and the two fingers (sampled
            once; every env holds the same model)."""
            if self.focus_points is None:
                assert self.focus_reward is not None
                self.focus_points = tuple(
                    torch.as_tensor(
                        trimesh.sample.sample_surface(
                            get_component_mesh(link._objs[0], to_world_frame=False),
                            self.focus_reward.points,
                            seed=0,
                        )[0],
                        dtype=torch.float32,
                        device=self.device,
                    )
                    for link in self._reward_links()
                )
            return self.focus_points

        def finger_handle_distance(self) -> torch.Tensor:
            """(B,) metres between the nearest points of a finger and the handle."""
            handle, left, right = (
                transform(points, link.pose.to_transformation_matrix())
                for points, link in zip(self._link_points(), self._reward_links(), strict=True)
            )
            return torch.minimum(min_distance(handle, left), min_distance(handle, right))

        def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
            if self.focus_reward is None:
                raise ValueError("FocusTurnFaucet-v1: a dense reward needs `dense_reward`")
            to_go = self.target_angle - self.current_angle
            previous, self.focus_previous_to_go = self.focus_previous_to_go, to_go.clone()
            distance = self.finger_handle_distance()
            return self.focus_reward(distance, to_go, previous, info["success"])

        def compute_normalized_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
            reward = self.compute_dense_reward(obs, action, info)
            return reward / self.focus_reward.success

    _REGISTERED.update({YCB_TASK: "FocusPickSingleYCB-v1", FAUCET_TASK: "FocusTurnFaucet-v1"})
    return _REGISTERED


def _hold_renderer(device: Any) -> None:
    """SAPIEN frees its render engine, and the shader pipelines it compiled, when the last
    render system is freed: after a process's last env is gone, the next env compiles them
    again (10-11 s on a CPU rasteriser, 0.3 s with the engine kept). A render system of our
    own on the first env's render device, never used to draw, keeps the engine for the
    process's later envs. SAPIEN 3 renders on one device per process, so a process stays on
    its first. It is freed at exit before the interpreter's own teardown."""
    if _HELD_RENDERER:
        return
    import atexit

    import sapien

    _HELD_RENDERER.append(sapien.render.RenderSystem(device))
    atexit.register(_HELD_RENDERER.clear)


class ManiSkillBackend(SimBackend):
    def __init__(self, config: EnvConfig) -> None:
        check_assets(config)
        import gymnasium as gym
        import torch
        from mani_skill.utils import sapien_utils

        sim = config.sim
        assert isinstance(sim, ManiSkillSim)
        self._torch = torch
        faucet = config.task_id == FAUCET_TASK
        render_backend = sim.render_backend
        if render_backend == "auto":
            render_backend = "gpu" if torch.cuda.is_available() else "cpu"
        camera: dict[str, Any] = {"width": config.image_size, "height": config.image_size}
        pose = sapien_utils.look_at(list(sim.camera_pose.eye), list(sim.camera_pose.target))
        camera[sim.camera_name] = {"pose": pose}
        if sim.camera_fov is not None:
            camera[sim.camera_name]["fov"] = float(np.radians(sim.camera_fov))
        noise = config.spawn_noise
        spawn = Spawn(*config.spawn_xy[0], config.spawn_yaw[0], (noise.x, noise.y, noise.yaw))
        extra = {"dense_reward": sim.dense_reward} if faucet else {}
        self._env = gym.make(
            _fixed_pose_envs()[config.task_id],
            model_id=sim.model_id,
            spawn=spawn,
            **extra,
            obs_mode="rgb+depth+segmentation",
            control_mode=sim.control_mode,
            reward_mode=sim.reward_mode,
            robot_uids=sim.robot,
            sim_backend=sim.sim_backend,
            render_backend=render_backend,
            num_envs=1,
            reconfiguration_freq=0,
            sensor_configs=camera,
        ).unwrapped
        env = self._env
        _hold_renderer(env.backend.render_device)
        self._camera = sim.camera_name
        self._contact_force = sim.contact_force
        self.movable = not faucet
        self._target = env._objs[0] if self.movable else env.target_switch_link
        self._fingers = (env.agent.finger1_link, env.agent.finger2_link)
        self._info: dict[str, Any] = {}
        self._origin = np.zeros(3)
        env.reset(seed=0)
        self._seg_lut = self._segmentation_lut()
        self.proprio_dim = self.proprio().shape[0]

    def _segmentation_lut(self) -> np.ndarray:
        """Maps ManiSkill per-scene ids to 0 (the object) or 1 (background)."""
        ids = self._env.segmentation_id_map
        lut = np.ones(max(ids) + 1, dtype=np.uint8)
        if self.movable:
            target = self._target._objs[0].per_scene_id
        else:
            target = self._target._objs[0].entity.per_scene_id
        lut[target] = 0
        return lut

    def reset(self, seed: int | None) -> None:
        _, self._info = self._env.reset(seed=seed)
        position = self._target.pose.p[0].cpu().numpy().astype(np.float64)
        self._origin = np.array([0.0, 0.0, position[2]])

    def frame(self, action: np.ndarray) -> Frame:
        env = self._env
        act = self._torch.as_tensor(
            action * _GRIPPER_FLIP, dtype=self._torch.float32, device=env.device
        )
        act = env._step_action(act)
        env._elapsed_steps += 1
        self._info = env.get_info()
        reward = env.get_reward(obs=None, action=act, info=self._info)
        contact = any(
            float(env.scene.get_pairwise_contact_forces(finger, self._target).norm(dim=-1)[0])
            > self._contact_force
            for finger in self._fingers
        )
        return Frame(reward=float(reward[0]), contact=contact)

    def render(self) -> Images:
        obs = self._env.get_obs(self._info, unflattened=True)
        camera = obs["sensor_data"][self._camera]
        rgb = camera["rgb"][0].cpu().numpy().astype(np.uint8)
        # Depth arrives as int16 millimetres; beyond 32.767 m it wraps, so read it unsigned.
        depth_mm = camera["depth"][0].cpu().numpy().astype(np.int16).view(np.uint16)
        depth = depth_mm.astype(np.float32) / _MM_PER_M
        ids = camera["segmentation"][0, ..., 0].cpu().numpy().astype(np.int64)
        segmentation = self._seg_lut[np.clip(ids, 0, len(self._seg_lut) - 1)]
        return Images(rgb=rgb, depth=depth, segmentation=segmentation)

    def camera(self) -> Camera:
        """The sensor camera in the table-centre frame (SAPIEN's OpenGL pose: x right, y up,
        z backward, turned into OpenCV's right, down, forward)."""
        params = self._env.scene.sensors[self._camera].get_params()
        pose = params["cam2world_gl"][0].cpu().numpy().astype(np.float64)
        intrinsics = params["intrinsic_cv"][0].cpu().numpy().astype(np.float64)
        rotation = pose[:3, :3] @ np.diag([1.0, -1.0, -1.0])
        return Camera(
            pose[:3, 3] - self._origin,
            rotation,
            intrinsics[0, 0],
            intrinsics[1, 1],
            intrinsics[0, 2],
            intrinsics[1, 2],
        )

    def proprio(self) -> np.ndarray:
        agent = self._env.agent
        parts = (agent.robot.get_qpos(), agent.robot.get_qvel(), agent.tcp.pose.raw_pose)
        return np.concatenate([p[0].cpu().numpy() for p in parts]).astype(np.float32)

    def object_state(self) -> ObjectState:
        env = self._env
        pose = self._target.pose
        position = pose.p[0].cpu().numpy().astype(np.float64) - self._origin
        quaternion = pose.q[0].cpu().numpy().astype(np.float64)
        if self.movable:
            grasped = bool(env.agent.is_grasping(self._target)[0])
            success, angle = False, 0.0
        else:
            grasped = False
            success = bool(self._info.get("success", self._torch.zeros(1))[0])
            angle = float(env.current_angle[0])
        return ObjectState(
            position=position[None],
            quaternion=quaternion[None],
            grasped=grasped,
            success=success,
            joint_angle=angle,
            gripper_position=env.agent.tcp.pose.p[0].cpu().numpy().astype(np.float64)
            - self._origin,
        )

    def versions(self) -> dict[str, str]:
        return {"mani_skill": version("mani_skill"), "sapien": version("sapien")}

    def close(self) -> None:
        self._env.close()

# Environment settings (the paper's environment-details appendix: scenes, cameras, sparse tasks). Every key here is typed and range-checked
# by focus.envs.config; a budget may override any of them (`env_overrides`).
common:
  image_size: 64
  action_repeat: 2
  episode_steps: 125          # agent steps; 250 frames at action repeat 2
  spawn_noise: {x: 0.0, y: 0.0, yaw: 0.0}  # uniform half-ranges (m, m, deg) around each spawn
  # The `object_pos` observation (N x 3, table-centre metres): the simulator's body positions,
  # or `masks`: each mask's centroid back-projected with depth, kept while the object shows
  # at most `visible` of the most pixels it has shown this episode (focus/envs/positions.py).
  object_pos: {source: simulator, visible: 0.4}
  # What the tables' exploration metrics count (episodes.csv holds both definitions).
  metrics: {contact: per_step, placements: count, angle: rotation}

robosuite:
  areas: {lo: 0.25, hi: 0.4, up_lo: 0.05, left_side: positive_y}
  control_freq: 20
  reward_shaping: true        # the dense tasks use robosuite's shaped reward
  orientation_gain: 1.0       # fraction of the end-effector orientation error corrected per frame
  model_seed: 0               # seeds robosuite's model build, where Lift draws its cube's size:
                              # every instance is the same env (reset seeds the episode)
  proprio: [robot0_joint_pos, robot0_joint_vel, robot0_eef_pos, robot0_eef_quat,
            robot0_gripper_qpos, robot0_gripper_qvel]
  camera: {lookat: [-0.05, 0.0, 0.86], distance: 0.75, azimuth: 180.0, elevation: -45.0}
  visible_geom_groups: [1, 2]  # group 0 holds collision geoms
  max_scene_geoms: 2000
  cube_half_size: null        # metres; null: robosuite's cubes (Lift 2-2.2 cm, Stack 2 and 2.5)
  cube_rgba: null             # one plain RGBA per object; null: robosuite's wood textures

maniskill:
  areas: {lo: 0.4, hi: 0.5, up_lo: 0.1, left_side: positive_y}
  control_mode: pd_ee_delta_pos
  robot: panda                # the plain Panda: one camera, no wrist camera
  sim_backend: physx_cpu
  render_backend: auto        # auto = gpu with CUDA, else cpu (lavapipe)
  contact_force: 1.0e-3       # N: a finger-object contact force above this is a contact
  camera_name: base_camera
  camera_pose: {eye: [0.3, 0.15, 0.4], target: [-0.05, 0.0, 0.02]}
  camera_fov: null            # degrees; null: ManiSkill's camera (about 90)
  reward_mode: normalized_dense
  dense_reward: null          # TurnFaucet only (ms_faucet)

envs:
  rs_lift:
    simulator: robosuite
    task_id: Lift
    objects: [cube]
    spawn_xy: [[0.0, 0.0]]    # metres from the table centre
    spawn_yaw: [0.0]          # degrees
    tasks: {push: right}
  rs_stack:
    simulator: robosuite
    task_id: Stack
    objects: [cubeA, cubeB]   # red, green
    spawn_xy: [[0.0, -0.06], [0.0, 0.06]]
    spawn_yaw: [0.0, 0.0]
    tasks: {lift: up}
  ms_faucet:
    simulator: maniskill
    task_id: TurnFaucet-v1
    objects: [faucet_handle]
    model_id: "5007"          # PartNet-Mobility faucet
    spawn_xy: [[0.0, 0.0]]
    spawn_yaw: [0.0]
    tasks: {turn: success}
    # ManiSkill 3.0.1's TurnFaucet has no dense reward: ManiSkill2's shaped one (the paper's),
    # rebuilt in focus/envs/faucet_reward.py, with ManiSkill2's scales and weights.
    dense_reward: {reach_scale: 5.0, angle_scale: 2.0, turn_weight: 3.0, progress_weight: 5.0,
                   success: 10.0, points: 256}
    camera_pose: {eye: [0.35, 0.1, 0.4], target: [-0.05, 0.0, 0.08]}
  ms_banana:
    simulator: maniskill
    task_id: PickSingleYCB-v1
    objects: [banana]
    model_id: 011_banana
    spawn_xy: [[0.0, 0.0]]
    spawn_yaw: [0.0]
    tasks: {push: right, lift: up}
  ms_can:
    simulator: maniskill
    task_id: PickSingleYCB-v1
    objects: [master_chef_can]
    model_id: 002_master_chef_can
    spawn_xy: [[0.0, 0.0]]
    spawn_yaw: [0.0]
    tasks: {push: right, lift: up}

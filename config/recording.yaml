# Defaults of a recorded dataset's description: a dataset directory's own recording.yaml
# overrides any of these keys (focus.recordings.episodes; the mask sources' blocks:
# focus.masks.settings; docs/offline.md).
name: recording              # what the offline run's tables and figure call it
format: robomimic            # robomimic: one HDF5 file in robomimic's layout; npz: a folder of .npz
path: episodes.hdf5          # the file (robomimic) or folder (npz), relative to the dataset directory
camera: agentview            # robomimic: obs/<camera>_image, obs/<camera>_depth
depth: true                  # read depth (metres); false: the model's depth channel is a constant 0 m
proprio_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_qpos]  # robomimic low-dim obs, concatenated
objects: []                  # the objects' names, in the order of their masks (0..N-1; N background)
heldout_episodes: 1          # the last episodes (in the data's order) are only scored on
# The camera as a pinhole in the table-centre frame (metres), for each object's position from
# its masks and depth (the `code` protocol's world models need them; focus/geometry.py):
# {position: [x, y, z], rotation: 3 rows of camera-to-world (columns: right, down, forward),
#  intrinsics: [fx, fy, cx, cy] in pixels, image_size: [height, width]}; null: none.
camera_model: null
object_pos_visible: 0.4      # a position updates above this fraction of the most pixels seen
masks:                       # the `given` source: masks already in the data
  key: null                  # robomimic: obs/<key>; npz: <key>; null: the data has none
  ids: null                  # object i's label in the data; null: labels are already 0..N-1
colour:                      # the `colour` source: a prompted colour-and-connectivity tracker
  seed_radius: 2             # pixels around each prompt point whose colour is the object's
  threshold: 9.21            # squared Mahalanobis distance in chromaticity (chi-square, 2 dof, 99%)
  min_spread: 0.02           # floor of the colour model's standard deviation (chromaticity units)
  min_value: 0.1             # darker pixels (max channel, 0..1) have no reliable colour
  min_pixels: 4              # smaller connected components are noise
  max_jump: 0.125            # of the image's width: a farther component is not the object (hidden)
sam2:                        # the `sam2` source: SAM 2's video predictor
  config: configs/sam2.1/sam2.1_hiera_t.yaml  # a model config of the sam2 package
  checkpoint: null           # local path of its weights (never downloaded); required by `sam2`
  device: auto               # auto: CUDA when present
  image_size: 1024           # the model's input size (SAM 2 is trained at 1024; lower is faster)

"""Writes small self-made meshes in the directory layout ManiSkill loads its assets from.

The real YCB and PartNet assets cannot be downloaded on the development machines; these
stand-ins exercise the real loading path (ManiSkill's YCB actor builder and PartNet URDF
loader) with simple shapes of roughly the real objects' sizes.
"""

from __future__ import annotations

import json
from pathlib import Path

import trimesh

# Model-unit shape and ManiSkill's build scale of each object. The can has the real model's
# bounding box and scale (info_pick_v0.json of mani_skill2_ycb): 0.103 m across at scale 1,
# 0.072 m as built, inside the Panda's 0.08 m opening.
YCB_SHAPES = {
    "011_banana": (trimesh.creation.box(extents=(0.18, 0.04, 0.035)), 1.0),
    "002_master_chef_can": (
        trimesh.creation.cylinder(radius=0.051562, height=0.141795, sections=24),
        0.7,
    ),
}

FAUCET_FORWARD = 1.2  # model units (x ManiSkill's scale 0.169 = 0.2 m)

FAUCET_URDF = """<?xml version="1.0"?>
<robot name="faucet_{model_id}">
  <link name="base"/>
  <link name="link_1">
    <visual><geometry><mesh filename="base.obj"/></geometry></visual>
    <collision><geometry><mesh filename="base.obj"/></geometry></collision>
  </link>
  <joint name="joint_1" type="fixed">
    <parent link="base"/><child link="link_1"/>
  </joint>
  <link name="link_0">
    <visual><geometry><mesh filename="handle.obj"/></geometry></visual>
    <collision><geometry><mesh filename="handle.obj"/></geometry></collision>
  </link>
  <joint name="joint_0" type="revolute">
    <origin xyz="{forward} 0 0.9"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.5708"/>
    <parent link="link_1"/><child link="link_0"/>
  </joint>
</robot>
"""


def write_ycb(data_dir: Path) -> None:
    root = data_dir / "assets" / "mani_skill2_ycb"
    info = {}
    for model_id, (shape, scale) in YCB_SHAPES.items():
        mesh = shape.copy()
        mesh.apply_translation(-mesh.bounds.mean(axis=0))
        folder = root / "models" / model_id
        folder.mkdir(parents=True, exist_ok=True)
        mesh.export(folder / "collision.ply")
        mesh.export(folder / "textured.obj")
        bbox = {"min": mesh.bounds[0].tolist(), "max": mesh.bounds[1].tolist()}
        info[model_id] = {"bbox": bbox, "scales": [scale], "density": 1000}
    (root / "info_pick_v0.json").write_text(json.dumps(info))


def write_faucet(data_dir: Path, model_id: str = "5007") -> None:
    """One faucet in PartNet-Mobility units (ManiSkill scales it by the model's `scale`)."""
    folder = data_dir / "partnet_mobility" / "dataset" / model_id
    folder.mkdir(parents=True, exist_ok=True)
    base = trimesh.creation.box(extents=(0.3, 0.3, 0.9))
    # In front of the robot's rest pose, which reaches the scene origin.
    base.apply_translation((FAUCET_FORWARD, 0.0, 0.45))
    handle = trimesh.creation.box(extents=(0.8, 0.12, 0.12))
    handle.apply_translation((0.4, 0.0, 0.06))
    base.export(folder / "base.obj")
    handle.export(folder / "handle.obj")
    (folder / "mobility_cvx.urdf").write_text(
        FAUCET_URDF.format(model_id=model_id, forward=FAUCET_FORWARD)
    )


def write_all(data_dir: Path) -> None:
    write_ycb(data_dir)
    write_faucet(data_dir)

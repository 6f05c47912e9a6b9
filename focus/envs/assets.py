"""ManiSkill asset check and download: the YCB set and the one PartNet faucet model in use.

Paths follow ManiSkill's layout under `$MS_ASSET_DIR/data` (default `~/.maniskill/data`),
read at call time. Nothing here imports ManiSkill except `download_assets`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from focus.envs.config import YCB_TASK, EnvConfig, ManiSkillSim
from focus.errors import MissingAssetsError

YCB_DIR = Path("assets") / "mani_skill2_ycb"
YCB_INFO = YCB_DIR / "info_pick_v0.json"
FAUCET_DIR = Path("partnet_mobility") / "dataset"
DOWNLOAD_COMMAND = "focus assets download"


def asset_root() -> Path:
    """ManiSkill's data directory, as ManiSkill computes it."""
    base = os.environ.get("MS_ASSET_DIR", os.path.join(os.path.expanduser("~"), ".maniskill"))
    return Path(base) / "data"


@dataclass(frozen=True)
class AssetNeed:
    """One ManiSkill data source an env needs, with the files that prove it is present."""

    source_id: str  # the id in ManiSkill's DATA_SOURCES
    files: tuple[Path, ...]


def needs(config: EnvConfig) -> list[AssetNeed]:
    """The assets env `config` loads; none for robosuite envs."""
    if config.simulator != "maniskill":
        return []
    assert isinstance(config.sim, ManiSkillSim)
    model_id = config.sim.model_id
    if config.task_id == YCB_TASK:
        model = YCB_DIR / "models" / model_id
        files = (YCB_INFO, model / "collision.ply", model / "textured.obj")
        return [AssetNeed("ycb", files)]
    urdf = FAUCET_DIR / model_id / "mobility_cvx.urdf"
    return [AssetNeed(f"partnet_mobility/{model_id}", (urdf,))]


def missing_files(config: EnvConfig) -> list[Path]:
    root = asset_root()
    return [root / f for need in needs(config) for f in need.files if not (root / f).exists()]


def check_assets(config: EnvConfig) -> None:
    """Raises `MissingAssetsError` naming the command to run when an asset is missing."""
    missing = missing_files(config)
    if missing:
        listed = "\n  ".join(str(p) for p in missing)
        raise MissingAssetsError(
            f"env '{config.name}' needs ManiSkill assets that are not on disk:\n  {listed}\n"
            f"Run `{DOWNLOAD_COMMAND} --env {config.name}` (downloads into {asset_root()}; "
            "set MS_ASSET_DIR to use another directory)."
        )


def download_assets(configs: list[EnvConfig]) -> list[str]:
    """Downloads, without prompting, every missing data source of `configs`; returns their ids."""
    import mani_skill
    from mani_skill.utils import download_asset
    from mani_skill.utils.assets import DATA_SOURCES

    if Path(mani_skill.ASSET_DIR) != asset_root():
        raise MissingAssetsError(
            f"ManiSkill was imported with asset dir {mani_skill.ASSET_DIR}, "
            f"but MS_ASSET_DIR now points to {asset_root()}"
        )
    fetched = []
    for config in configs:
        if not missing_files(config):
            continue
        for need in needs(config):
            if need.source_id not in fetched:
                download_asset.download(DATA_SOURCES[need.source_id], non_interactive=True)
                fetched.append(need.source_id)
    return fetched

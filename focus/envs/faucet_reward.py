"""A shaped reward for TurnFaucet, for the dense Turn Faucet task.

ManiSkill 3.0.1 ships TurnFaucet with a sparse reward only. The paper's dense task ran on
ManiSkill2's TurnFaucet, whose shaped reward has three terms, rebuilt here: reaching (the
fingers' distance to the handle), how close the handle is to its target angle, and the
progress towards it since the previous frame; success pays a fixed reward instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from focus.config import NonNegativeFloat, PositiveFloat, PositiveInt

if TYPE_CHECKING:  # tensor methods only: the env config imports this module without torch
    import torch


@dataclass(frozen=True)
class FaucetReward:
    """Term scales and weights (config/envs.yaml, `ms_faucet.dense_reward`)."""

    reach_scale: PositiveFloat  # 1/m inside tanh: reach = 1 - tanh(reach_scale * distance)
    angle_scale: PositiveFloat  # 1/rad inside tanh, for the turn and progress terms
    turn_weight: NonNegativeFloat
    progress_weight: NonNegativeFloat
    success: PositiveFloat  # the reward on success, and the normaliser of the normalised reward
    points: PositiveInt  # surface points sampled per link for the finger-handle distance

    def __call__(
        self,
        distance: torch.Tensor,
        angle_to_go: torch.Tensor,
        previous_angle_to_go: torch.Tensor,
        success: torch.Tensor,
    ) -> torch.Tensor:
        """All inputs (B,): metres, radians left to the target now and one frame before, bool."""
        reach = 1 - (self.reach_scale * distance).tanh()
        turn = self.turn_weight * (1 - (self.angle_scale * angle_to_go.clamp(min=0)).tanh())
        # Progress: the angle left shrinking before the target, growing past it, earns reward.
        change = (self.angle_scale * (angle_to_go - previous_angle_to_go)).tanh()
        progress = self.progress_weight * change.where(angle_to_go <= 0, -change)
        shaped = reach + turn + progress
        return shaped.where(~success, self.success)


def min_distance(first: torch.Tensor, second: torch.Tensor) -> torch.Tensor:
    """(B, P, 3), (B, Q, 3) -> (B,) smallest distance between a point of each set."""
    return (first[:, :, None] - second[:, None]).norm(dim=-1).flatten(1).min(-1).values


def transform(points: torch.Tensor, matrices: torch.Tensor) -> torch.Tensor:
    """Link-frame points (P, 3) through per-env 4x4 poses (B, 4, 4) -> (B, P, 3)."""
    return points @ matrices[:, :3, :3].transpose(1, 2) + matrices[:, None, :3, 3]

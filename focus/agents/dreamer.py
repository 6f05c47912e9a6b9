"""DreamerV2: the global image decoder and no exploration reward."""

from __future__ import annotations

from focus.agents.agent import Agent


class Dreamer(Agent):
    """Acts with its task actor in every mode."""

"""Experience storage."""

from focus.data.replay import Replay

__all__ = ["Replay"]

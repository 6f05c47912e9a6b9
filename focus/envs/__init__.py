"""Object-centric manipulation environments behind one interface (`make_env`)."""

from focus.envs.registry import env_names, make_env

__all__ = ["env_names", "make_env"]

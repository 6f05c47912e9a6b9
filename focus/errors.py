"""Errors meant for users: each message says what went wrong and what to do about it."""


class FocusError(Exception):
    """Base class; the CLI prints these without a traceback and exits non-zero."""


class ConfigError(FocusError):
    """A configuration file or override has a wrong key, type or value."""


class UnknownEnvError(FocusError):
    """An environment name that is not registered."""


class InvalidActionError(FocusError):
    """An action of the wrong shape or with non-finite values."""


class MissingAssetsError(FocusError):
    """Simulator assets (ManiSkill YCB objects, PartNet faucet) are not on disk."""


class EnvCheckError(FocusError):
    """An environment failed its data check (shapes, dtypes, visible objects)."""


class TrainingDivergedError(FocusError):
    """A loss became NaN or infinite."""


class CheckpointError(FocusError):
    """No readable checkpoint where one was expected."""


class EnvWorkerError(FocusError):
    """An env worker process crashed, was killed or stopped answering."""

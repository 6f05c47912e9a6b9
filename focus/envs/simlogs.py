"""Simulator log messages: errors only, unless `FOCUS_VERBOSE=1` (or `focus --verbose`)."""

from __future__ import annotations

import logging
import os

VERBOSE_ENV = "FOCUS_VERBOSE"


def _errors_only(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.ERROR


def quiet_logger(name: str) -> None:
    """Drops the records below ERROR of logger `name`, unless $FOCUS_VERBOSE is set (not 0).

    Call it before the simulator is imported: robosuite warns while it is imported and sets
    its logger's level then, so this is a filter, which that leaves in place."""
    if os.environ.get(VERBOSE_ENV, "0") not in ("", "0"):
        return
    logging.getLogger(name).addFilter(_errors_only)

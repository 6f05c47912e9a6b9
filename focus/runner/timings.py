"""Wall time per part of a run (acting, updates, evaluation, ...), for the summary and
the loop benchmark."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator


class Timings:
    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextlib.contextmanager
    def __call__(self, part: str) -> Iterator[None]:
        """Adds the time spent in the `with` block to `part`."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add(part, time.perf_counter() - start)

    def add(self, part: str, seconds: float) -> None:
        self.seconds[part] = self.seconds.get(part, 0.0) + seconds

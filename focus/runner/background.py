"""One job at a time beside the loop: the learner's update, an evaluation, a checkpoint write.

A `Background` task runs its job on a thread of its own (`threaded`) or at once in the
caller's thread, behind the same calls, so the training loop is one piece of code with or
without overlap. A threaded job's exception comes back from `result()`, in the loop's
thread; an inline job's from `start()`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any


class Background:
    def __init__(self, name: str, threaded: bool) -> None:
        self.name = name
        self._executor = ThreadPoolExecutor(1, thread_name_prefix=name) if threaded else None
        self._job: Future | None = None
        self.seconds = 0.0  # the jobs' own time, wherever they ran

    def start(self, job: Callable[..., Any], *args: Any) -> None:
        """Starts `job(*args)`; the previous job's result must have been taken."""
        if self._job is not None:
            raise RuntimeError(f"{self.name}: a job is already pending")
        if self._executor is None:  # an error is raised here, at once, as before overlap
            done: Future = Future()
            done.set_result(self._timed(job, *args))
            self._job = done
        else:
            self._job = self._executor.submit(self._timed, job, *args)

    def _timed(self, job: Callable[..., Any], *args: Any) -> Any:
        began = time.perf_counter()
        try:
            return job(*args)
        finally:
            self.seconds += time.perf_counter() - began

    @property
    def threaded(self) -> bool:
        return self._executor is not None

    @property
    def pending(self) -> bool:
        return self._job is not None

    def done(self) -> bool:
        """A job was started, and has finished (its result waits to be taken)."""
        return self._job is not None and self._job.done()

    def result(self) -> Any:
        """Waits for the pending job and returns what it returned (None without one)."""
        job, self._job = self._job, None
        return None if job is None else job.result()

    def close(self) -> None:
        """Waits for a running job (its result is dropped) and ends the thread."""
        self._job = None
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)

"""Run independent evaluation jobs serially, on local processes or on a Dask distributed cluster.

Every job of an evaluation grid (scenario, policy, seed, parameter overrides) is deterministic by its
seed and shares nothing with the others, so where it runs does not change its numbers: results are
returned in the grid's order whatever order they finish in (``execute``).  Local processes start from
a fresh interpreter (``forkserver``), never from a copy of the caller's state; a cluster's workers import
the same packages (``dask worker`` started from ``scripts/env.sh``).  ``ProgressBar`` draws one updating
line on a terminal and stays quiet otherwise.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import IO, Any, TypeVar

import numpy as np

T = TypeVar("T")
R = TypeVar("R")


def default_jobs() -> int:
    """Local worker processes when --jobs is not given: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def parse_seeds(text: str) -> list[int]:
    """'0-9', '0,3,5' or '0-2,7' -> the seeds in that order, each once (ValueError when malformed)."""
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m:
            raise ValueError(f"bad --seeds {text!r}: expected e.g. 0-9, 0,3,5 or 0-2,7")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise ValueError(f"bad --seeds range {part!r}: the end is before the start")
        out += [s for s in range(lo, hi + 1) if s not in out]
    return out


def t_interval(values: Iterable[float], level: float = 0.95) -> tuple[float, float, float, int]:
    """(mean, lower, upper, n) of the finite values: Student's t interval of the mean over seeds (NaN
    bounds from one value: nothing is known of the spread)."""
    from scipy import stats

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    n = int(v.size)
    if n == 0:
        return float("nan"), float("nan"), float("nan"), 0
    mean = float(v.mean())
    if n == 1:
        return mean, float("nan"), float("nan"), 1
    half = float(stats.t.ppf(0.5 + 0.5 * level, n - 1)) * float(v.std(ddof=1)) / math.sqrt(n)
    return mean, mean - half, mean + half, n


class ProgressBar:
    """One line over the grid, redrawn in place on a terminal (`12/40 runs [####....] 30 % 1:02 eta 2:24`);
    nothing at all when the stream is not a terminal (a log file, a test)."""

    def __init__(self, total: int, stream: IO[str] | None = None, width: int = 24) -> None:
        self.total, self.done, self.width = total, 0, width
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self._draw("")

    @staticmethod
    def _clock(t_s: float) -> str:
        s = round(t_s)
        return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"

    def _draw(self, last: str) -> None:
        if not self.enabled:
            return
        frac = self.done / self.total if self.total else 1.0
        fill = round(frac * self.width)
        el = time.monotonic() - self.t0
        eta = f" eta {self._clock(el / self.done * (self.total - self.done))}" if self.done else ""
        line = (f"{self.done}/{self.total} runs [{'#' * fill}{'.' * (self.width - fill)}] "
                f"{100 * frac:3.0f} % {self._clock(el)}{eta}  {last}")
        self.stream.write("\r" + line[:118].ljust(118))
        self.stream.flush()

    def step(self, last: str = "") -> None:
        self.done += 1
        self._draw(last)

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def execute(fn: Callable[[T], R], items: Sequence[T], jobs: int = 1, cluster: str | None = None,
            on_done: Callable[[int, R], Any] | None = None) -> list[Any]:
    """fn(item) for every item, in the items' order (or what ``on_done`` keeps of each).

    ``cluster`` (a Dask scheduler address, tcp://host:port) runs them on that cluster's workers;
    otherwise ``jobs`` > 1 runs them on that many local processes and 1 in this process, one after
    another.  ``fn`` must be a module-level function (it is pickled by reference) and should catch its
    own errors (an exception here ends the sweep).  ``on_done(index, result)`` is called in this process
    as each one finishes (in finishing order); what it returns is kept in the result's place (a sweep
    keeps the numbers and drops the logs, once saved)."""
    results: list[Any] = [None] * len(items)

    def done(i: int, r: R) -> None:
        results[i] = r if on_done is None else on_done(i, r)

    if cluster is not None:
        from distributed import Client, as_completed

        with Client(cluster) as client:
            futures = {client.submit(fn, item, pure=False): i for i, item in enumerate(items)}
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
                fut.release()
        return results
    if jobs <= 1 or len(items) <= 1:
        for i, item in enumerate(items):
            done(i, fn(item))
        return results
    ctx = multiprocessing.get_context("forkserver")
    with ProcessPoolExecutor(max_workers=min(jobs, len(items)), mp_context=ctx) as pool:
        pending = {pool.submit(fn, item): i for i, item in enumerate(items)}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                done(pending.pop(fut), fut.result())
    return results

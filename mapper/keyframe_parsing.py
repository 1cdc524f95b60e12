"""Keyframe parsing, in this process or in a worker process beside the mapping loop.

The per-frame parser (``frame_parser``) is the mapper's most expensive step
and needs nothing from the graph, so ``floorplan map`` runs it in a second
process while the first tracks odometry and updates the graph: both cores
busy. Results come back in submission order, each exactly ``lag`` keyframes
after its own (the loop waits for it then): so memory stays bounded, and
the graph takes every parse at the same point of the sequence however
fast the worker happens to be. Taking results whenever they were done
made a run depend on the machine's load: the same tour mapped on a busy
machine took other associations and ended in a visibly different plan.

The worker returns the small :class:`~mapper.observe.KeyframeObservation`
(planes, stretches, floor fan), not the whole ``FrameParse``: it is the
only thing the mapper keeps.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import time
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor

from mapper.config import Config

_SINGLE_THREAD_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_worker_config: Config | None = None


def parse_keyframe(frame, config: Config, stages: bool = False):
    """Parse one frame and reduce it to what the mapper keeps.

    With ``stages``, a fourth value: the parser's label images at half
    resolution, ``{"segments", "planes", "layout"}`` (for a viewer).

    Returns
    -------
    observation : KeyframeObservation or None
        None when the frame has no recoverable floor.
    reason : str
        The parser's reason for an empty result ('' otherwise).
    parse_ms : float
        Wall time of parse and reduction, milliseconds.
    """
    from frame_parser.pipeline import parse_frame
    from mapper.observe import observe

    started = time.perf_counter()
    parse = parse_frame(frame, config.parser, config.sensor)
    observation = observe(parse, config.mapper.plan.max_range_m, config.mapper.plan.max_inferred_m)
    elapsed_ms = 1000.0 * (time.perf_counter() - started)
    if not stages:
        return observation, parse.reason, elapsed_ms
    images = {"segments": parse.segmentation.labels[::2, ::2].copy(), "planes": parse.planes.labels[::2, ::2].copy(),
              "layout": parse.layout_labels[::2, ::2].copy()}
    return observation, parse.reason, elapsed_ms, images


def _initialize(config: Config, stages: bool = False) -> None:
    global _worker_config, _worker_stages
    _worker_config, _worker_stages = config, stages
    import frame_parser.pipeline  # noqa: F401  (import cost paid before the first keyframe)


_worker_stages = False


def _parse_in_worker(frame):
    return parse_keyframe(frame, _worker_config, _worker_stages)


def _ready() -> int:
    return os.getpid()


@contextlib.contextmanager
def _single_threaded_blas():
    """A child started inside this block runs numpy's BLAS on one thread.

    Otherwise OpenBLAS starts a thread per core in the worker, and these
    fight the mapping loop for the other core (measured: the parser's plane
    stage 6x slower).
    """
    saved = {name: os.environ.get(name) for name in _SINGLE_THREAD_ENV}
    os.environ.update({name: "1" for name in _SINGLE_THREAD_ENV})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


class _Done:
    """A finished result with the interface of a Future."""

    def __init__(self, value) -> None:
        self._value = value

    def done(self) -> bool:
        return True

    def result(self):
        return self._value


class KeyframeParser:
    """Parse keyframes in order, in ``workers`` processes (0: in this process).

    Parameters
    ----------
    config : Config
    workers : int
        Worker processes; 0 parses synchronously in the caller.
    lag : int
        A keyframe's result is returned by the :meth:`submit` of the keyframe
        this many later (which waits for it); in-process parsing keeps the
        same lag, so that both map alike.
    stages : bool
        Results carry the parser's label images too (see :func:`parse_keyframe`).

    Examples
    --------
    >>> with KeyframeParser(config, workers=1) as parser:          # doctest: +SKIP
    ...     for key, frame in keyframes:
    ...         for done_key, (observation, reason, ms) in parser.submit(key, frame):
    ...             use(done_key, observation)
    ...     for done_key, result in parser.drain():
    ...         use(done_key, result[0])
    """

    def __init__(self, config: Config, workers: int = 1, lag: int = 1, stages: bool = False) -> None:
        self.config = config
        self.stages = stages
        self.lag = max(1, int(lag))
        self._pending: deque[tuple[int, Future | _Done]] = deque()
        self._pool = None
        if workers > 0:
            with _single_threaded_blas():
                self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=_initialize, initargs=(config, stages))
                self._pool.submit(_ready).result()  # start the worker now, with the environment above

    def submit(self, key: int, frame) -> list:
        """Queue ``frame`` (keyframe ``key``); return the result of the keyframe ``lag`` before it, if any."""
        if self._pool is None:
            self._pending.append((key, _Done(parse_keyframe(frame, self.config, self.stages))))
        else:
            self._pending.append((key, self._pool.submit(_parse_in_worker, frame)))
        ready = []
        while len(self._pending) > self.lag:
            done_key, future = self._pending.popleft()
            ready.append((done_key, future.result()))
        return ready

    def drain(self) -> list:
        """Wait for every queued keyframe; return their results, oldest first."""
        ready = [(key, future.result()) for key, future in self._pending]
        self._pending.clear()
        return ready

    def close(self) -> None:
        if self._pool is not None:
            for _, future in self._pending:
                future.cancel()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> "KeyframeParser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

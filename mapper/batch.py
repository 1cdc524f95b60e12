"""Many sequences mapped in parallel on a Dask cluster, one task per sequence.

``floorplan batch`` is ``floorplan map`` (and ``floorplan eval`` when the
source has ground truth) over a list of sources. Each sequence is one Dask
task that writes what ``floorplan map`` writes into ``OUT/<name>/``; results
are gathered as they complete, and a sequence that fails is reported, not
fatal: an input problem (a :class:`FloorplanError`) as its one-line message,
anything else as a bug with its type, message and traceback
(``OUT/<name>/error.txt``). ``OUT/batch_summary.json`` holds every
sequence's figures and is rewritten after each one completes, so a batch
that is stopped still leaves the figures of what finished.

Dask, not a process pool of our own: its scheduler runs the same code on a
:class:`distributed.LocalCluster` or on an existing cluster of many machines
(the caller passes the :class:`distributed.Client`). On a cluster of several
machines, sources, ``--camera`` and the output folder must be at the same
paths on every worker (a shared file system).

Each task maps with ``mapper.parse_workers = 0``: Dask's worker processes are
daemonic and cannot start the parse worker process, and one sequence per
single-threaded worker already keeps its core busy.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from frame_parser.errors import FloorplanError, InputError
from mapper.config import Config

SUMMARY_NAME = "batch_summary.json"
STATUSES = ("ok", "failed", "bug", "pending")
"""ok: mapped; failed: the project refused the input (a FloorplanError); bug: anything else (or a lost worker);
pending: not finished yet (only in the summary written while the batch runs)."""


@dataclass(frozen=True)
class SequenceResult:
    """One sequence of a batch: where it went and its figures.

    Figures are None when the sequence failed; the scores are None too when
    the source has no ground truth (walls and rooms need a simulated
    building's ``gt/``).
    """

    name: str
    """Folder of this sequence's outputs under the batch output folder."""
    source: str
    """The SOURCE as given."""
    status: str
    """One of :data:`STATUSES`."""
    error: str = ""
    """One line: the FloorplanError's message, or 'Type: message' for a bug; '' when ok."""
    frames: int | None = None
    skipped: int | None = None
    """Frames the reader skipped (unreadable files; their reasons are in the sequence's summary.json)."""
    keyframes: int | None = None
    walls: int | None = None
    rooms: int | None = None
    doors: int | None = None
    seconds: float | None = None
    """Wall time of the mapping (not of opening the source or writing), s."""
    frames_per_s: float | None = None
    ate_rmse_m: float | None = None
    """ATE RMSE of the graph's trajectory, m."""
    wall_f1: float | None = None
    room_mean_iou: float | None = None
    eval_error: str = ""
    """Why a source with ground truth could not be scored ('' otherwise); the map itself is fine."""


@dataclass(frozen=True)
class BatchResult:
    """Every sequence of a batch, in the order given."""

    sequences: tuple[SequenceResult, ...]
    seconds: float
    """Wall time of the whole batch, s."""
    scheduler: str
    """Address of the Dask scheduler that ran it."""
    workers: int
    """Workers the cluster had when the batch started."""

    @property
    def failed(self) -> tuple[SequenceResult, ...]:
        return tuple(s for s in self.sequences if s.status != "ok")

    def to_dict(self) -> dict:
        return {"schema": "batch_summary/1", "scheduler": self.scheduler, "workers": self.workers,
                "seconds": round(self.seconds, 2), "sequences": len(self.sequences),
                "ok": len(self.sequences) - len(self.failed), "failed": len(self.failed),
                "results": [dataclasses.asdict(s) for s in self.sequences]}


def sequence_names(sources: list[str]) -> list[str]:
    """A unique output folder name per source, from its path: the last component (without .mcap / .toml),
    with parent folders prepended until the names differ (``b1/seq``, ``b2/seq`` -> ``b1_seq``, ``b2_seq``).

    Raises
    ------
    InputError
        The same source is given twice.
    """
    seen = set()
    for source in sources:
        key = os.path.normpath(os.path.abspath(source)) if not source.startswith("synthetic:") else source
        if key in seen:
            raise InputError(f"{source}: given twice")
        seen.add(key)

    def parts(source: str) -> list[str]:
        if source.startswith("synthetic:"):
            return [source.replace(":", "_")]
        items = [p for p in Path(source.rstrip("/\\") or source).parts if p not in ("/", "..", ".")]
        if items and Path(items[-1]).suffix.lower() in (".mcap", ".toml"):
            items[-1] = Path(items[-1]).stem
        return [re.sub(r"[^A-Za-z0-9._-]+", "_", p).strip("._") or "sequence" for p in items] or ["sequence"]

    split = [parts(s) for s in sources]
    depth = [1] * len(sources)
    while True:
        names = ["_".join(p[-d:]) for p, d in zip(split, depth)]
        clashes = {n for n in names if names.count(n) > 1}
        grown = False
        for i, name in enumerate(names):
            if name in clashes and depth[i] < len(split[i]):
                depth[i] += 1
                grown = True
        if not grown:
            break
    counts: dict[str, int] = {}
    unique = []
    for name in names:  # alike but for their root (/data/s and data/s): numbered
        counts[name] = counts.get(name, 0) + 1
        unique.append(name if counts[name] == 1 else f"{name}-{counts[name]}")
    return unique


def map_one(source: str, out_dir: str, config: Config, camera: str | None = None, poses: str = "odometry",
            every: int = 1, limit: int | None = None) -> SequenceResult:
    """Map one source into ``out_dir`` as ``floorplan map`` does, and score it when it has ground truth.

    Raises what :func:`mapper.session.map_sequence` raises; :func:`_task` is the Dask task around it.
    """
    from mapper.cli.common import prepare_out_dir
    from mapper.config import write_resolved
    from mapper.export.outputs import map_summary, write_map
    from mapper.session import map_sequence
    from mapper.sources import open_source

    config = dataclasses.replace(config, mapper=dataclasses.replace(config.mapper, parse_workers=0))
    name = Path(out_dir).name
    opened = open_source(source, camera, config)
    out = prepare_out_dir(out_dir)
    write_resolved(config, out)
    started = time.perf_counter()
    result = map_sequence(opened, config, poses, every, limit)
    elapsed = time.perf_counter() - started
    write_map(result, out)
    summary = map_summary(result, opened, poses, elapsed)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    figures = dict(name=name, source=source, status="ok", frames=summary["frames"],
                   skipped=len(summary["skipped"]), keyframes=summary["keyframes"],
                   walls=summary["walls"], rooms=summary["rooms"], doors=summary["doors"],
                   seconds=summary["seconds"], frames_per_s=summary["frames_per_s"])
    if opened.has_ground_truth:
        figures.update(_scores(source, opened, result, out))
    return SequenceResult(**figures)


def _task(source: str, out_dir: str, *args) -> SequenceResult:
    """:func:`map_one` on a worker. A FloorplanError is the input's fault and comes back as a value (no
    'Compute Failed' in the worker's log); any other exception travels to the client as the bug it is."""
    try:
        return map_one(source, out_dir, *args)
    except FloorplanError as error:
        return SequenceResult(Path(out_dir).name, source, "failed", _one_line(str(error)))


def _scores(source: str, opened, result, out: Path) -> dict:
    """ATE, wall F1 and room IoU of a finished map, for the summary (and ``eval.json``)."""
    import numpy as np

    from mapper.evaluation.plan import evaluate_map
    from mapper.evaluation.trajectory import absolute_trajectory_error

    try:
        if Path(source).exists():  # a recording or a simulated folder: what `floorplan eval OUT SOURCE` prints
            scores = evaluate_map(out, source)
            (out / "eval.json").write_text(json.dumps(scores, indent=1) + "\n")
            graph = scores["graph"]
            return {"ate_rmse_m": graph["ate_rmse_m"], "wall_f1": graph.get("wall_f1"),
                    "room_mean_iou": graph.get("room_mean_iou")}
        # Rendered on the fly (synthetic:SEED, a spec): evaluate_map would re-open it with the default config,
        # which may be another camera path; the open source's own ground truth is the right one.
        gt = [opened.ground_truth_pose(i) for i in range(len(opened))]
        gt_poses = np.array([p if p is not None else np.full((4, 4), np.nan) for p in gt])
        ate = absolute_trajectory_error(result.timestamps, result.world_from_camera, opened.timestamps, gt_poses)
        return {"ate_rmse_m": ate.rmse_m}
    except (FloorplanError, ValueError) as error:  # too few poses pair in time, a malformed gt/ file
        return {"eval_error": _one_line(str(error))}


def map_batch(sources: list[str], out_dir: str | Path, config: Config, client, *, camera: str | None = None,
              poses: str = "odometry", every: int = 1, limit: int | None = None,
              on_result=None) -> BatchResult:
    """Map every source on the Dask cluster of ``client``, one task per sequence.

    Parameters
    ----------
    sources : list of str
        Anything ``floorplan map`` takes as SOURCE (paths as the workers see them).
    out_dir : path
        Created if missing; each sequence writes to ``out_dir/<name>/`` (:func:`sequence_names`),
        the batch to ``out_dir/batch_summary.json``.
    config : Config
        For every sequence (``mapper.parse_workers`` is set to 0 on the workers).
    client : distributed.Client
    on_result : callable, optional
        Called with each :class:`SequenceResult` as it completes.

    Raises
    ------
    InputError
        No sources, a source given twice, or an output folder that cannot be written.
    """
    from distributed import as_completed

    from mapper.cli.common import prepare_out_dir

    if not sources:
        raise InputError("no SOURCE given")
    sources = [str(s) for s in sources]
    names = sequence_names(sources)
    # Absolute paths: a remote worker's working folder is not ours (on a shared file system the paths agree).
    out = prepare_out_dir(out_dir).absolute()
    tasks = [s if s.startswith("synthetic:") else str(Path(s).absolute()) for s in sources]
    camera = str(Path(camera).absolute()) if camera is not None else None
    started = time.perf_counter()
    workers = len(client.scheduler_info().get("workers", {}))
    futures = {}
    for source, task, name in zip(sources, tasks, names):
        # pure=False: a source mapped again (a fixed recording, same path) must run again, not hit a cache.
        future = client.submit(_task, task, str(out / name), config, camera, poses, every, limit,
                               key=f"floorplan-batch-{name}-{time.time_ns()}", pure=False, retries=0)
        futures[future] = (source, name)
    done: dict[str, SequenceResult] = {}

    def summary() -> BatchResult:
        ordered = tuple(done.get(n) or SequenceResult(n, s, "pending") for s, n in zip(sources, names))
        return BatchResult(ordered, time.perf_counter() - started, str(client.scheduler.address), workers)

    for future in as_completed(futures):
        source, name = futures[future]
        result = _collect(future, source, name, out / name)
        done[name] = result
        if on_result is not None:
            on_result(result)
        if len(done) < len(sources):
            write_summary(summary(), out)
    batch = summary()
    write_summary(batch, out)
    return batch


def _collect(future, source: str, name: str, folder: Path) -> SequenceResult:
    """The finished future as a SequenceResult; a failure's message (and a bug's traceback) in error.txt."""
    trace = ""
    if future.status == "finished":
        result = dataclasses.replace(future.result(), source=source)  # as given, not the absolute path sent
    elif future.status == "cancelled":
        result = SequenceResult(name, source, "bug", "cancelled (the scheduler dropped the task)")
    else:
        exception = future.exception()  # the task's own exception, or KilledWorker when its worker died
        result = SequenceResult(name, source, "bug", _one_line(f"{type(exception).__name__}: {exception}"))
        trace = "".join(traceback.format_exception(type(exception), exception, future.traceback()))
    if result.status != "ok" and folder.parent.is_dir():
        folder.mkdir(exist_ok=True)
        text = f"{source}: {result.status}: {result.error}\n" + (f"\n{trace}" if trace else "")
        (folder / "error.txt").write_text(text)
    return result


def _one_line(text: str) -> str:
    return " ".join(text.split()) or "(no message)"


def write_summary(batch: BatchResult, out_dir: str | Path) -> Path:
    """``batch_summary.json`` (schema ``batch_summary/1``), replaced atomically."""
    path = Path(out_dir) / SUMMARY_NAME
    partial = path.with_suffix(".json.part")
    partial.write_text(json.dumps(batch.to_dict(), indent=1) + "\n")
    os.replace(partial, path)
    return path


def format_table(batch: BatchResult) -> str:
    """The summary as a text table, one row per sequence, then each failure's message."""
    header = ("sequence", "status", "frames", "skipped", "keyframes", "walls", "rooms", "doors", "frames/s",
              "ATE cm", "wall F1", "room IoU")

    def cell(value, scale=1.0, digits=None):
        if value is None:
            return "-"
        return f"{scale * value:.{digits}f}" if digits is not None else str(value)

    rows = [header]
    for s in batch.sequences:
        rows.append((s.name, s.status, cell(s.frames), cell(s.skipped), cell(s.keyframes), cell(s.walls), cell(s.rooms),
                     cell(s.doors), cell(s.frames_per_s, digits=1), cell(s.ate_rmse_m, 100.0, 2),
                     cell(s.wall_f1, digits=2), cell(s.room_mean_iou, digits=2)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()
             for r in rows]
    ok = len(batch.sequences) - len(batch.failed)
    lines.append(f"{ok} of {len(batch.sequences)} sequences mapped in {batch.seconds:.1f} s "
                 f"on {batch.scheduler} ({batch.workers} workers)")
    lines += [f"{s.status}: {s.name}: {s.error}" for s in batch.failed]
    lines += [f"not scored: {s.name}: {s.eval_error}" for s in batch.sequences if s.eval_error]
    return "\n".join(lines)

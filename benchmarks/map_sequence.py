"""Speed and scale of the mapper, end to end and per component.

    python benchmarks/map_sequence.py [--source SOURCE] [--frames 1200] [--poses odometry|gt] [--json PATH]

Without ``--source`` it simulates a tour of the embedded office_corridor
building at 30 Hz (``--frames`` of it, rendered before any timing) and maps
it. Reports frames per second end to end, the median milliseconds per
component (odometry per frame; parse and graph per keyframe), the iSAM2
update time around 100, 500 and 1,000 keyframes (it should stay flat as the
map grows) — in the run, and again on the graph alone: the run's last
checkpoint's graph journal replayed three times (the same iSAM2 calls, the
fastest of the three per call), which leaves out what the rest of the loop
does to the caches and the second core — and the resident memory of the mapping process and of the
parse worker (checkpoints are saved as ``floorplan map`` saves them, and
timed): sampled at 1,000, 5,000 and 10,000 frames (it should stay
bounded: no per-frame images are kept) and at its peak. ``--workers 0`` parses in the mapping loop (one core), the
default 1 in a worker process beside it (both cores).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


class Repeated:
    """A frame source played ``times`` times in a row, timestamps and frame indices running on."""

    def __init__(self, source, times: int) -> None:
        import numpy as np

        self.source, self.n = source, len(source)
        period = source.duration_s + (source.duration_s / max(self.n - 1, 1))
        self.timestamps = np.concatenate([source.timestamps + k * period for k in range(times)])
        self.intrinsics, self.path = source.intrinsics, source.path
        self.has_ground_truth = source.has_ground_truth
        self.skipped = source.skipped

    def __len__(self) -> int:
        return len(self.timestamps)

    def __getitem__(self, index: int):
        import dataclasses

        return dataclasses.replace(self.source[index % self.n], index=index, timestamp=float(self.timestamps[index]))

    def ground_truth_pose(self, index: int):
        return self.source.ground_truth_pose(index % self.n)

    def frames(self, every: int = 1, limit: int | None = None, start: int = 0):
        for count, index in enumerate(range(start, len(self), every)):
            if limit is not None and count >= limit:
                return
            yield self[index]


def rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` now, MB (Linux /proc; 0 where unreadable)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return round(int(line.split()[1]) / 1024.0, 1)
    except OSError:
        pass
    return 0.0


def children() -> list[int]:
    """Process ids of this process's children (the parse worker among them)."""
    pids = []
    for task in Path("/proc/self/task").glob("*"):
        try:
            pids += [int(p) for p in (task / "children").read_text().split()]
        except OSError:
            continue
    return pids


def per_100(values) -> list[float]:
    """Median of each run of 100 values (ms), rounded."""
    return [round(float(np.median(values[n:n + 100])), 3) for n in range(0, len(values) - 99, 100)]


def replay_graph(checkpoint: Path, config, repeats: int = 3) -> dict:
    """iSAM2 update and back-substitution per 100 keyframes of the checkpointed graph, replayed alone.

    The fastest of ``repeats`` replays per call: the graph's own cost, without the noise of a shared
    machine. Empty when the run left no checkpoint.
    """
    import pickle

    from mapper.graph import WallGraph

    if not checkpoint.is_file():
        return {}
    with open(checkpoint, "rb") as handle:
        journal = pickle.load(handle)["graph_journal"]
    graphs = [WallGraph.replay(config.mapper.graph, journal) for _ in range(repeats)]
    return {"update": per_100(np.min([g.update_ms for g in graphs], axis=0)),
            "estimate": per_100(np.min([g.estimate_ms for g in graphs], axis=0))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", help="a recording (default: simulate the office_corridor tour)")
    parser.add_argument("--frames", type=int, default=1200, help="frames to simulate (default 1200)")
    parser.add_argument("--poses", choices=("odometry", "gt"), default="odometry")
    parser.add_argument("--workers", type=int, default=1, help="parse worker processes (0: in the loop)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="play the recording this many times in a row (a tour that ends where it starts "
                             "becomes a long run with revisits: how the graph scales)")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides (e.g. [mapper.graph] settings)")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()

    import dataclasses

    from mapper.config import load_config
    from mapper.session import map_sequence
    from mapper.sources import open_source
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.writer import write_simulation

    config = load_config(args.config)
    config = dataclasses.replace(config, mapper=dataclasses.replace(config.mapper, parse_workers=args.workers))
    source_name = args.source
    if source_name is None:
        spec, seed = parse_synthetic(str(ROOT / "datasets" / "synthetic" / "office_corridor.toml"))
        sim_config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, frames=args.frames))
        folder = Path(tempfile.mkdtemp(prefix="map_sequence_"))
        write_simulation(SyntheticSource(spec, sim_config, seed, "office_corridor"), folder, workers=2)
        source_name = str(folder)
    source = open_source(source_name, config=config)
    if args.repeat > 1:
        source = Repeated(source, args.repeat)
    rss_at: dict[str, list[float]] = {}

    def sample(done: int) -> None:
        if done in (1000, 5000, 10000):
            rss_at[str(done)] = [rss_mb(os.getpid()), max([rss_mb(pid) for pid in children()] or [0.0])]

    started = time.perf_counter()
    checkpoints = tempfile.mkdtemp(prefix="map_sequence_checkpoint_")  # as floorplan map does, every 50 keyframes
    result = map_sequence(source, config, args.poses, progress=sample, checkpoint_dir=checkpoints)
    seconds = time.perf_counter() - started
    updates = result.timings_ms["graph_update"]
    replayed = replay_graph(Path(checkpoints) / "checkpoint.pkl", config)

    def around(n: int, values=updates):
        if len(values) < n:
            return None
        window = values[max(0, n - 10):n + 10]
        return round(float(np.median(window)), 2)

    record = {
        "benchmark": "map_sequence", "source": source_name, "poses": args.poses,
        "frames": len(result.frame_indices), "repeat": args.repeat, "keyframes": len(result.keyframes), "seconds": round(seconds, 2),
        "frames_per_s": round(len(result.frame_indices) / seconds, 2),
        "median_ms": {k: round(float(np.median(v)), 2) for k, v in result.timings_ms.items() if v},
        "isam2_update_ms_at_keyframes": {str(n): around(n) for n in (100, 500, 1000)},
        "isam2_update_ms_per_100_keyframes": per_100(updates),
        "estimate_ms_at_keyframes": {str(n): around(n, result.timings_ms["graph_estimate"]) for n in (100, 500, 1000)},
        "graph": dict(result.graph_size),
        "replayed_isam2_update_ms_per_100_keyframes": replayed.get("update"),
        "replayed_estimate_ms_per_100_keyframes": replayed.get("estimate"),
        "parse_workers": args.workers,
        "rss_mb_at_frames": {k: {"mapping": v[0], "worker": v[1]} for k, v in rss_at.items()},
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        "peak_rss_worker_mb": round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0, 1),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                 cwd=ROOT).stdout.strip(),
        "python": platform.python_version(),
    }
    print(f"{record['frames']} frames, {record['keyframes']} keyframes in {seconds:.1f} s: "
          f"{record['frames_per_s']:.1f} frames/s end to end ({args.workers} parse worker(s))")
    for name, value in record["median_ms"].items():
        print(f"  {name:14} {value:8.1f} ms median")
    print("  iSAM2 update at 100 / 500 / 1000 keyframes: "
          + " / ".join(str(v) for v in record["isam2_update_ms_at_keyframes"].values()) + " ms; the back-"
          "substitution after it " + " / ".join(str(v) for v in record["estimate_ms_at_keyframes"].values()) + " ms")
    print("  iSAM2 update, median of each 100 keyframes: "
          + " ".join(f"{v:.2f}" for v in record["isam2_update_ms_per_100_keyframes"]) + " ms")
    if replayed:
        print("  the graph alone (its journal replayed), median of each 100 keyframes: update "
              + " ".join(f"{v:.2f}" for v in replayed["update"]) + " ms; back-substitution "
              + " ".join(f"{v:.2f}" for v in replayed["estimate"]) + " ms")
    print(f"  graph: {record['graph']}")
    for n, v in record["rss_mb_at_frames"].items():
        print(f"  memory at {n:>5} frames: {v['mapping']:.0f} MB (mapping), {v['worker']:.0f} MB (parse worker)")
    print(f"  peak memory {record['peak_rss_mb']:.0f} MB (mapping), {record['peak_rss_worker_mb']:.0f} MB (largest child)")
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()

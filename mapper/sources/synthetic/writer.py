"""``floorplan simulate``: a synthetic sequence written as a real dataset would be.

The folder is TUM RGB-D (``rgb/``, ``depth/`` at 5000 per metre, ``rgb.txt``,
``depth.txt``, ``groundtruth.txt``) plus ``camera.json``, so every reader and
evaluation runs on the same files a real recording gives, and ``gt/``:

- ``building.json`` — the floor plan: wall faces as 2D segments with normals
  into their rooms, planes, doors, room polygons (see docs/conventions.md);
- ``spec.toml`` — the building spec, to render it again;
- ``labels/<frame>.png`` — uint16 structural labels of the clutter-free
  scene: 0 none, 1 floor, 2 ceiling, 3 lintel underside, 10 + plane id;
- ``layout_depth/<frame>.png`` — uint16 millimetres, clutter-free depth;
- ``seen.json`` — per wall face, the stretches (along the face, 5 cm bins)
  that were in view (``seen``) and actually measured (``observed``).
"""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from mapper.config import write_resolved
from mapper.poses import write_tum_trajectory
from mapper.sources.images import write_color, write_depth
from mapper.sources.synthetic.source import SyntheticSource
from mapper.sources.synthetic.spec import spec_to_toml

SEEN_BIN_M = 0.05


def write_simulation(source: SyntheticSource, out_dir: Path, workers: int = 1,
                     progress: Callable[[int, int], None] | None = None) -> dict:
    """Render every frame of ``source`` into ``out_dir``; return a summary.

    ``workers`` > 1 renders chunks of frames in that many processes; the files
    written are the same as with one (every frame's noise is seeded by its index).
    """
    for sub in ("rgb", "depth", "gt/labels", "gt/layout_depth"):
        (out_dir / sub).mkdir(parents=True, exist_ok=True)
    names = [f"{t:.6f}" for t in source.timestamps]
    seen: dict[int, set] = {}
    observed: dict[int, set] = {}
    indices = list(range(len(source)))
    if workers <= 1 or len(indices) < 2 * workers:
        for index in indices:
            _write_frame(source, out_dir, index, names[index], seen, observed)
            if progress is not None:
                progress(index + 1, len(source))
    else:
        chunk = max(1, min(25, len(indices) // (4 * workers)))
        jobs = [(source.spec, source.config, source.seed, str(source.path), str(out_dir), indices[k:k + chunk])
                for k in range(0, len(indices), chunk)]
        done = 0
        context = multiprocessing.get_context("spawn")  # open3d's thread pools do not survive fork
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            for chunk_seen, chunk_observed, count in pool.map(_write_chunk, jobs):
                for store, part in ((seen, chunk_seen), (observed, chunk_observed)):
                    for face, bins in part.items():
                        store.setdefault(face, set()).update(bins)
                done += count
                if progress is not None:
                    progress(done, len(source))
    sim = source.config.simulation
    (out_dir / "rgb.txt").write_text("# timestamp filename\n" + "".join(f"{n} rgb/{n}.png\n" for n in names))
    (out_dir / "depth.txt").write_text("# timestamp filename\n" + "".join(f"{n} depth/{n}.png\n" for n in names))
    write_tum_trajectory(out_dir / "groundtruth.txt", source.timestamps, source.poses)
    camera = {**source.intrinsics.to_dict(), "depth_scale": sim.depth_scale}
    (out_dir / "camera.json").write_text(json.dumps(camera, indent=2) + "\n")
    plan = source.building.floor_plan()
    (out_dir / "gt" / "building.json").write_text(json.dumps(plan, indent=1) + "\n")
    (out_dir / "gt" / "spec.toml").write_text(spec_to_toml(source.spec))
    faces = [{"id": f.face_id, "seen": _intervals(seen.get(f.face_id, set())),
              "observed": _intervals(observed.get(f.face_id, set()))} for f in source.building.faces]
    (out_dir / "gt" / "seen.json").write_text(json.dumps({"bin_m": SEEN_BIN_M, "faces": faces}) + "\n")
    write_resolved(source.config, out_dir)
    return {"frames": len(source), "rooms": len(plan["rooms"]), "wall_faces": len(plan["walls"]),
            "doors": len(plan["doors"]), "out": str(out_dir)}


def _write_frame(source: SyntheticSource, out_dir: Path, index: int, name: str, seen: dict, observed: dict) -> None:
    depth_scale = source.config.simulation.depth_scale
    view = source.render(index)
    write_color(out_dir / "rgb" / f"{name}.png", view.rgb)
    write_depth(out_dir / "depth" / f"{name}.png", view.depth_m, depth_scale)
    cv2.imwrite(str(out_dir / "gt" / "labels" / f"{index:06d}.png"), view.labels)
    write_depth(out_dir / "gt" / "layout_depth" / f"{index:06d}.png", view.layout_depth_m, 1000.0)
    _accumulate(seen, view.layout_face, view.layout_s)
    _accumulate(observed, view.observed_face, view.layout_s)


def _write_chunk(job) -> tuple[dict, dict, int]:
    spec, config, seed, name, out_dir, indices = job
    source = SyntheticSource(spec, config, seed, name)
    seen: dict[int, set] = {}
    observed: dict[int, set] = {}
    for index in indices:
        _write_frame(source, Path(out_dir), index, f"{source.timestamps[index]:.6f}", seen, observed)
    return seen, observed, len(indices)


def _accumulate(store: dict[int, set], faces: np.ndarray, s: np.ndarray) -> None:
    faces, s = faces[::2, ::2].ravel(), s[::2, ::2].ravel()
    keep = faces >= 0
    if not keep.any():
        return
    pairs = np.unique(np.stack([faces[keep], np.floor(s[keep] / SEEN_BIN_M).astype(np.int64)], axis=1), axis=0)
    for face, b in pairs:
        store.setdefault(int(face), set()).add(int(b))


def _intervals(bins: set) -> list[list[float]]:
    """Merge 5 cm bins into [s0, s1] stretches, metres along the face."""
    spans: list[list[float]] = []
    for b in sorted(bins):
        if spans and b * SEEN_BIN_M <= spans[-1][1] + 1e-9:
            spans[-1][1] = round((b + 1) * SEEN_BIN_M, 4)
        else:
            spans.append([round(b * SEEN_BIN_M, 4), round((b + 1) * SEEN_BIN_M, 4)])
    return spans

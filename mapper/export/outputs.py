"""Everything ``floorplan map`` writes for one mapping run, in one call."""

from __future__ import annotations

from pathlib import Path

from mapper.export.dxf import write_dxf
from mapper.export.json import write_json
from mapper.export.svg import write_svg
from mapper.poses import write_tum_trajectory


def write_map(result, out_dir: str | Path) -> Path:
    """floorplan.json / .svg / .dxf and trajectory.txt (graph), and the same under odometry_only/.

    ``result`` is a :class:`mapper.session.MapResult`; ``out_dir`` must exist.
    """
    out = Path(out_dir)
    write_json(result.plan, out / "floorplan.json")
    write_svg(result.plan, out / "floorplan.svg", result.world_from_camera[:, :2, 3])
    write_dxf(result.plan, out / "floorplan.dxf")
    write_tum_trajectory(out / "trajectory.txt", result.timestamps, result.world_from_camera)
    odometry_dir = out / "odometry_only"
    odometry_dir.mkdir(exist_ok=True)
    write_json(result.plan_odometry, odometry_dir / "floorplan.json")
    write_svg(result.plan_odometry, odometry_dir / "floorplan.svg", result.world_from_camera_odometry[:, :2, 3])
    write_tum_trajectory(odometry_dir / "trajectory.txt", result.timestamps, result.world_from_camera_odometry)
    return out


def map_summary(result, source, poses: str, seconds: float) -> dict:
    """The ``summary.json`` of a mapping run."""
    import numpy as np

    def stats(values):
        return {"median": round(float(np.median(values)), 2), "max": round(float(np.max(values)), 2),
                "count": len(values)} if values else None

    return {"schema": "map_summary/1", "source": str(source.path), "poses": poses,
            "frames": len(result.frame_indices), "keyframes": len(result.keyframes),
            "landmarks": result.landmarks, "walls": len(result.plan.walls), "rooms": len(result.plan.rooms),
            "doors": len(result.plan.doors), "lost_frames": result.lost_frames,
            "slip_corrections": dict(result.corrections), "tracking": dict(result.tracking),
            "graph": dict(result.graph_size), "jambs": dict(result.jambs),
            "parse_failures": [{"index": i, "reason": r} for i, r in result.parse_failures],
            "skipped": [{"index": s.index, "reason": s.reason} for s in source.skipped],
            "source_notes": list(source.notes),
            "seconds": round(seconds, 2), "frames_per_s": round(len(result.frame_indices) / max(seconds, 1e-9), 2),
            "timings_ms": {k: stats(v) for k, v in result.timings_ms.items()},
            "keyframe_indices": result.keyframes}

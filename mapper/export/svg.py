"""``floorplan.svg``: a first version of the plan drawing (rooms filled, walls as lines, doors as arcs).

One SVG user unit is one centimetre; y points up in the world and down in
SVG, so the drawing is mirrored into place by a transform on one group.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from mapper.plan import FloorPlan

PX_PER_M = 100.0
MARGIN_M = 0.5


def plan_bounds(plan: FloorPlan, trajectory_xy: np.ndarray | None = None) -> tuple[float, float, float, float]:
    points = [np.array(s).reshape(2, 2) for w in plan.walls for s in w.segments]
    points += [np.array(r.polygon) for r in plan.rooms]
    if trajectory_xy is not None and len(trajectory_xy):
        points.append(np.asarray(trajectory_xy).reshape(-1, 2))
    if not points:
        return 0.0, 0.0, 1.0, 1.0
    xy = np.concatenate(points)
    return float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()), float(xy[:, 1].max())


def render_svg(plan: FloorPlan, trajectory_xy: np.ndarray | None = None) -> str:
    x0, y0, x1, y1 = plan_bounds(plan, trajectory_xy)
    x0, y0, x1, y1 = x0 - MARGIN_M, y0 - MARGIN_M, x1 + MARGIN_M, y1 + MARGIN_M
    width, height = (x1 - x0) * PX_PER_M, (y1 - y0) * PX_PER_M

    def q(x: float, y: float) -> tuple[float, float]:
        return (x - x0) * PX_PER_M, (y1 - y) * PX_PER_M

    def p(x: float, y: float) -> str:
        u, v = q(x, y)
        return f"{u:.1f},{v:.1f}"

    def line(a: tuple[float, float], b: tuple[float, float], extra: str = "") -> str:
        (ax, ay), (bx, by) = q(*a), q(*b)
        return f'<line x1="{ax:.1f}" y1="{ay:.1f}" x2="{bx:.1f}" y2="{by:.1f}"{extra}>'

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
           f'viewBox="0 0 {width:.1f} {height:.1f}">',
           '<title>floor plan (1 unit = 1 cm)</title>',
           f'<rect width="{width:.1f}" height="{height:.1f}" fill="white"/>',
           '<g id="rooms" fill="#e8f0fb" stroke="none">']
    for room in plan.rooms:
        points = " ".join(p(x, y) for x, y in room.polygon)
        label = f"room {room.id}: {room.area_m2:.1f} m2"
        if room.ceiling_height is not None:
            label += f", ceiling {room.ceiling_height:.2f} m"
        out.append(f'<polygon points="{points}"><title>{escape(label)}</title></polygon>')
    out.append('</g>')
    if trajectory_xy is not None and len(trajectory_xy) > 1:
        path = " ".join(p(x, y) for x, y in np.asarray(trajectory_xy)[:, :2])
        out.append(f'<polyline id="trajectory" points="{path}" fill="none" stroke="#d9822b" stroke-width="2"/>')
    out.append('<g id="walls" stroke="#222" stroke-width="8" stroke-linecap="square">')
    for wall in plan.walls:
        for xa, ya, xb, yb in wall.segments:
            out.append(line((xa, ya), (xb, yb)) + f'<title>wall {wall.id}</title></line>')
    out.append('</g>')
    out.append('<g id="doors" stroke="#2b7bd9" stroke-width="3" fill="none">')
    for door in plan.doors:
        cx, cy = door.center
        half = door.width / 2.0
        a = (cx - half, cy) if door.axis == "x" else (cx, cy - half)
        b = (cx + half, cy) if door.axis == "x" else (cx, cy + half)
        out.append(line(a, b, ' stroke-dasharray="6,4"') + f'<title>door {door.id}: {door.width:.2f} m</title></line>')
    out.append('</g>')
    bar = f'<g id="scale"><line x1="20" y1="{height - 20:.0f}" x2="{20 + PX_PER_M:.0f}" y2="{height - 20:.0f}" ' \
          f'stroke="#222" stroke-width="3"/><text x="20" y="{height - 28:.0f}" font-size="18" ' \
          f'font-family="sans-serif">1 m</text></g>'
    out += [bar, '</svg>']
    return "\n".join(out) + "\n"


def write_svg(plan: FloorPlan, path: str | Path, trajectory_xy: np.ndarray | None = None) -> Path:
    path = Path(path)
    path.write_text(render_svg(plan, trajectory_xy))
    return path

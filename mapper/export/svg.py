"""``floorplan.svg``: the plan as an architect's sheet, for a browser or a vector editor.

The viewBox is in world metres (1 user unit = 1 m; SVG's y points down, so
a world point (x, y) is drawn at (x, -y)); the sheet's printed size is
1:50 (``width``/``height`` in millimetres). Layers are groups with ids and
Inkscape layer labels: ``rooms`` (filled outlines, each with its area and
dimensions), ``walls`` (bodies with their thickness, see
:mod:`mapper.export.drawing`), ``doors`` (threshold and leaf swing),
``trajectory`` (the camera path, when given), ``annotations`` (scale bar,
axes, title).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from mapper.export.drawing import door_symbols, room_labels, scale_bar_m, wall_bodies
from mapper.plan import FloorPlan

MARGIN_M = 0.8
SCALE = 50.0
"""The printed sheet is 1:SCALE."""
WALL_THICKNESS_M = 0.1
FONT_M = 0.22


def plan_bounds(plan: FloorPlan, trajectory_xy: np.ndarray | None = None) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of everything drawn, world metres."""
    points = [np.array(s).reshape(2, 2) for w in plan.walls for s in w.segments]
    points += [np.array(r.polygon) for r in plan.rooms]
    if trajectory_xy is not None and len(trajectory_xy):
        points.append(np.asarray(trajectory_xy).reshape(-1, 2))
    if not points:
        return 0.0, 0.0, 1.0, 1.0
    xy = np.concatenate(points)
    return float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()), float(xy[:, 1].max())


def _p(x: float, y: float) -> str:
    return f"{x:.3f},{-y:.3f}"


def render_svg(plan: FloorPlan, trajectory_xy: np.ndarray | None = None, title: str = "floor plan") -> str:
    """The SVG document (a string)."""
    x0, y0, x1, y1 = plan_bounds(plan, trajectory_xy)
    x0, y0, x1, y1 = x0 - MARGIN_M, y0 - MARGIN_M - 0.6, x1 + MARGIN_M, y1 + MARGIN_M  # room for the scale bar
    bar = scale_bar_m(max(x1 - x0, y1 - y0))
    bar = bar if 0.3 + bar + 1.6 <= max(x1 - x0, 2.0 * bar) else scale_bar_m(x1 - x0)
    x1 = max(x1, x0 + 0.3 + bar + 1.6)  # a narrow plan (one wall seen) still fits its scale bar and axes
    width, height = x1 - x0, y1 - y0
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
           f'width="{1000 * width / SCALE:.1f}mm" height="{1000 * height / SCALE:.1f}mm" '
           f'viewBox="{x0:.3f} {-y1:.3f} {width:.3f} {height:.3f}" font-family="sans-serif">',
           f'<title>{escape(title)} (world metres, 1:{SCALE:g})</title>',
           f'<rect id="background" x="{x0:.3f}" y="{-y1:.3f}" width="{width:.3f}" height="{height:.3f}" fill="white"/>']

    out.append('<g id="rooms" inkscape:groupmode="layer" inkscape:label="rooms">')
    for room in plan.rooms:
        points = " ".join(_p(x, y) for x, y in room.polygon)
        out.append(f'<polygon id="room-{room.id}" points="{points}" fill="#e8f0fb" stroke="#9bb5d6" '
                   f'stroke-width="0.02"/>')
    for label in room_labels(plan):
        ax, ay = label.anchor
        size = FONT_M if min(label.width_m, label.depth_m) > 1.5 else FONT_M * 0.7
        out.append(f'<text id="room-{label.room}-label" x="{ax:.3f}" y="{-ay:.3f}" font-size="{size:.3f}" '
                   f'text-anchor="middle" fill="#23415f">')
        for k, text in enumerate(label.lines):
            dy = (k - (len(label.lines) - 1) / 2.0) * size * 1.25
            out.append(f'<tspan x="{ax:.3f}" y="{-ay + dy + size * 0.35:.3f}">{escape(text)}</tspan>')
        out.append('</text>')
    out.append('</g>')

    if trajectory_xy is not None and len(trajectory_xy) > 1:
        path = " ".join(_p(x, y) for x, y in np.asarray(trajectory_xy)[:, :2])
        out.append('<g id="trajectory" inkscape:groupmode="layer" inkscape:label="trajectory">'
                   f'<polyline points="{path}" fill="none" stroke="#d9822b" stroke-width="0.02" '
                   'stroke-linejoin="round"/></g>')

    out.append('<g id="walls" inkscape:groupmode="layer" inkscape:label="walls" fill="#222" stroke="#222" '
               'stroke-width="0.005">')
    for k, body in enumerate(wall_bodies(plan, WALL_THICKNESS_M)):
        points = " ".join(_p(x, y) for x, y in body.polygon)
        out.append(f'<polygon id="wall-{body.wall}-{k}" points="{points}"><title>wall {body.wall}</title></polygon>')
    out.append('</g>')

    out.append('<g id="doors" inkscape:groupmode="layer" inkscape:label="doors" fill="none" stroke="#2b7bd9" '
               'stroke-width="0.02">')
    for door in door_symbols(plan):
        (ax, ay), (bx, by) = door.threshold
        hx, hy = door.hinge
        ex, ey = door.leaf_end
        out.append(f'<g id="door-{door.door}"><title>door {door.door}: {door.radius:.2f} m</title>'
                   f'<line x1="{ax:.3f}" y1="{-ay:.3f}" x2="{bx:.3f}" y2="{-by:.3f}" stroke-dasharray="0.06,0.04"/>'
                   f'<line x1="{hx:.3f}" y1="{-hy:.3f}" x2="{ex:.3f}" y2="{-ey:.3f}"/>'
                   f'<path d="M {ex:.3f} {-ey:.3f} A {door.radius:.3f} {door.radius:.3f} 0 0 '
                   f'{_sweep(door):d} {bx:.3f} {-by:.3f}" stroke-width="0.01"/></g>')
    out.append('</g>')

    bx, by = x0 + 0.3, y0 + 0.35
    out.append('<g id="annotations" inkscape:groupmode="layer" inkscape:label="annotations" fill="#222">')
    out.append(f'<g id="scale-bar"><rect x="{bx:.3f}" y="{-by - 0.05:.3f}" width="{bar / 2:.3f}" height="0.05"/>'
               f'<rect x="{bx + bar / 2:.3f}" y="{-by - 0.05:.3f}" width="{bar / 2:.3f}" height="0.05" fill="white" '
               f'stroke="#222" stroke-width="0.01"/>'
               f'<text x="{bx:.3f}" y="{-by - 0.12:.3f}" font-size="{FONT_M * 0.8:.3f}">0</text>'
               f'<text x="{bx + bar:.3f}" y="{-by - 0.12:.3f}" font-size="{FONT_M * 0.8:.3f}" '
               f'text-anchor="middle">{bar:g} m</text></g>')
    ox, oy = bx + bar + 0.8, by - 0.1
    out.append(f'<g id="axes" stroke-width="0.03">'
               f'<line x1="{ox:.3f}" y1="{-oy:.3f}" x2="{ox + 0.5:.3f}" y2="{-oy:.3f}" stroke="#c0392b"/>'
               f'<line x1="{ox:.3f}" y1="{-oy:.3f}" x2="{ox:.3f}" y2="{-oy - 0.5:.3f}" stroke="#27ae60"/>'
               f'<text x="{ox + 0.55:.3f}" y="{-oy + 0.07:.3f}" font-size="{FONT_M * 0.8:.3f}" fill="#c0392b">x</text>'
               f'<text x="{ox - 0.05:.3f}" y="{-oy - 0.55:.3f}" font-size="{FONT_M * 0.8:.3f}" fill="#27ae60">y</text>'
               f'</g>')
    out.append('</g>')
    out.append('</svg>')
    return "\n".join(out) + "\n"


def _sweep(door) -> int:
    """SVG arc sweep flag from the leaf's free end back to the latch jamb (y is flipped in the drawing)."""
    hinge = door.hinge
    start = door.leaf_end - hinge
    end = door.threshold[1] - hinge
    cross = start[0] * end[1] - start[1] * end[0]  # world: > 0 counter-clockwise
    return 1 if cross > 0 else 0  # world counter-clockwise: SVG's positive-angle direction once y is flipped


def svg_to_png(svg: str, path: str | Path, width_px: int = 1600) -> Path:
    """Rasterize an SVG document to a PNG (cairosvg; a clear error when it or the cairo library is missing)."""
    from frame_parser.errors import InputError

    try:
        import cairosvg
    except (ImportError, OSError) as error:  # OSError: the cairo C library is not installed
        raise InputError(f"PNG export needs cairosvg and the cairo library: {error}") from None
    path = Path(path)
    cairosvg.svg2png(bytestring=svg.encode("utf-8"), write_to=str(path), output_width=width_px)
    return path


def write_svg(plan: FloorPlan, path: str | Path, trajectory_xy: np.ndarray | None = None,
              title: str = "floor plan") -> Path:
    path = Path(path)
    path.write_text(render_svg(plan, trajectory_xy, title), encoding="utf-8")
    return path

"""``floorplan.dxf``: the plan for CAD programs (ezdxf), in metres.

Layers: ``WALLS`` (each wall piece a closed polyline around its body, with
the drawing thickness of :mod:`mapper.export.drawing`), ``DOORS``
(threshold, leaf and swing arc), ``ROOMS`` (each room a closed polyline),
``TEXT`` (each room's name, area and dimensions). The header says metres
(``$INSUNITS`` = 6, ``$MEASUREMENT`` metric), so a CAD program inserts the
plan at true size.
"""

from __future__ import annotations

from pathlib import Path

from mapper.export.drawing import door_symbols, room_labels, wall_bodies
from mapper.plan import FloorPlan

WALL_THICKNESS_M = 0.1
TEXT_HEIGHT_M = 0.2
LAYERS = (("WALLS", 7), ("DOORS", 5), ("ROOMS", 3), ("TEXT", 2))
"""(name, AutoCAD colour index)."""


def build_dxf(plan: FloorPlan):
    """The plan as an ezdxf document (R2010)."""
    import ezdxf
    from ezdxf import units
    from ezdxf.enums import TextEntityAlignment

    doc = ezdxf.new("R2010", setup=True)
    doc.units = units.M
    doc.header["$INSUNITS"] = units.M
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, colour in LAYERS:
        doc.layers.add(name, color=colour)
    space = doc.modelspace()
    for body in wall_bodies(plan, WALL_THICKNESS_M):
        space.add_lwpolyline([tuple(p) for p in body.polygon], close=True, dxfattribs={"layer": "WALLS"})
    for door in door_symbols(plan):
        (ax, ay), (bx, by) = door.threshold
        space.add_line((ax, ay), (bx, by), dxfattribs={"layer": "DOORS", "linetype": "DASHED"})
        space.add_line(tuple(door.hinge), tuple(door.leaf_end), dxfattribs={"layer": "DOORS"})
        space.add_arc(tuple(door.hinge), door.radius, door.start_deg, door.end_deg, dxfattribs={"layer": "DOORS"})
    for room in plan.rooms:
        space.add_lwpolyline(room.polygon, close=True, dxfattribs={"layer": "ROOMS"})
    for label in room_labels(plan):
        ax, ay = label.anchor
        for k, line in enumerate(label.lines):
            y = ay - (k - (len(label.lines) - 1) / 2.0) * TEXT_HEIGHT_M * 1.4
            text = space.add_text(line,
                                  dxfattribs={"layer": "TEXT", "height": TEXT_HEIGHT_M})
            text.set_placement((ax, y), align=TextEntityAlignment.MIDDLE_CENTER)
    return doc


def write_dxf(plan: FloorPlan, path: str | Path) -> Path:
    path = Path(path)
    build_dxf(plan).saveas(path)
    return path

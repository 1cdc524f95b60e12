"""``floorplan.dxf``: a first version for CAD (ezdxf): walls, doors and rooms on their own layers, in metres."""

from __future__ import annotations

from pathlib import Path

from mapper.plan import FloorPlan


def write_dxf(plan: FloorPlan, path: str | Path) -> Path:
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new("R2010", setup=True)
    doc.units = units.M
    doc.header["$INSUNITS"] = units.M
    for name, colour in (("WALLS", 7), ("DOORS", 5), ("ROOMS", 3)):
        doc.layers.add(name, color=colour)
    space = doc.modelspace()
    for wall in plan.walls:
        for xa, ya, xb, yb in wall.segments:
            space.add_line((xa, ya), (xb, yb), dxfattribs={"layer": "WALLS"})
    for door in plan.doors:
        cx, cy = door.center
        half = door.width / 2.0
        a, b = ((cx - half, cy), (cx + half, cy)) if door.axis == "x" else ((cx, cy - half), (cx, cy + half))
        space.add_line(a, b, dxfattribs={"layer": "DOORS", "linetype": "DASHED"})
    for room in plan.rooms:
        space.add_lwpolyline(room.polygon, close=True, dxfattribs={"layer": "ROOMS"})
    path = Path(path)
    doc.saveas(path)
    return path

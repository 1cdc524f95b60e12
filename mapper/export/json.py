"""``floorplan.json``: the plan in the floorplan/1 schema (see :meth:`mapper.plan.FloorPlan.to_dict`), and back."""

from __future__ import annotations

import json
from pathlib import Path

from frame_parser.errors import InputError
from mapper.plan import SCHEMA, FloorPlan, PlanDoor, PlanRoom, PlanWall


def write_json(plan: FloorPlan, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(plan.to_dict(), indent=1) + "\n")
    return path


def read_plan(path: str | Path) -> FloorPlan:
    """A ``floorplan.json`` read back; :class:`InputError` naming the file and the problem if it is not one."""
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; expected a floorplan.json file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read: {error}") from None
    except json.JSONDecodeError as error:
        raise InputError(f"{path}: not JSON ({error.msg} at line {error.lineno})") from None
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        found = document.get("schema") if isinstance(document, dict) else type(document).__name__
        raise InputError(f"{path}: not a floor plan (schema {found!r}, expected {SCHEMA!r})")
    where = "walls"
    try:
        walls = []
        for k, w in enumerate(document.get("walls", [])):
            where = f"walls[{k}]"
            walls.append(PlanWall(int(w["id"]), _pair(w["normal"]), float(w["offset"]),
                                  tuple(_quad(s) for s in w["segments"]), _pair(w.get("z_range", [0.0, 0.0])),
                                  int(w.get("keyframes", 0))))
        doors = []
        for k, d in enumerate(document.get("doors", [])):
            where = f"doors[{k}]"
            if d["axis"] not in ("x", "y"):
                raise ValueError(f"axis must be 'x' or 'y', got {d['axis']!r}")
            doors.append(PlanDoor(int(d["id"]), int(d["wall"]), _pair(d["center"]), float(d["width"]), d["axis"]))
        rooms = []
        for k, r in enumerate(document.get("rooms", [])):
            where = f"rooms[{k}]"
            polygon = tuple(_pair(p) for p in r["polygon"])
            if len(polygon) < 3:
                raise ValueError("a polygon needs at least 3 points")
            height = r.get("ceiling_height")
            rooms.append(PlanRoom(int(r["id"]), polygon, float(r["area_m2"]), None if height is None else float(height)))
    except KeyError as error:
        raise InputError(f"{path}: {where}: missing {error.args[0]!r}") from None
    except (TypeError, ValueError) as error:
        raise InputError(f"{path}: {where}: {error}") from None
    return FloorPlan(tuple(walls), tuple(doors), tuple(rooms))


def _pair(values) -> tuple[float, float]:
    a, b = (float(v) for v in values)
    return a, b


def _quad(values) -> tuple[float, float, float, float]:
    a, b, c, d = (float(v) for v in values)
    return a, b, c, d

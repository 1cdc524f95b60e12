"""Building specifications: the hand-written TOML of ``datasets/synthetic/``.

A building is Manhattan: rooms are unions of axis-aligned rectangles of free
floor (x, y in metres, world z up), separated by walls of one thickness.
Openings (doors with a lintel, or full-height openings) cut through a wall;
windows and posters sit on wall faces; clutter stands on the floor.

Example::

    name = "two_rooms"
    ceiling_height_m = 2.7
    wall_thickness_m = 0.15

    [[rooms]]
    name = "office"
    rects = [[0.0, 0.0, 4.0, 3.5]]       # x0, y0, x1, y1 of free floor

    [[openings]]
    at = [2.0, 3.575]                     # centre, on the wall's midline
    axis = "x"                            # the wall runs along x
    width_m = 0.9
    height_m = 2.05                       # below the ceiling: a lintel above

    [[windows]]                           # glass: no depth
    at = [0.0, 1.75]
    axis = "y"
    width_m = 1.2
    sill_m = 0.9
    height_m = 1.2

    [[clutter]]
    kind = "desk"                         # desk chair cabinet partition person box
    at = [1.0, 0.45]                      # footprint centre
    size = [1.4, 0.7, 0.75]               # along x, along y, height
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from frame_parser.config import from_mapping, load_toml
from frame_parser.errors import ConfigError, InputError

CLUTTER_KINDS = ("desk", "chair", "cabinet", "partition", "person", "box")


@dataclass(frozen=True)
class RoomSpec:
    """A room: one or more touching rectangles of free floor."""

    name: str
    rects: tuple[tuple[float, float, float, float], ...]
    """(x0, y0, x1, y1) per rectangle, metres, x0 < x1 and y0 < y1."""


@dataclass(frozen=True)
class OpeningSpec:
    """A door or a full-height opening through a wall."""

    at: tuple[float, float]
    """Centre on the wall's midline, metres."""
    axis: str
    """'x' if the wall runs along x, 'y' if along y."""
    width_m: float = 0.9
    """Clear width, m."""
    height_m: float = 2.05
    """Clear height, m (>= the ceiling height: no lintel)."""


@dataclass(frozen=True)
class WallFeatureSpec:
    """A window (glass, no depth) or a poster on a wall face."""

    at: tuple[float, float]
    """A point on the wall face (its centre along the wall), metres."""
    axis: str
    """'x' if the wall runs along x, 'y' if along y."""
    width_m: float = 1.2
    """Width along the wall, m."""
    sill_m: float = 0.9
    """Height of its lower edge above the floor, m."""
    height_m: float = 1.2
    """Height, m."""


@dataclass(frozen=True)
class ClutterSpec:
    """Furniture or a person: not part of the layout, occludes it."""

    kind: str
    """One of desk, chair, cabinet, partition, person, box."""
    at: tuple[float, float]
    """Footprint centre, metres."""
    size: tuple[float, float, float]
    """Extent along x, along y, and height, metres."""


@dataclass(frozen=True)
class BuildingSpec:
    """A whole building."""

    name: str = "building"
    ceiling_height_m: float = 2.7
    """Floor to ceiling, m."""
    wall_thickness_m: float = 0.15
    """Thickness of every wall, m."""
    seed: int = 0
    """Seed of textures and colours (and, for procedural buildings, of the layout)."""
    rooms: tuple[RoomSpec, ...] = ()
    openings: tuple[OpeningSpec, ...] = ()
    windows: tuple[WallFeatureSpec, ...] = ()
    posters: tuple[WallFeatureSpec, ...] = ()
    clutter: tuple[ClutterSpec, ...] = field(default=())
    description: str = ""

    def __post_init__(self) -> None:
        if not self.rooms:
            raise ConfigError("building: at least one [[rooms]] is needed")
        if not 1.5 <= self.ceiling_height_m <= 10.0:
            raise ConfigError(f"ceiling_height_m: {self.ceiling_height_m} m is not a plausible room height")
        if not 0.02 <= self.wall_thickness_m <= 1.0:
            raise ConfigError(f"wall_thickness_m: {self.wall_thickness_m} m is not a plausible wall")
        names = set()
        for room in self.rooms:
            if room.name in names:
                raise ConfigError(f"rooms: the name {room.name!r} is used twice")
            names.add(room.name)
            if not room.rects:
                raise ConfigError(f"rooms.{room.name}: no rects")
            for x0, y0, x1, y1 in room.rects:
                if not (x0 < x1 and y0 < y1):
                    raise ConfigError(f"rooms.{room.name}: rect {[x0, y0, x1, y1]} must have x0 < x1 and y0 < y1")
        for i, a in enumerate(self.rooms):
            for b in self.rooms[i + 1:]:
                for ra in a.rects:
                    for rb in b.rects:
                        if _overlap(ra, rb):
                            raise ConfigError(f"rooms {a.name!r} and {b.name!r} overlap")
        for group, items in (("openings", self.openings), ("windows", self.windows), ("posters", self.posters)):
            for item in items:
                if item.axis not in ("x", "y"):
                    raise ConfigError(f"{group}: axis must be 'x' or 'y', got {item.axis!r}")
                if item.width_m <= 0 or item.height_m <= 0:
                    raise ConfigError(f"{group}: width and height must be positive")
        for item in self.clutter:
            if item.kind not in CLUTTER_KINDS:
                raise ConfigError(f"clutter: kind must be one of {', '.join(CLUTTER_KINDS)}, got {item.kind!r}")
            if min(item.size) <= 0:
                raise ConfigError(f"clutter: size must be positive, got {list(item.size)}")


def _overlap(a, b, eps: float = 1e-6) -> bool:
    return a[0] < b[2] - eps and b[0] < a[2] - eps and a[1] < b[3] - eps and b[1] < a[3] - eps


def load_building_spec(path: str | Path) -> BuildingSpec:
    """Read a building spec TOML; any problem is one InputError naming the file."""
    data = load_toml(path)
    try:
        return from_mapping(BuildingSpec, data)
    except ConfigError as error:
        raise InputError(f"{path}: {error}") from None


def spec_to_toml(spec: BuildingSpec) -> str:
    """Write a spec back as TOML (arrays of tables), so that a run can be re-rendered."""
    lines = [f'name = "{spec.name}"', f'description = "{spec.description}"',
             f"ceiling_height_m = {spec.ceiling_height_m!r}", f"wall_thickness_m = {spec.wall_thickness_m!r}",
             f"seed = {spec.seed}"]

    def fmt(value):
        if isinstance(value, str):
            return f'"{value}"'
        if isinstance(value, tuple):
            return "[" + ", ".join(fmt(v) for v in value) + "]"
        return repr(float(value)) if isinstance(value, float) else repr(value)

    for table, items in (("rooms", spec.rooms), ("openings", spec.openings), ("windows", spec.windows),
                         ("posters", spec.posters), ("clutter", spec.clutter)):
        for item in items:
            lines.append(f"\n[[{table}]]")
            for name in item.__dataclass_fields__:
                lines.append(f"{name} = {fmt(getattr(item, name))}")
    return "\n".join(lines) + "\n"

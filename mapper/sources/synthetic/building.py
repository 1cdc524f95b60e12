"""From a :class:`BuildingSpec` to geometry: wall faces, openings, meshes.

World frame: z up, floor at z = 0, x and y along the building's (Manhattan)
axes. A *wall face* is one side of a wall seen from one room: a segment of a
line x = c or y = c, with a 2D unit normal pointing out of the wall into the
room. Faces on the same plane with the same normal share a *plane id*; the
ground-truth labels name planes (``10 + plane_id``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frame_parser.errors import InputError
from mapper.sources.synthetic.spec import BuildingSpec, ClutterSpec

LABEL_NONE, LABEL_FLOOR, LABEL_CEILING, LABEL_SOFFIT, LABEL_WALL0 = 0, 1, 2, 3, 10
"""Structural label codes: nothing, floor, ceiling, underside of a lintel, wall plane k -> 10 + k."""

_EPS = 1e-6


@dataclass(frozen=True)
class WallFace:
    """One side of a wall, as seen from one room (or a door reveal).

    ``axis`` 'x': the face lies on y = ``line`` and runs along x from ``s0``
    to ``s1``; 'y': on x = ``line``, along y. ``normal_2d`` points into the room.
    """

    face_id: int
    plane_id: int
    room: int
    axis: str
    line: float
    s0: float
    s1: float
    normal_2d: tuple[float, float]
    kind: str
    """'wall' (a room's boundary) or 'reveal' (the side of a door passage)."""
    holes: tuple[tuple[float, float, float, float], ...] = ()
    """(s0, s1, z0, z1) openings cut through this face."""

    def point(self, s: float) -> tuple[float, float]:
        """World (x, y) of position ``s`` along the face."""
        return (s, self.line) if self.axis == "x" else (self.line, s)

    @property
    def offset(self) -> float:
        """d in n . p = d for points p of the face (2D, metres)."""
        x, y = self.point(self.s0)
        return self.normal_2d[0] * x + self.normal_2d[1] * y


@dataclass(frozen=True)
class Opening:
    """A resolved opening: where it is and which rooms it joins."""

    opening_id: int
    axis: str
    center: tuple[float, float]
    width_m: float
    height_m: float
    rooms: tuple[int, ...]
    """Indices of the rooms on either side (one for an opening to the outside)."""
    lines: tuple[float, float]
    """The two wall-face lines the passage spans (equal for a wall of one face)."""


@dataclass
class Mesh:
    """Triangles with one integer attribute per triangle."""

    vertices: list
    triangles: list
    attributes: list

    def add_quad(self, corners: np.ndarray, attribute: int) -> None:
        base = len(self.vertices)
        self.vertices.extend(np.asarray(corners, np.float64))
        self.triangles.extend([(base, base + 1, base + 2), (base, base + 2, base + 3)])
        self.attributes.extend([attribute, attribute])

    def add_box(self, lo: np.ndarray, hi: np.ndarray, attribute: int) -> None:
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        for corners in (
            [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0)],
            [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)],
            [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],
            [(x0, y1, z0), (x1, y1, z0), (x1, y1, z1), (x0, y1, z1)],
            [(x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1)],
            [(x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1)],
        ):
            self.add_quad(np.array(corners), attribute)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (np.array(self.vertices, np.float32).reshape(-1, 3),
                np.array(self.triangles, np.uint32).reshape(-1, 3),
                np.array(self.attributes, np.int64))


def room_boundary(rects) -> tuple[list[tuple[str, float, float, float, tuple[float, float]]], list[tuple[float, float]]]:
    """Boundary of a union of touching axis-aligned rectangles.

    Returns
    -------
    segments : list of (axis, line, s0, s1, inward normal)
        Maximal straight pieces of the boundary.
    polygon : list of (x, y)
        The outer boundary, counter-clockwise, without collinear vertices.
    """
    xs = sorted({v for r in rects for v in (r[0], r[2])})
    ys = sorted({v for r in rects for v in (r[1], r[3])})
    inside = np.zeros((len(xs) - 1, len(ys) - 1), bool)
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            cx, cy = (xs[i] + xs[i + 1]) / 2, (ys[j] + ys[j + 1]) / 2
            inside[i, j] = any(r[0] < cx < r[2] and r[1] < cy < r[3] for r in rects)

    def filled(i, j):
        return 0 <= i < inside.shape[0] and 0 <= j < inside.shape[1] and inside[i, j]

    edges = []  # directed, interior on the left: (start, end, axis, line, inward normal)
    for i in range(inside.shape[0]):
        for j in range(inside.shape[1]):
            if not inside[i, j]:
                continue
            if not filled(i, j - 1):
                edges.append(((xs[i], ys[j]), (xs[i + 1], ys[j]), "x", ys[j], (0.0, 1.0)))
            if not filled(i + 1, j):
                edges.append(((xs[i + 1], ys[j]), (xs[i + 1], ys[j + 1]), "y", xs[i + 1], (-1.0, 0.0)))
            if not filled(i, j + 1):
                edges.append(((xs[i + 1], ys[j + 1]), (xs[i], ys[j + 1]), "x", ys[j + 1], (0.0, -1.0)))
            if not filled(i - 1, j):
                edges.append(((xs[i], ys[j + 1]), (xs[i], ys[j]), "y", xs[i], (1.0, 0.0)))
    # Maximal segments: merge collinear touching edges of the same side.
    groups: dict = {}
    for start, end, axis, line, normal in edges:
        a, b = (start[0], end[0]) if axis == "x" else (start[1], end[1])
        groups.setdefault((axis, line, normal), []).append((min(a, b), max(a, b)))
    segments = []
    for (axis, line, normal), spans in sorted(groups.items()):
        spans.sort()
        current = list(spans[0])
        for lo, hi in spans[1:]:
            if lo <= current[1] + _EPS:
                current[1] = max(current[1], hi)
            else:
                segments.append((axis, line, current[0], current[1], normal))
                current = [lo, hi]
        segments.append((axis, line, current[0], current[1], normal))
    # Outer loop: follow directed edges; keep the longest loop (rooms have no holes).
    following = {}
    for start, end, *_ in edges:
        following[start] = end
    loops, seen = [], set()
    for start in following:
        if start in seen:
            continue
        loop, point = [], start
        while point not in seen:
            seen.add(point)
            loop.append(point)
            point = following[point]
        loops.append(loop)
    loop = max(loops, key=len)
    polygon = [p for k, p in enumerate(loop) if not _collinear(loop[k - 1], p, loop[(k + 1) % len(loop)])]
    return segments, polygon


def _collinear(a, b, c) -> bool:
    return abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) < 1e-9


def polygon_area(polygon) -> float:
    """Shoelace area of a simple polygon, m^2 (positive when counter-clockwise)."""
    p = np.asarray(polygon, np.float64)
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


class Building:
    """Geometry of a :class:`BuildingSpec`: faces, planes, openings, meshes.

    Attributes
    ----------
    faces : list of WallFace
    planes : list of dict
        Per plane id: ``axis``, ``line``, ``normal_2d``, ``offset``.
    openings : list of Opening
    room_polygons : list of list of (x, y)
    structure_mesh, clutter_mesh : Mesh
        Triangles with attribute = structural label (structure) or clutter index.
    triangle_face : (T,) int64
        Wall face id per structure triangle, -1 for floor, ceiling and soffits.
    triangle_room : (T,) int64
        Room index per structure triangle (for its materials).
    """

    def __init__(self, spec: BuildingSpec) -> None:
        self.spec = spec
        height = spec.ceiling_height_m
        raw = []  # (room, axis, line, s0, s1, normal, kind)
        self.room_polygons = []
        for r, room in enumerate(spec.rooms):
            segments, polygon = room_boundary(room.rects)
            self.room_polygons.append(polygon)
            raw.extend((r, axis, line, s0, s1, normal, "wall") for axis, line, s0, s1, normal in segments)
        self.openings = []
        reveals = []
        holes: dict[int, list] = {}
        for o, spec_opening in enumerate(spec.openings):
            opening, cut, passage = self._resolve_opening(o, spec_opening, raw)
            self.openings.append(opening)
            for index in cut:
                holes.setdefault(index, []).append(passage)
            reveals.extend(self._reveal_faces(opening))
        raw.extend(reveals)
        plane_ids: dict = {}
        self.faces = []
        for index, (room, axis, line, s0, s1, normal, kind) in enumerate(raw):
            key = (axis, round(line, 4), normal)
            plane_id = plane_ids.setdefault(key, len(plane_ids))
            self.faces.append(WallFace(index, plane_id, room, axis, line, s0, s1, normal, kind,
                                       tuple(holes.get(index, ()))))
        self.planes = []
        for (axis, line, normal), plane_id in sorted(plane_ids.items(), key=lambda kv: kv[1]):
            n = np.array([normal[0], normal[1]])
            p = np.array([0.0, line]) if axis == "x" else np.array([line, 0.0])
            self.planes.append({"plane_id": plane_id, "axis": axis, "line": line,
                                "normal_2d": normal, "offset": float(n @ p)})
        self._build_meshes(height)

    # -- openings ---------------------------------------------------------
    def _resolve_opening(self, index, spec_opening, raw):
        t = self.spec.wall_thickness_m
        cx, cy = spec_opening.at
        along, across = (cx, cy) if spec_opening.axis == "x" else (cy, cx)
        half = spec_opening.width_m / 2
        cut, lines, rooms = [], [], []
        for k, (room, axis, line, s0, s1, normal, kind) in enumerate(raw):
            if axis != spec_opening.axis or abs(line - across) > t / 2 + 0.05:
                continue
            if s0 - _EPS <= along - half and along + half <= s1 + _EPS:
                cut.append(k)
                lines.append(line)
                rooms.append(room)
        if not cut:
            raise InputError(f"building {self.spec.name!r}: openings[{index}] at {list(spec_opening.at)}: no wall face of axis "
                       f"{spec_opening.axis!r} within {t / 2 + 0.05:.2f} m holds a {spec_opening.width_m} m opening")
        height = min(spec_opening.height_m, self.spec.ceiling_height_m)
        span = (min(lines), max(lines)) if len(lines) > 1 else _outside_span(lines[0], raw[cut[0]][5], spec_opening.axis, t)
        opening = Opening(index, spec_opening.axis, (cx, cy), spec_opening.width_m, height,
                          tuple(sorted(set(rooms))), span)
        return opening, cut, (along - half, along + half, 0.0, height)

    def _reveal_faces(self, opening: Opening):
        lo, hi = opening.lines
        if hi - lo < 1e-4:
            return []
        along = opening.center[0] if opening.axis == "x" else opening.center[1]
        half = opening.width_m / 2
        other = "y" if opening.axis == "x" else "x"
        room = opening.rooms[0]
        # The two jambs face each other, normals pointing into the passage.
        first = (1.0, 0.0) if other == "y" else (0.0, 1.0)
        second = (-first[0], -first[1])
        return [(room, other, along - half, lo, hi, first, "reveal"),
                (room, other, along + half, lo, hi, second, "reveal")]

    # -- meshes -----------------------------------------------------------
    def _build_meshes(self, height: float) -> None:
        mesh = Mesh([], [], [])
        triangle_face, triangle_room = [], []
        for face in self.faces:
            label = LABEL_WALL0 + face.plane_id
            for s0, s1, z0, z1 in _face_pieces(face, height):
                a, b = face.point(s0), face.point(s1)
                mesh.add_quad(np.array([(a[0], a[1], z0), (b[0], b[1], z0), (b[0], b[1], z1), (a[0], a[1], z1)]), label)
                triangle_face.extend([face.face_id, face.face_id])
                triangle_room.extend([face.room, face.room])
        for r, room in enumerate(self.spec.rooms):
            for x0, y0, x1, y1 in room.rects:
                for z, label in ((0.0, LABEL_FLOOR), (height, LABEL_CEILING)):
                    mesh.add_quad(np.array([(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]), label)
                    triangle_face.extend([-1, -1])
                    triangle_room.extend([r, r])
        for opening in self.openings:
            lo, hi = opening.lines
            if hi - lo < 1e-4:
                continue
            along = opening.center[0] if opening.axis == "x" else opening.center[1]
            a0, a1 = along - opening.width_m / 2, along + opening.width_m / 2
            top_label = LABEL_CEILING if opening.height_m >= self.spec.ceiling_height_m - 1e-6 else LABEL_SOFFIT
            for z, label in ((0.0, LABEL_FLOOR), (opening.height_m, top_label)):
                if opening.axis == "x":
                    corners = [(a0, lo, z), (a1, lo, z), (a1, hi, z), (a0, hi, z)]
                else:
                    corners = [(lo, a0, z), (hi, a0, z), (hi, a1, z), (lo, a1, z)]
                mesh.add_quad(np.array(corners), label)
                triangle_face.extend([-1, -1])
                triangle_room.extend([opening.rooms[0]] * 2)
        self.structure_mesh = mesh
        self.triangle_face = np.array(triangle_face, np.int64)
        self.triangle_room = np.array(triangle_room, np.int64)
        clutter = Mesh([], [], [])
        for index, item in enumerate(self.spec.clutter):
            for lo, hi in clutter_boxes(item):
                clutter.add_box(lo, hi, index)
        self.clutter_mesh = clutter

    # -- ground truth -----------------------------------------------------
    def floor_plan(self) -> dict:
        """The ground-truth floor plan (``gt/building.json``), in the world frame."""
        walls = []
        for face in self.faces:
            a, b = face.point(face.s0), face.point(face.s1)
            walls.append({"id": face.face_id, "plane_id": face.plane_id, "room": face.room, "kind": face.kind,
                          "segment": [a[0], a[1], b[0], b[1]], "normal": list(face.normal_2d),
                          "offset": face.offset, "z_range": [0.0, self.spec.ceiling_height_m],
                          "openings": [list(h) for h in face.holes]})
        doors = [{"id": o.opening_id, "center": list(o.center), "axis": o.axis, "width": o.width_m,
                  "height": o.height_m, "rooms": list(o.rooms)} for o in self.openings]
        rooms = [{"id": r, "name": room.name, "polygon": [list(p) for p in polygon],
                  "area_m2": polygon_area(polygon), "ceiling_height": self.spec.ceiling_height_m}
                 for r, (room, polygon) in enumerate(zip(self.spec.rooms, self.room_polygons))]
        return {"schema": "gt_building/1", "units": "m", "name": self.spec.name,
                "world": "z up, floor at z = 0, x and y along the building's axes",
                "walls": walls, "planes": self.planes, "doors": doors, "rooms": rooms}

    def feature_face(self, feature) -> WallFace:
        """The wall face a window or poster (``at`` on the face, ``axis``) lies on."""
        along, across = feature.at if feature.axis == "x" else feature.at[::-1]
        for face in self.faces:
            if (face.axis == feature.axis and face.kind == "wall" and abs(face.line - across) < 0.05
                    and face.s0 - _EPS <= along <= face.s1 + _EPS):
                return face
        raise InputError(f"building {self.spec.name!r}: no wall face of axis {feature.axis!r} "
                         f"passes within 0.05 m of {list(feature.at)}")

    def in_opening(self, x: float, y: float) -> bool:
        """Whether (x, y) lies in the passage of an opening, inside the wall's thickness."""
        for o in self.openings:
            along, across = (x, y) if o.axis == "x" else (y, x)
            centre = o.center[0] if o.axis == "x" else o.center[1]
            if abs(along - centre) <= o.width_m / 2 and o.lines[0] - _EPS <= across <= o.lines[1] + _EPS:
                return True
        return False

    def room_at(self, x: float, y: float) -> int | None:
        """Index of the room whose free floor contains (x, y), or None."""
        for r, room in enumerate(self.spec.rooms):
            if any(x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in room.rects):
                return r
        return None


def _outside_span(line: float, normal, axis: str, thickness: float) -> tuple[float, float]:
    # An opening to the outside: the passage runs from the face through the wall, away from the room.
    component = normal[1] if axis == "x" else normal[0]
    other = line - component * thickness
    return (min(line, other), max(line, other))


def _face_pieces(face: WallFace, height: float) -> list[tuple[float, float, float, float]]:
    """Rectangles (s0, s1, z0, z1) covering the face minus its holes."""
    cuts = sorted({face.s0, face.s1, *[min(max(v, face.s0), face.s1) for h in face.holes for v in h[:2]]})
    pieces = []
    for s0, s1 in zip(cuts[:-1], cuts[1:]):
        if s1 - s0 < 1e-6:
            continue
        mid = (s0 + s1) / 2
        blocked = sorted((h[2], h[3]) for h in face.holes if h[0] < mid < h[1])
        z = 0.0
        for z0, z1 in blocked:
            if z0 > z + 1e-6:
                pieces.append((s0, s1, z, z0))
            z = max(z, z1)
        if z < height - 1e-6:
            pieces.append((s0, s1, z, height))
    return pieces


def clutter_boxes(item: ClutterSpec) -> list[tuple[np.ndarray, np.ndarray]]:
    """Axis-aligned boxes (lo, hi) that make up one piece of clutter."""
    cx, cy = item.at
    sx, sy, sz = item.size
    lo = np.array([cx - sx / 2, cy - sy / 2, 0.0])
    hi = np.array([cx + sx / 2, cy + sy / 2, sz])

    def box(x0, y0, z0, x1, y1, z1):
        return (np.array([x0, y0, z0]), np.array([x1, y1, z1]))

    if item.kind == "desk":
        top = 0.04
        leg = 0.05
        parts = [box(lo[0], lo[1], sz - top, hi[0], hi[1], sz)]
        for x in (lo[0], hi[0] - leg):
            for y in (lo[1], hi[1] - leg):
                parts.append(box(x, y, 0.0, x + leg, y + leg, sz - top))
        # a modesty panel at the back, along the longer side
        if sx >= sy:
            parts.append(box(lo[0] + leg, hi[1] - 0.03, 0.3, hi[0] - leg, hi[1], sz - top))
        else:
            parts.append(box(hi[0] - 0.03, lo[1] + leg, 0.3, hi[0], hi[1] - leg, sz - top))
        return parts
    if item.kind == "chair":
        seat = 0.45
        leg = 0.04
        parts = [box(lo[0], lo[1], seat - 0.05, hi[0], hi[1], seat)]
        for x in (lo[0], hi[0] - leg):
            for y in (lo[1], hi[1] - leg):
                parts.append(box(x, y, 0.0, x + leg, y + leg, seat - 0.05))
        parts.append(box(lo[0], hi[1] - 0.05, seat, hi[0], hi[1], max(sz, seat + 0.3)))
        return parts
    if item.kind == "person":
        legs = 0.8 * sz / 1.7
        head = 0.22 * sz / 1.7
        parts = [box(cx - sx * 0.35, cy - sy * 0.35, 0.0, cx + sx * 0.35, cy + sy * 0.35, legs),
                 box(lo[0], lo[1], legs, hi[0], hi[1], sz - head),
                 box(cx - 0.09, cy - 0.1, sz - head, cx + 0.09, cy + 0.1, sz)]
        return parts
    return [(lo, hi)]  # cabinet, partition, box

"""Plan exports, checked the way their users open them: the SVG rendered to a picture, the DXF read back by ezdxf."""

import json
import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest

from mapper.export.drawing import door_symbols, room_labels, wall_bodies
from mapper.export.dxf import WALL_THICKNESS_M, build_dxf, write_dxf
from mapper.export.json import read_plan, write_json
from mapper.export.svg import render_svg, svg_to_png
from mapper.plan import FloorPlan, PlanDoor, PlanRoom, PlanWall
from tests.test_cli import assert_one_line_error, floorplan

SVG = "{http://www.w3.org/2000/svg}"


def two_rooms() -> FloorPlan:
    """A 4 x 3 m room (x 0..4, y 0..3) with a 1 m door in its east wall, and a 2 x 3 m room beyond a partition."""
    walls = (
        PlanWall(0, (0.0, 1.0), 0.0, ((0.0, 0.0, 6.0, 0.0),), (0.0, 2.5), 5),    # south, faces north
        PlanWall(1, (0.0, -1.0), -3.0, ((0.0, 3.0, 6.0, 3.0),), (0.0, 2.5), 5),  # north
        PlanWall(2, (1.0, 0.0), 0.0, ((0.0, 0.0, 0.0, 3.0),), (0.0, 2.5), 5),    # west
        PlanWall(3, (-1.0, 0.0), -3.95, ((3.95, 0.0, 3.95, 1.0), (3.95, 2.0, 3.95, 3.0)), (0.0, 2.5), 5),
        PlanWall(4, (1.0, 0.0), 4.05, ((4.05, 0.0, 4.05, 1.0), (4.05, 2.0, 4.05, 3.0)), (0.0, 2.5), 4),
        PlanWall(5, (-1.0, 0.0), -6.0, ((6.0, 0.0, 6.0, 3.0),), (0.0, 2.5), 4),   # east
    )
    doors = (PlanDoor(0, 3, (3.95, 1.5), 1.0, "y"),)
    rooms = (PlanRoom(0, ((0.0, 0.0), (3.95, 0.0), (3.95, 3.0), (0.0, 3.0)), 11.85, 2.5),
             PlanRoom(1, ((4.05, 0.0), (6.0, 0.0), (6.0, 3.0), (4.05, 3.0)), 5.85, None))
    return FloorPlan(walls, doors, rooms)


def test_walls_get_bodies_behind_their_faces_and_partitions_are_filled():
    plan = two_rooms()
    bodies = {b.wall: b.polygon for b in wall_bodies(plan, 0.1)}
    south = bodies[0]
    assert np.isclose(south[:, 1].min(), -0.1) and np.isclose(south[:, 1].max(), 0.0)  # behind its face (y < 0)
    partition = [b.polygon for b in wall_bodies(plan, 0.1) if b.wall in (3, 4)]
    xs = np.concatenate(partition)[:, 0]
    assert np.isclose(xs.min(), 3.95) and np.isclose(xs.max(), 4.05)  # both faces meet in the middle, no overlap
    (label,) = [x for x in room_labels(plan) if x.room == 0]
    assert "11.8 m\u00b2" in label.lines[1] or "11.9 m\u00b2" in label.lines[1]
    assert "3.95 \u00d7 3.00 m" in label.lines[2] and "ceiling 2.50 m" in label.lines[3]
    (door,) = door_symbols(plan)
    assert np.allclose(door.threshold, [[3.95, 1.0], [3.95, 2.0]])
    assert np.allclose(door.leaf_end, [2.95, 1.0])  # swung into the room the wall faces


def test_svg_is_valid_xml_in_metres_with_layers_and_renders_as_a_plan(tmp_path):
    plan = two_rooms()
    svg = render_svg(plan, title="test")
    root = ET.fromstring(svg.encode("utf-8"))
    x0, y0, width, height = map(float, root.get("viewBox").split())
    assert x0 < 0.0 and x0 + width > 6.0 and y0 < -3.0 and y0 + height > 0.0  # metres, y flipped
    assert root.get("width").endswith("mm")
    groups = {g.get("id") for g in root.iter(f"{SVG}g")}
    assert {"rooms", "walls", "doors", "annotations", "scale-bar", "axes"} <= groups
    texts = " ".join("".join(t.itertext()) for t in root.iter(f"{SVG}text"))
    assert "m\u00b2" in texts and "\u00d7" in texts and " m" in texts

    png = tmp_path / "plan.png"
    svg_to_png(svg, png, 800)
    image = cv2.imread(str(png))
    assert image is not None and image.shape[1] == 800
    scale = image.shape[1] / width  # pixels per metre

    def pixel(x, y):
        return image[int(round((-y - y0) * scale)), int(round((x - x0) * scale))].astype(int)

    assert pixel(2.0, -0.05).sum() < 200  # inside the south wall's body: dark
    assert pixel(4.0, 2.5).sum() < 200  # the partition between its two faces
    room = pixel(1.0, 2.0)
    assert room[0] > room[2] + 10 and room.sum() > 600  # pale blue fill (BGR: blue channel highest)
    assert pixel(4.0, 1.2).sum() > 600  # the doorway is open: not drawn as wall
    assert (pixel(-0.5, 1.5) == 255).all()  # outside the building: white paper
    assert pixel(-0.05, -0.05).sum() < 200  # the outside corner is solid


def test_dxf_is_in_metres_audits_clean_and_reads_back(tmp_path):
    import ezdxf

    plan = two_rooms()
    path = write_dxf(plan, tmp_path / "plan.dxf")
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 6  # metres
    assert len(doc.audit().errors) == 0
    assert {"WALLS", "DOORS", "ROOMS", "TEXT"} <= {layer.dxf.name for layer in doc.layers}
    space = doc.modelspace()
    walls = space.query('LWPOLYLINE[layer=="WALLS"]')
    assert len(walls) == sum(len(w.segments) for w in plan.walls)
    assert all(w.closed for w in walls)
    south = [np.array(w.get_points("xy")) for w in walls if np.allclose(np.array(w.get_points("xy"))[:, 1].max(), 0.0)]
    assert len(south) == 1 and np.isclose(south[0][:, 1].min(), -WALL_THICKNESS_M)
    # ... running on through the west and east walls' bodies, so that the corners are solid.
    assert np.isclose(south[0][:, 0].min(), -WALL_THICKNESS_M) and np.isclose(south[0][:, 0].max(), 6.0 + WALL_THICKNESS_M)
    rooms = space.query('LWPOLYLINE[layer=="ROOMS"]')
    areas = sorted(abs(ezdxf.math.area(np.array(r.get_points("xy")).tolist())) for r in rooms)
    assert np.allclose(areas, [5.85, 11.85])
    texts = [t.dxf.text for t in space.query('TEXT[layer=="TEXT"]')]
    assert any("11.8" in t or "11.9" in t for t in texts) and any("\u00d7" in t for t in texts)
    assert len(space.query('ARC[layer=="DOORS"]')) == 1
    assert build_dxf(FloorPlan((), (), ())).audit().errors == []  # an empty plan is a valid (empty) drawing


def test_export_command_writes_svg_dxf_png_and_rejects_bad_input_in_one_line(tmp_path):
    plan_path = write_json(two_rooms(), tmp_path / "floorplan.json")
    assert read_plan(plan_path) == two_rooms()
    result = floorplan("export", plan_path, "--svg", tmp_path / "p.svg", "--dxf", tmp_path / "p.dxf",
                       "--png", tmp_path / "p.png")
    assert result.returncode == 0, result.stderr
    assert all((tmp_path / name).stat().st_size > 0 for name in ("p.svg", "p.dxf", "p.png"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert_one_line_error(floorplan("export", bad, "--svg", tmp_path / "x.svg"), "bad.json", "not JSON")
    document = json.loads(plan_path.read_text())
    del document["walls"][2]["offset"]
    bad.write_text(json.dumps(document))
    assert_one_line_error(floorplan("export", bad, "--svg", tmp_path / "x.svg"), "walls[2]", "offset")
    assert_one_line_error(floorplan("export", tmp_path / "missing.json", "--dxf", tmp_path / "x.dxf"), "no such file")
    assert_one_line_error(floorplan("export", plan_path), "nothing to write")
    assert not (tmp_path / "x.svg").exists()


@pytest.mark.parametrize("faces", [1, 2])
def test_a_doorway_in_a_partition_is_one_door(faces):
    from mapper.config import AssociationConfig, PlanConfig
    from mapper.plan import WallEvidence, build_plan

    def evidence(j, axis, sign, coordinate, stretches):
        return WallEvidence(j, axis, sign, sign * coordinate, np.array(stretches, float), frozenset({0, 1, 2}), 2.5)

    walls = [evidence(0, 0, -1.0, 3.95, [[0.0, 1.0], [2.0, 3.0]]), evidence(1, 0, 1.0, 4.05, [[0.0, 1.0], [2.0, 3.0]])]
    plan = build_plan(walls[:faces], [], [], AssociationConfig(), PlanConfig())
    assert len(plan.doors) == 1 and plan.doors[0].id == 0


def test_a_plan_of_one_wall_still_fits_its_scale_bar_and_axes():
    plan = FloorPlan((PlanWall(0, (1.0, 0.0), 0.0, ((0.0, 0.0, 0.0, 4.0),), (0.0, 2.5), 3),), (), ())
    root = ET.fromstring(render_svg(plan).encode("utf-8"))
    x0, _, width, _ = map(float, root.get("viewBox").split())
    bar = next(g for g in root.iter(f"{SVG}g") if g.get("id") == "scale-bar")
    right = max(float(r.get("x")) + float(r.get("width")) for r in bar.iter(f"{SVG}rect"))
    axes = next(g for g in root.iter(f"{SVG}g") if g.get("id") == "axes")
    assert right < x0 + width and all(float(line.get("x2")) < x0 + width for line in axes.iter(f"{SVG}line"))

"""``floorplan map ... --mcap-out FILE``: poses, walls and the plan as MCAP for Foxglove (published schemas, protobuf).

Topics (frame ids ``world`` and ``camera``; world z up, as ``floorplan.json``):

- ``/tf`` — ``foxglove.FrameTransform`` world -> camera, one per processed
  frame at its timestamp (the optimized trajectory);
- ``/trajectory`` — ``foxglove.PosesInFrame``, the whole camera path;
- ``/walls`` — ``foxglove.SceneUpdate``: each wall piece a box from the
  floor to its top, 0.1 m thick behind its face;
- ``/floorplan`` — ``foxglove.SceneUpdate``: wall segments as lines on the
  floor, room outlines as loops with their area as text, doors as lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from mapper.export.drawing import door_symbols, room_labels

WALL_THICKNESS_M = 0.1


def _stamp(message, seconds: float) -> None:
    message.timestamp.FromNanoseconds(int(round(seconds * 1e9)))


def _pose(pose, position, yaw: float = 0.0) -> None:
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    qx, qy, qz, qw = Rotation.from_euler("z", yaw).as_quat()
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = qx, qy, qz, qw


def write_mcap(result, path: str | Path) -> Path:
    """Write a :class:`mapper.session.MapResult` (its plan and optimized trajectory) to ``path``."""
    from foxglove_schemas_protobuf.Color_pb2 import Color
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
    from mcap_protobuf.writer import Writer

    path = Path(path)
    plan = result.plan
    stamps = np.asarray(result.timestamps, np.float64)
    end = float(stamps[-1]) if len(stamps) else 0.0
    with open(path, "wb") as handle:
        writer = Writer(handle)
        poses = PosesInFrame(frame_id="world")
        _stamp(poses, end)
        for t, pose in zip(stamps, result.world_from_camera):
            transform = FrameTransform(parent_frame_id="world", child_frame_id="camera")
            _stamp(transform, t)
            transform.translation.x, transform.translation.y, transform.translation.z = (float(v) for v in pose[:3, 3])
            qx, qy, qz, qw = Rotation.from_matrix(pose[:3, :3]).as_quat()
            transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w = qx, qy, qz, qw
            ns = int(round(t * 1e9))
            writer.write_message("/tf", transform, log_time=ns, publish_time=ns)
            item = poses.poses.add()
            item.position.x, item.position.y, item.position.z = (float(v) for v in pose[:3, 3])
            item.orientation.x, item.orientation.y, item.orientation.z, item.orientation.w = qx, qy, qz, qw
        ns = int(round(end * 1e9))
        writer.write_message("/trajectory", poses, log_time=ns, publish_time=ns)

        walls = SceneUpdate()
        for wall in plan.walls:
            entity = walls.entities.add(frame_id="world", id=f"wall-{wall.id}")
            _stamp(entity, end)
            normal = np.asarray(wall.normal, np.float64)
            height = max(float(wall.z_range[1]), 0.5)
            for xa, ya, xb, yb in wall.segments:
                a, b = np.array([xa, ya]), np.array([xb, yb])
                centre = (a + b) / 2.0 - normal * WALL_THICKNESS_M / 2.0  # the body lies behind the face
                cube = entity.cubes.add()
                _pose(cube.pose, [centre[0], centre[1], height / 2.0], float(np.arctan2(b[1] - a[1], b[0] - a[0])))
                cube.size.x, cube.size.y, cube.size.z = float(np.linalg.norm(b - a)), WALL_THICKNESS_M, height
                cube.color.CopyFrom(Color(r=0.75, g=0.75, b=0.78, a=0.9))
        writer.write_message("/walls", walls, log_time=ns, publish_time=ns)

        drawing = SceneUpdate()
        entity = drawing.entities.add(frame_id="world", id="plan")
        _stamp(entity, end)
        lines = entity.lines.add(type=LinePrimitive.LINE_LIST, thickness=0.04)
        lines.color.CopyFrom(Color(r=0.1, g=0.1, b=0.1, a=1.0))
        for wall in plan.walls:
            for xa, ya, xb, yb in wall.segments:
                for x, y in ((xa, ya), (xb, yb)):
                    lines.points.add(x=float(x), y=float(y), z=0.01)
        for door in door_symbols(plan):
            line = entity.lines.add(type=LinePrimitive.LINE_STRIP, thickness=0.03)
            line.color.CopyFrom(Color(r=0.17, g=0.48, b=0.85, a=1.0))
            for point in door.threshold:
                line.points.add(x=float(point[0]), y=float(point[1]), z=0.01)
        labels = {label.room: label for label in room_labels(plan)}
        for room in plan.rooms:
            loop = entity.lines.add(type=LinePrimitive.LINE_LOOP, thickness=0.02)
            loop.color.CopyFrom(Color(r=0.35, g=0.55, b=0.82, a=1.0))
            for x, y in room.polygon:
                loop.points.add(x=float(x), y=float(y), z=0.005)
            text = entity.texts.add(billboard=True, font_size=0.3, text=" ".join(labels[room.id].lines[:2]))
            _pose(text.pose, [*labels[room.id].anchor, 0.1])
            text.color.CopyFrom(Color(r=0.14, g=0.25, b=0.37, a=1.0))
        writer.write_message("/floorplan", drawing, log_time=ns, publish_time=ns)
        writer.finish()
    return path

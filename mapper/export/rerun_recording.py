"""A rerun recording of a mapping run: ``floorplan map ... --rerun FILE.rrd | --spawn | --connect ADDR``.

The only module that imports ``rerun``. The run is told frame by frame on
two timelines, ``frame`` (the source's frame index) and ``time`` (its
timestamp):

- ``world`` — static ``RIGHT_HAND_Z_UP`` (the plan's world: z up, x and y
  along the Manhattan axes);
- ``world/camera`` — the camera pose (the graph's latest estimate), with a
  pinhole ``world/camera/image`` holding the colour (JPEG, half
  resolution), and at keyframes the depth and the parser's stages:
  ``segments`` (Sec. II-A regions), ``planes`` (Sec. II-B) and ``layout``
  (the final labels: floor, ceiling, walls — an annotation context names
  and colours them);
- ``world/trajectory`` — the camera path so far;
- ``world/walls`` — wall landmarks as 3D quads from the floor to their top,
  and ``world/plan`` — the floor plan's walls as line strips on the floor,
  both re-logged as the map grows (every ``plan_every`` keyframes) and at
  the end with the final plan;
- ``stats/...`` — per-frame figures as scalars: odometry, parse and graph
  milliseconds, walls in view, landmarks, plan walls and rooms.

A default blueprint lays out the 3D map, the camera view and the figures.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from frame_parser.errors import InputError

WALL_COLOURS = np.array([[230, 80, 70], [70, 170, 90], [240, 170, 40], [150, 90, 200], [40, 160, 200],
                         [200, 90, 150], [120, 120, 60], [60, 110, 230]], np.uint8)
LAYOUT_CLASSES = 60
"""Layout labels get an annotation for nothing, floor, ceiling and this many walls."""


class RerunRecorder:
    """Logs one mapping run to rerun.

    Parameters
    ----------
    save : path or None
        Write a ``.rrd`` file here.
    spawn : bool
        Start a viewer and stream to it.
    connect : str or None
        Stream to a running viewer (``rerun+http://HOST:PORT/proxy``; a bare ``HOST:PORT`` is completed).
    intrinsics : CameraIntrinsics
    image_scale : float
        Images are logged at this fraction of their size.
    """

    def __init__(self, intrinsics, save: str | Path | None = None, spawn: bool = False,
                 connect: str | None = None, image_scale: float = 0.5, plan_every: int = 10) -> None:
        import rerun as rr
        import rerun.blueprint as rrb

        self._rr = rr
        self.plan_every = max(int(plan_every), 1)
        self._scale = float(image_scale)
        self._size = (max(int(round(intrinsics.width * image_scale)), 1),
                      max(int(round(intrinsics.height * image_scale)), 1))
        self.rec = rr.RecordingStream("floorplan")
        blueprint = rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="map"),
                rrb.Vertical(rrb.Spatial2DView(origin="world/camera/image", name="camera and parse"),
                             rrb.TimeSeriesView(origin="stats", name="figures")),
                column_shares=[3, 2]),
            collapse_panels=True)
        if save is not None:
            path = Path(save)
            if path.is_dir() or not path.parent.exists():
                raise InputError(f"{path}: cannot write a recording there (a folder, or its folder is missing)")
            self.rec.save(str(path), default_blueprint=blueprint)
        elif spawn:
            self.rec.spawn(default_blueprint=blueprint)
        elif connect is not None:
            url = connect if "://" in connect else f"rerun+http://{connect}/proxy"
            self.rec.connect_grpc(url, default_blueprint=blueprint)
        else:
            raise ValueError("RerunRecorder needs save, spawn or connect")
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        s = self._scale
        rec.log("world/camera/image", rr.Pinhole(
            focal_length=[intrinsics.fx * s, intrinsics.fy * s],
            principal_point=[(intrinsics.cx + 0.5) * s - 0.5, (intrinsics.cy + 0.5) * s - 0.5],
            width=self._size[0], height=self._size[1], camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=0.4), static=True)
        classes = [(0, "nothing", (0, 0, 0)), (1, "floor", (70, 110, 230)), (2, "ceiling", (200, 200, 200))]
        classes += [(10 + k, f"wall {k}", tuple(int(c) for c in WALL_COLOURS[k % len(WALL_COLOURS)]))
                    for k in range(LAYOUT_CLASSES)]
        rec.log("world/camera/image/layout", rr.AnnotationContext(classes), static=True)
        self._trajectory: list[np.ndarray] = []

    def _time(self, index: int, timestamp: float) -> None:
        self.rec.set_time("frame", sequence=int(index))
        self.rec.set_time("time", duration=float(timestamp))

    def _image(self, image: np.ndarray, interpolation: int) -> np.ndarray:
        return cv2.resize(image, self._size, interpolation=interpolation)

    def frame(self, frame, world_from_camera: np.ndarray | None, timings_ms: dict[str, float]) -> None:
        """One tracked frame: its colour and the camera pose (None before the map has started)."""
        rr = self._rr
        self._time(frame.index, frame.timestamp)
        self.rec.log("world/camera/image/rgb", rr.Image(self._image(frame.rgb, cv2.INTER_AREA)).compress(jpeg_quality=75))
        if world_from_camera is not None:
            self.rec.log("world/camera", rr.Transform3D(translation=world_from_camera[:3, 3],
                                                        mat3x3=world_from_camera[:3, :3]))
            self._trajectory.append(world_from_camera[:3, 3].copy())
            if len(self._trajectory) % 10 == 1:
                self.rec.log("world/trajectory", rr.LineStrips3D([np.array(self._trajectory)], colors=[[217, 130, 43]],
                                                                 radii=[0.01]))
        for name, value in timings_ms.items():
            self.rec.log(f"stats/ms/{name}", rr.Scalars(float(value)))

    def keyframe(self, frame, observation, stages: dict | None, walls_associated: int, landmarks: int) -> None:
        """A parsed keyframe: depth, the parser's stages, what it saw."""
        rr = self._rr
        self._time(frame.index, frame.timestamp)
        depth_mm = np.clip(self._image(frame.depth_m.astype(np.float32), cv2.INTER_NEAREST) * 1000.0, 0, 65535)
        self.rec.log("world/camera/image/depth", rr.DepthImage(depth_mm.astype(np.uint16), meter=1000.0))
        for name, labels in (stages or {}).items():
            labels = np.asarray(labels)
            if labels.shape[::-1] != self._size:
                labels = cv2.resize(labels.astype(np.int32).astype(np.float32), self._size,
                                    interpolation=cv2.INTER_NEAREST).astype(np.int32)
            if name == "layout":
                self.rec.log("world/camera/image/layout", rr.SegmentationImage(labels.astype(np.uint16)))
            else:  # segments / planes: arbitrary ids, shown in a colour per id
                self.rec.log(f"world/camera/image/{name}", rr.SegmentationImage((labels.astype(np.int64) + 1)
                                                                                .astype(np.uint16)))
        self.rec.log("stats/walls_in_view", rr.Scalars(float(0 if observation is None else len(observation.walls))))
        self.rec.log("stats/walls_associated", rr.Scalars(float(walls_associated)))
        self.rec.log("stats/landmarks", rr.Scalars(float(landmarks)))

    def plan(self, plan, index: int | None = None, timestamp: float | None = None) -> None:
        """The floor plan so far: walls as quads from floor to top, and as line strips on the floor."""
        rr = self._rr
        if index is not None:
            self._time(index, timestamp if timestamp is not None else 0.0)
        vertices, triangles, colours, strips = [], [], [], []
        for wall in plan.walls:
            top = max(float(wall.z_range[1]), 0.5)
            colour = WALL_COLOURS[wall.id % len(WALL_COLOURS)]
            for xa, ya, xb, yb in wall.segments:
                base = len(vertices)
                vertices += [[xa, ya, 0.0], [xb, yb, 0.0], [xb, yb, top], [xa, ya, top]]
                triangles += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
                colours += [colour] * 4
                strips.append([[xa, ya, 0.01], [xb, yb, 0.01]])
        if vertices:
            self.rec.log("world/walls", rr.Mesh3D(vertex_positions=np.array(vertices, np.float32),
                                                  triangle_indices=np.array(triangles, np.uint32),
                                                  vertex_colors=np.array(colours, np.uint8)))
            self.rec.log("world/plan", rr.LineStrips3D(strips, colors=[[20, 20, 20]], radii=[0.03]))
        rooms = [[[x, y, 0.005] for x, y in room.polygon] + [[room.polygon[0][0], room.polygon[0][1], 0.005]]
                 for room in plan.rooms]
        if rooms:
            self.rec.log("world/plan/rooms", rr.LineStrips3D(rooms, colors=[[90, 140, 210]], radii=[0.015]))
        self.rec.log("stats/plan_walls", rr.Scalars(float(len(plan.walls))))
        self.rec.log("stats/plan_rooms", rr.Scalars(float(len(plan.rooms))))

    def finish(self, result) -> None:
        """At the last frame: the final plan and the whole optimized trajectory (a :class:`MapResult`)."""
        if len(result.frame_indices):
            self._time(result.frame_indices[-1], float(result.timestamps[-1]))
        self.plan(result.plan)
        if len(result.world_from_camera):
            self.rec.log("world/trajectory", self._rr.LineStrips3D([result.world_from_camera[:, :3, 3]],
                                                                   colors=[[217, 130, 43]], radii=[0.01]))

    def close(self) -> None:
        """Flush and close the recording (the .rrd file is complete after this)."""
        self.rec.disconnect()

    def __enter__(self) -> "RerunRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

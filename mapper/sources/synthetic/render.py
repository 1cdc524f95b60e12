"""CPU ray casting of a :class:`Building` with open3d's ``RaycastingScene``.

Each view is cast twice: against the structure alone (the clutter-free
ground-truth layout: labels, depth, which wall faces are in view) and against
structure plus clutter (what the camera sees: colour and the sensor's depth).
Rays are ``world_from_camera`` applied to (x_n, y_n, 1), so the hit distance
is the depth z directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frame_parser.config import SensorConfig
from frame_parser.frame import CameraIntrinsics
from frame_parser.open3d_loader import import_open3d
from mapper.sources.synthetic.building import LABEL_CEILING, LABEL_FLOOR, LABEL_SOFFIT, LABEL_WALL0, Building
from mapper.sources.synthetic.noise import apply_sensor_model

_MISS = 4294967295  # RaycastingScene.INVALID_ID

WALL_PAINTS = np.array([[0.86, 0.84, 0.78], [0.78, 0.82, 0.86], [0.88, 0.80, 0.70], [0.80, 0.86, 0.78],
                        [0.90, 0.90, 0.88], [0.84, 0.76, 0.76], [0.74, 0.78, 0.72], [0.92, 0.86, 0.74]])
CLUTTER_COLOURS = {"desk": (0.55, 0.40, 0.26), "chair": (0.16, 0.17, 0.22), "cabinet": (0.58, 0.59, 0.62),
                   "partition": (0.36, 0.43, 0.56), "person": (0.70, 0.25, 0.22), "box": (0.62, 0.49, 0.31)}


@dataclass(frozen=True)
class RenderedView:
    """One rendered frame and its exact ground truth.

    Attributes
    ----------
    rgb : (H, W, 3) uint8
        Shaded, textured colour with clutter.
    depth_m : (H, W) float32
        What the sensor reports (with clutter; noisy if the model is on), 0 = missing.
    exact_depth_m : (H, W) float32
        Exact depth with clutter, before the sensor model.
    layout_depth_m : (H, W) float32
        Exact depth of the structure alone (the layout behind the clutter), 0 = none.
    labels : (H, W) uint16
        Structure alone: 0 none, 1 floor, 2 ceiling, 3 lintel underside, 10 + plane id.
    layout_face : (H, W) int32
        Wall face id the structure-only ray meets, -1 otherwise.
    layout_s : (H, W) float32
        Position along that face (x or y of the hit), metres.
    observed_face : (H, W) int32
        Wall face id where the sensor actually measured that face (not clutter, not glass,
        depth kept), -1 otherwise.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    exact_depth_m: np.ndarray
    layout_depth_m: np.ndarray
    labels: np.ndarray
    layout_face: np.ndarray
    layout_s: np.ndarray
    observed_face: np.ndarray


class Renderer:
    """Ray caster of one building for one camera."""

    def __init__(self, building: Building, intrinsics: CameraIntrinsics, sensor: SensorConfig,
                 image_noise: float = 2.0, noise: bool = True) -> None:
        o3d = import_open3d()
        self.building = building
        self.intrinsics = intrinsics
        self.sensor = sensor
        self.image_noise = image_noise
        self.noise = noise
        self._o3c = o3d.core
        vertices, triangles, self._struct_label = building.structure_mesh.arrays()
        self._struct_scene = o3d.t.geometry.RaycastingScene()
        self._struct_scene.add_triangles(vertices, triangles)
        self._full_scene = o3d.t.geometry.RaycastingScene()
        self._full_scene.add_triangles(vertices, triangles)
        c_vertices, c_triangles, self._clutter_index = building.clutter_mesh.arrays()
        if len(c_triangles):
            self._full_scene.add_triangles(c_vertices, c_triangles)
        self._faces = building.faces
        self._face_axis_is_x = np.array([f.axis == "x" for f in building.faces] + [False])
        self._face_is_reveal = np.array([f.kind == "reveal" for f in building.faces] + [False])
        kinds = [c.kind for c in building.spec.clutter]
        palette = np.array([CLUTTER_COLOURS[k] for k in kinds] + [(0.5, 0.5, 0.5)])
        tint = np.random.default_rng(building.spec.seed + 7).uniform(0.75, 1.15, (len(palette), 1))
        self._clutter_colour = np.clip(palette * tint, 0, 1)
        self._features = [(building.feature_face(w), w, "window") for w in building.spec.windows]
        self._features += [(building.feature_face(p), p, "poster") for p in building.spec.posters]
        x_n, y_n = intrinsics.normalized_grid()
        self._rays_c = np.stack([x_n, y_n, np.ones_like(x_n)], axis=-1).reshape(-1, 3)

    def coverage(self, world_from_camera: np.ndarray, step_px: int = 8) -> tuple[float, float]:
        """Shares of (every ``step_px``-th) pixels that see the floor and that see clutter, with clutter."""
        rays_c = self._rays_c.reshape(self.intrinsics.height, self.intrinsics.width, 3)[::step_px, ::step_px]
        directions_w = rays_c.reshape(-1, 3) @ world_from_camera[:3, :3].T
        origin = np.broadcast_to(world_from_camera[:3, 3], directions_w.shape)
        hits = self._full_scene.cast_rays(self._o3c.Tensor(np.concatenate([origin, directions_w], 1).astype(np.float32)))
        geometry = hits["geometry_ids"].numpy().astype(np.int64)
        prim = hits["primitive_ids"].numpy().astype(np.int64)
        structure = geometry == 0
        floor = structure & (self._struct_label[np.where(structure, prim, 0)] == LABEL_FLOOR)
        return float(floor.mean()), float((geometry == 1).mean())

    def render(self, world_from_camera: np.ndarray, rng: np.random.Generator) -> RenderedView:
        """Render one view from ``world_from_camera`` (4x4, OpenCV camera frame)."""
        h, w = self.intrinsics.height, self.intrinsics.width
        directions_w = self._rays_c @ world_from_camera[:3, :3].T
        origin_w = world_from_camera[:3, 3]
        rays = np.concatenate([np.broadcast_to(origin_w, directions_w.shape), directions_w], axis=1)
        rays_t = self._o3c.Tensor(rays.astype(np.float32))
        layout = self._struct_scene.cast_rays(rays_t)
        full = self._full_scene.cast_rays(rays_t)

        t_layout = layout["t_hit"].numpy()
        prim_layout = layout["primitive_ids"].numpy().astype(np.int64)
        hit_layout = np.isfinite(t_layout) & (prim_layout != _MISS)
        prim_layout = np.where(hit_layout, prim_layout, 0)
        labels = np.where(hit_layout, self._struct_label[prim_layout], 0).astype(np.uint16)
        layout_face = np.where(hit_layout, self.building.triangle_face[prim_layout], -1).astype(np.int32)
        layout_depth = np.where(hit_layout, t_layout, 0.0).astype(np.float32)
        points_layout = origin_w + directions_w * np.where(hit_layout, t_layout, 0.0)[:, None]
        face_x = self._face_axis_is_x[layout_face]
        layout_s = np.where(face_x, points_layout[:, 0], points_layout[:, 1]).astype(np.float32)

        t_full = full["t_hit"].numpy()
        geometry = full["geometry_ids"].numpy().astype(np.int64)
        prim_full = full["primitive_ids"].numpy().astype(np.int64)
        hit_full = np.isfinite(t_full) & (geometry != _MISS)
        is_struct = hit_full & (geometry == 0)
        is_clutter = hit_full & (geometry == 1)
        exact_depth = np.where(hit_full, t_full, 0.0).astype(np.float32)
        points_w = origin_w + directions_w * np.where(hit_full, t_full, 0.0)[:, None]
        normals_w = full["primitive_normals"].numpy().astype(np.float64)
        ray_unit = directions_w / np.linalg.norm(directions_w, axis=1, keepdims=True)
        cos_incidence = np.abs(np.sum(normals_w * ray_unit, axis=1))

        struct_prim = np.where(is_struct, prim_full, 0)
        full_label = np.where(is_struct, self._struct_label[struct_prim], 0)
        full_face = np.where(is_struct, self.building.triangle_face[struct_prim], -1)
        full_room = self.building.triangle_room[struct_prim]
        full_s = np.where(self._face_axis_is_x[full_face], points_w[:, 0], points_w[:, 1])

        colour, glass = self._shade(points_w, normals_w, ray_unit, cos_incidence, full_label, full_face, full_room,
                                    full_s, is_struct, is_clutter, np.where(is_clutter, prim_full, 0), rng)
        glass_img = glass.reshape(h, w)
        if self.noise:
            depth = apply_sensor_model(exact_depth.reshape(h, w), cos_incidence.reshape(h, w), glass_img,
                                       self.sensor, rng)
            noisy = colour + rng.normal(0.0, self.image_noise, colour.shape)
        else:
            depth = np.where(glass_img, 0.0, exact_depth.reshape(h, w)).astype(np.float32)
            noisy = colour
        rgb = np.clip(np.round(noisy), 0, 255).astype(np.uint8).reshape(h, w, 3)
        observed = np.where((depth.reshape(-1) > 0) & (full_face >= 0), full_face, -1).astype(np.int32)
        return RenderedView(rgb, depth, exact_depth.reshape(h, w), layout_depth.reshape(h, w),
                            labels.reshape(h, w), layout_face.reshape(h, w), layout_s.reshape(h, w),
                            observed.reshape(h, w))

    # -- appearance -------------------------------------------------------
    def _shade(self, points_w, normals_w, ray_unit, cos_incidence, label, face, room, s, is_struct, is_clutter,
               clutter_prim, rng):
        seed = self.building.spec.seed
        n = len(points_w)
        albedo = np.zeros((n, 3))
        x, y, z = points_w[:, 0], points_w[:, 1], points_w[:, 2]
        paint = WALL_PAINTS[(room + seed) % len(WALL_PAINTS)]

        walls = is_struct & (label >= LABEL_WALL0)
        w = np.flatnonzero(walls)
        albedo[w] = paint[w] * (1.0 + 0.05 * (_value_noise(s[w], z[w], 0.7, seed) - 0.5))[:, None]
        albedo[walls & (z < 0.09)] = np.array([0.93, 0.93, 0.9]) * 0.8  # skirting board
        r = np.flatnonzero(walls & self._face_is_reveal[face])
        albedo[r] = np.array([0.62, 0.47, 0.32]) * (0.9 + 0.2 * _value_noise(s[r], z[r], 0.3, seed + 1))[:, None]
        soffit = is_struct & (label == LABEL_SOFFIT)
        albedo[soffit] = paint[soffit]

        floor = is_struct & (label == LABEL_FLOOR)
        style = (room + seed) % 3
        k = np.flatnonzero(floor & (style == 0))  # wooden planks along x
        row = np.floor(y[k] / 0.19)
        tone = 0.8 + 0.35 * _hash(row, np.floor((x[k] + 0.7 * row) / 1.3), seed)
        gap = np.abs(y[k] / 0.19 - np.round(y[k] / 0.19)) * 0.19 < 0.004
        albedo[k] = np.array([0.58, 0.40, 0.24]) * (tone * np.where(gap, 0.55, 1.0))[:, None]
        k = np.flatnonzero(floor & (style == 1))  # 0.5 m tiles with grout
        xk, yk = x[k], y[k]
        grout = np.minimum(np.abs(xk / 0.5 - np.round(xk / 0.5)), np.abs(yk / 0.5 - np.round(yk / 0.5))) * 0.5 < 0.006
        tile = np.array([0.74, 0.73, 0.70]) * (0.92 + 0.12 * _hash(np.floor(xk / 0.5), np.floor(yk / 0.5), seed))[:, None]
        albedo[k] = np.where(grout[:, None], np.array([0.42, 0.41, 0.40]), tile)
        k = np.flatnonzero(floor & (style == 2))  # carpet
        albedo[k] = np.array([0.38, 0.40, 0.46]) * (0.9 + 0.2 * _value_noise(x[k], y[k], 0.25, seed + 2))[:, None]

        ceiling = is_struct & (label == LABEL_CEILING)
        k = np.flatnonzero(ceiling)  # suspended-ceiling grid
        grid = np.minimum(np.abs(x[k] / 0.6 - np.round(x[k] / 0.6)), np.abs(y[k] / 0.6 - np.round(y[k] / 0.6))) * 0.6 < 0.012
        albedo[k] = np.where(grid[:, None], np.array([0.72, 0.72, 0.72]), np.array([0.93, 0.93, 0.92]))

        glass = np.zeros(n, bool)
        for index, (feature_face, feature, kind) in enumerate(self._features):
            along = feature.at[0] if feature.axis == "x" else feature.at[1]
            inside = (walls & (face == feature_face.face_id) & (np.abs(s - along) <= feature.width_m / 2)
                      & (z >= feature.sill_m) & (z <= feature.sill_m + feature.height_m))
            if not inside.any():
                continue
            border = ((np.abs(s - along) > feature.width_m / 2 - 0.05) | (z < feature.sill_m + 0.05)
                      | (z > feature.sill_m + feature.height_m - 0.05))
            if kind == "window":
                sky = np.array([0.80, 0.88, 0.97]) * (0.9 + 0.1 * np.clip((z - feature.sill_m) / feature.height_m, 0, 1))[:, None]
                albedo[inside] = sky[inside]
                albedo[inside & border] = np.array([0.95, 0.95, 0.95])
                glass |= inside & ~border
            else:
                colour = np.random.default_rng(seed * 1000 + index).uniform(0.15, 0.9, 3)
                second = np.random.default_rng(seed * 1000 + index + 500).uniform(0.1, 0.9, 3)
                stripes = (np.floor((z - feature.sill_m) / max(feature.height_m / 5, 0.05)) % 2) == 0
                albedo[inside] = colour
                albedo[inside & stripes] = second
                albedo[inside & border] = np.array([0.12, 0.12, 0.12])

        albedo[is_clutter] = self._clutter_colour[self._clutter_index[clutter_prim[is_clutter]]]
        desk_top = is_clutter & (normals_w[:, 2] ** 2 > 0.9)
        albedo[desk_top] *= 1.15

        light = np.array([0.35, 0.25, 0.9]) / np.linalg.norm([0.35, 0.25, 0.9])
        facing = np.where(np.sum(normals_w * ray_unit, axis=1, keepdims=True) > 0, -normals_w, normals_w)
        diffuse = np.clip(facing @ light, 0.0, 1.0)
        shade = 0.42 + 0.33 * diffuse + 0.25 * cos_incidence
        colour = 255.0 * np.clip(albedo * shade[:, None], 0, 1)
        colour[~(is_struct | is_clutter)] = 0.0
        return colour, glass


def _hash(a: np.ndarray, b: np.ndarray, seed: int) -> np.ndarray:
    """Deterministic pseudo-random values in [0, 1) per integer lattice cell."""
    a = np.asarray(a, np.float64).astype(np.int64)
    b = np.asarray(b, np.float64).astype(np.int64)
    h = (a * 73856093) ^ (b * 19349663) ^ (seed * 83492791)
    h = (h ^ (h >> 13)) * 1274126177
    return ((h ^ (h >> 16)) & 0xFFFF) / 65536.0


def _value_noise(a: np.ndarray, b: np.ndarray, scale: float, seed: int) -> np.ndarray:
    """Smooth noise in [0, 1): bilinear interpolation of lattice hashes at ``scale`` metres."""
    u, v = a / scale, b / scale
    i, j = np.floor(u), np.floor(v)
    fu, fv = u - i, v - j
    fu, fv = fu * fu * (3 - 2 * fu), fv * fv * (3 - 2 * fv)
    c00, c10 = _hash(i, j, seed), _hash(i + 1, j, seed)
    c01, c11 = _hash(i, j + 1, seed), _hash(i + 1, j + 1, seed)
    return (c00 * (1 - fu) + c10 * fu) * (1 - fv) + (c01 * (1 - fu) + c11 * fu) * fv

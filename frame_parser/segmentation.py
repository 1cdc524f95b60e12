"""Sec. II-A — edge-accurate segmentation of the colour image.

Canny edgels (thinned to one per small cell), the image border and a coarse
grid are triangulated (Delaunay, OpenCV's ``Subdiv2D``), so triangle sides
follow image edges. Triangles are then merged agglomeratively: a heap holds
every pair of adjacent regions keyed by a *normalized boundary cost*, the
cheapest pair is merged, and the merged region's pairs are re-keyed, until the
cheapest cost exceeds a threshold.

The paper leaves the cost open (PAPER.md, **open**). Ours grows with the
colour difference of the two regions' mean HSV (embedded as a cone,
(S cos H, S sin H, V), so hue wraps and is ignored where saturation is low),
grows with the fraction of their shared boundary that lies on Canny edgels,
and falls with the shared boundary relative to the smaller perimeter:

    cost(a, b) = (|c_a - c_b| + edge_weight * f_edge(a, b)) / sqrt(L_ab / min(P_a, P_b))

Regions below ``min_region_px`` are finally merged into their cheapest neighbour.

Triangles are filled scan-line by scan-line in a numba-compiled loop (one
OpenCV call per triangle cost more in Python than the filling itself).

Two merge orders are available (``SegmentationConfig.merge``): the paper's
heap, one pair at a time, and ``rounds`` (vectorized, ours; Boruvka's
scheme): each round every region picks its cheapest neighbour, all picked
pairs under the threshold merge at once, and the costs are recomputed. The
heap's order is exact; rounds differ where a region's cheapest neighbour
would have changed within a round. Both are measured in the README.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import cv2
import numba
import numpy as np

from frame_parser.config import SegmentationConfig


@dataclass(frozen=True)
class Segmentation:
    """Result of Sec. II-A.

    Attributes
    ----------
    labels : (H, W) int32
        Region index of every pixel, 0 .. n_regions - 1 (every pixel in exactly one region).
    edges : (H, W) bool
        Canny edgels.
    vertices_px : (V, 2) float64
        Triangulation vertices, pixel (u, v).
    triangles : (T, 3) int32
        Vertex indices of each Delaunay triangle.
    triangle_region : (T,) int32
        Region of each triangle.
    mean_hsv : (R, 3) float64
        Mean colour of each region as (S cos H, S sin H, V), each in [-1, 1] / [0, 1].
    region_px : (R,) int64
        Pixels per region.
    """

    labels: np.ndarray
    edges: np.ndarray
    vertices_px: np.ndarray
    triangles: np.ndarray
    triangle_region: np.ndarray
    mean_hsv: np.ndarray
    region_px: np.ndarray

    @property
    def n_regions(self) -> int:
        """Number of regions R."""
        return int(self.region_px.shape[0])


_HUE_RAD = np.arange(256, dtype=np.float32) * np.float32(2 * np.pi / 256)
_HUE_COS, _HUE_SIN = np.cos(_HUE_RAD), np.sin(_HUE_RAD)
_UNIT = np.arange(256, dtype=np.float32) * np.float32(1 / 255)  # 8-bit value -> [0, 1], as uint8 * float32(1 / 255)


def colour_planes(rgb: np.ndarray, dtype=np.float32) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (3, H, W) HSV cone planes S cos H, S sin H, V, in [-1, 1].

    Channel-first (each plane contiguous, for per-channel sums); every value is the
    same single-precision product as in :func:`colour_embedding`, read from 256-entry
    tables, and stored as ``dtype`` (float64: ready for ``np.bincount`` weights).
    """
    hue, sat, val = cv2.split(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV_FULL))
    sat = cv2.LUT(sat, _UNIT)
    out = np.empty((3, *hue.shape), dtype)
    np.multiply(sat, cv2.LUT(hue, _HUE_COS), out=out[0])  # a float32 product (the loop follows the inputs)
    np.multiply(sat, cv2.LUT(hue, _HUE_SIN), out=out[1])
    out[2] = cv2.LUT(val, _UNIT)
    return out


def colour_embedding(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W, 3) float32 HSV cone (S cos H, S sin H, V), in [-1, 1]."""
    return np.ascontiguousarray(np.moveaxis(colour_planes(rgb), 0, -1))


def detect_edges(rgb: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """(H, W) bool Canny edgels of the intensity image."""
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    if config.blur_sigma_px > 0:
        gray = cv2.GaussianBlur(gray, (0, 0), config.blur_sigma_px)
    return cv2.Canny(gray, config.canny_low, config.canny_high, L2gradient=True) > 0


def triangulation_vertices(edges: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Vertices to triangulate: thinned edgels, the border, a coarse grid.

    Returns
    -------
    vertices_px : (V, 2) float64
        Unique pixel (u, v) positions.
    """
    h, w = edges.shape
    cell = max(int(config.edgel_spacing_px), 1)
    # The first edgel (in raster order) of every cell x cell block; Canny finds no edgels on the
    # outermost pixels, so edges that reach the border are carried onto it, so that no border triangle
    # bridges them.
    marked = _mark_thinned_edgels(edges, cell, max(cell, 3))
    step = max(int(config.border_spacing_px), 1)
    us = np.unique(np.append(np.arange(0, w, step), w - 1))
    vs = np.unique(np.append(np.arange(0, h, step), h - 1))
    marked[0, us] = marked[h - 1, us] = True
    marked[vs, 0] = marked[vs, w - 1] = True
    if config.grid_spacing_px > 0:
        g = config.grid_spacing_px
        gu, gv = np.meshgrid(np.arange(g // 2, w, g), np.arange(g // 2, h, g))
        grid = np.stack([gu.ravel(), gv.ravel()], axis=1)
        # Only where no edgel is near: a grid point next to an edge would cut across it.
        near = cv2.dilate(edges.astype(np.uint8), np.ones((2 * cell + 1, 2 * cell + 1), np.uint8))
        grid = grid[near[grid[:, 1], grid[:, 0]] == 0]
        marked[grid[:, 1], grid[:, 0]] = True
    u, v = np.nonzero(marked.T)  # sorted by u, then v
    return np.stack([u, v], axis=1).astype(np.float64)


@numba.njit(cache=True, nogil=True)
def _mark_thinned_edgels(edges, cell, near):  # pragma: no cover - compiled
    """(H, W) bool: the first edgel of each cell, and every edgel within ``near`` of a side moved onto it."""
    h, w = edges.shape
    marked = np.zeros((h, w), np.bool_)
    cells_per_row = w // cell + 1
    taken = np.zeros((h // cell + 1) * cells_per_row, np.bool_)
    for r in range(h):
        for c in range(w):
            if not edges[r, c]:
                continue
            key = (r // cell) * cells_per_row + c // cell
            if not taken[key]:
                taken[key] = True
                marked[r, c] = True
            if r < near:
                marked[0, c] = True
            if r >= h - near:
                marked[h - 1, c] = True
            if c < near:
                marked[r, 0] = True
            if c >= w - near:
                marked[r, w - 1] = True
    return marked


def triangulate(vertices_px: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Delaunay triangles of ``vertices_px`` inside a ``(W, H)`` image.

    Returns
    -------
    triangles : (T, 3) int32
        Indices into ``vertices_px``.
    """
    w, h = size
    subdiv = cv2.Subdiv2D((0, 0, w, h))
    subdiv.insert(vertices_px.astype(np.float32))
    corners = np.asarray(subdiv.getTriangleList(), np.float32).reshape(-1, 3, 2)  # () when the points are collinear
    inside = np.all((corners[..., 0] >= 0) & (corners[..., 0] <= w - 1) & (corners[..., 1] >= 0)
                    & (corners[..., 1] <= h - 1), axis=1)
    corners = np.round(corners[inside]).astype(np.int64)
    # Vertices sit on integer pixels, so a lookup table maps corners back to vertex indices.
    lookup = np.full(w * h, -1, np.int64)
    vertex_px = np.round(vertices_px).astype(np.int64)
    lookup[vertex_px[:, 1] * w + vertex_px[:, 0]] = np.arange(len(vertices_px))
    ids = lookup[corners[..., 1] * w + corners[..., 0]]
    ids = ids[np.all(ids >= 0, axis=1)]
    area = _signed_area(vertices_px, ids)
    return ids[np.abs(area) > 1e-9].astype(np.int32)


def _signed_area(vertices_px: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (vertices_px[triangles[:, k]] for k in range(3))
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def rasterize(vertices_px: np.ndarray, triangles: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W) int32 triangle index of every pixel.

    A pixel belongs to every triangle whose closed area holds its centre (the
    vertices sit on pixel centres, so the test is exact in integers), and of
    those to the last; pixels on no triangle take a neighbour's.
    """
    w, h = size
    corners = np.round(vertices_px[triangles]).astype(np.int64) if len(triangles) else np.zeros((0, 3, 2), np.int64)
    image = _fill_triangles(corners, h, w)
    for _ in range(8):
        missing = image < 0
        if not missing.any():
            return image
        grown = cv2.dilate(image.astype(np.float32), np.ones((3, 3), np.uint8)).astype(np.int32)
        image[missing] = grown[missing]
    return np.maximum(image, 0)


@numba.njit(cache=True, nogil=True)
def _fill_triangles(corners, h, w):  # pragma: no cover - compiled
    """Scan-line fill of (T, 3, 2) integer (u, v) triangles into an (h, w) int32 index image, -1 elsewhere."""
    image = np.full((h, w), -1, np.int32)
    for k in range(corners.shape[0]):
        u0, v0 = corners[k, 0, 0], corners[k, 0, 1]
        u1, v1 = corners[k, 1, 0], corners[k, 1, 1]
        u2, v2 = corners[k, 2, 0], corners[k, 2, 1]
        if (u1 - u0) * (v2 - v0) - (v1 - v0) * (u2 - u0) < 0:  # counter-clockwise in (u, v): inside is left
            u1, v1, u2, v2 = u2, v2, u1, v1
        top, bottom = max(min(v0, v1, v2), 0), min(max(v0, v1, v2), h - 1)
        for v in range(top, bottom + 1):
            low, high = 0, w - 1
            for a_u, a_v, b_u, b_v in ((u0, v0, u1, v1), (u1, v1, u2, v2), (u2, v2, u0, v0)):
                # (b - a) x (p - a) >= 0 for p = (u, v): rise * (u - a_u) <= run * (v - a_v)
                rise, run = b_v - a_v, (b_u - a_u) * (v - a_v)
                if rise > 0:
                    high = min(high, a_u + run // rise)
                elif rise < 0:
                    low = max(low, a_u - (-run // rise))  # a_u + ceil(run / rise)
                elif run < 0:
                    high = -1
            for u in range(low, high + 1):
                image[v, u] = k
    return image


@numba.njit(cache=True, nogil=True)
def _triangle_sums(triangle_of_pixel, hsv, unit, hue_cos, hue_sin, n_triangles):  # pragma: no cover - compiled
    """Pixels (T,) and colour sums (T, 3) per triangle, in pixel order (as ``np.bincount`` adds).

    Each pixel's colour is :func:`colour_planes`' value: the same single-precision products of the
    same tables, from its (H, S, V) bytes.
    """
    count = np.zeros(n_triangles, np.int64)
    total = np.zeros((n_triangles, 3))
    for p in range(triangle_of_pixel.shape[0]):
        t = triangle_of_pixel[p]
        hue, sat = hsv[p, 0], unit[hsv[p, 1]]
        count[t] += 1
        total[t, 0] += np.float64(sat * hue_cos[hue])
        total[t, 1] += np.float64(sat * hue_sin[hue])
        total[t, 2] += np.float64(unit[hsv[p, 2]])
    return count, total


def segment(rgb: np.ndarray, config: SegmentationConfig) -> Segmentation:
    """Segment an RGB image into regions that follow its edges (Sec. II-A).

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    config : SegmentationConfig

    Returns
    -------
    Segmentation
    """
    h, w = rgb.shape[:2]
    edges = detect_edges(rgb, config)
    vertices = triangulation_vertices(edges, config)
    triangles = triangulate(vertices, (w, h))
    triangle_of_pixel = rasterize(vertices, triangles, (w, h))
    n_tri = len(triangles)

    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV_FULL).reshape(-1, 3)  # the colour planes' values, made per pixel
    flat = triangle_of_pixel.ravel()
    # With no triangle at all (collinear vertices) rasterize gives every pixel index 0: one stand-in triangle.
    pixel_count, pixel_colour_sum = _triangle_sums(flat, hsv, _UNIT, _HUE_COS, _HUE_SIN, max(n_tri, 1))
    area, colour_sum = pixel_count.astype(np.float64), pixel_colour_sum.copy()
    # Slivers that own no pixel take the colour under their centroid.
    empty = area == 0
    if empty.any():
        centroid = np.clip(np.round(vertices[triangles[empty]].mean(axis=1)).astype(int), 0, [w - 1, h - 1])
        hue, sat, val = hsv[centroid[:, 1] * w + centroid[:, 0]].T
        colour_sum[empty] = np.stack([_UNIT[sat] * _HUE_COS[hue], _UNIT[sat] * _HUE_SIN[hue], _UNIT[val]], axis=1)
        area[empty] = 1.0

    # Triangle adjacency: sides shared by two triangles, with length and Canny support.
    sides = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    owner = np.tile(np.arange(n_tri), 3)
    sides.sort(axis=1)
    keys = sides[:, 0].astype(np.int64) * len(vertices) + sides[:, 1]
    order = np.argsort(keys, kind="stable")
    keys, owner, sides = keys[order], owner[order], sides[order]
    shared = np.flatnonzero(keys[1:] == keys[:-1])
    tri_a, tri_b = owner[shared], owner[shared + 1]
    p, q = vertices[sides[shared, 0]], vertices[sides[shared, 1]]
    length = np.linalg.norm(q - p, axis=1)
    on_edge = np.zeros(len(shared))
    grown_edges = cv2.dilate(edges.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    for t in (0.25, 0.5, 0.75):
        sample = np.round(p + t * (q - p)).astype(int)
        on_edge += grown_edges[sample[:, 1], sample[:, 0]]
    on_edge /= 3.0
    perimeter = np.bincount(owner, weights=np.linalg.norm(vertices[sides[:, 1]] - vertices[sides[:, 0]], axis=1),
                            minlength=n_tri)

    if config.merge == "heap":
        region_of_triangle = _merge(area, colour_sum, perimeter, tri_a, tri_b, length, length * on_edge, config)
    elif config.merge == "rounds":
        region_of_triangle = _merge_rounds(area, colour_sum, perimeter, tri_a, tri_b, length, length * on_edge, config)
    else:
        raise ValueError(f"segmentation.merge must be 'heap' or 'rounds', got {config.merge!r}")
    _, region_of_triangle = np.unique(region_of_triangle, return_inverse=True)
    region_of_triangle = region_of_triangle.astype(np.int32)
    labels = region_of_triangle[flat].reshape(h, w)  # int32, like region_of_triangle
    n_regions = int(region_of_triangle.max()) + 1 if n_tri else 1
    # Region statistics from the triangles' pixel sums (slivers' stand-in colours left out).
    region_px = np.bincount(region_of_triangle, pixel_count, minlength=n_regions).astype(np.int64)
    mean = np.stack([np.bincount(region_of_triangle, pixel_colour_sum[:, k], minlength=n_regions)
                     for k in range(3)], axis=1)
    mean /= np.maximum(region_px, 1)[:, None]
    return Segmentation(labels, edges, vertices, triangles, region_of_triangle, mean, region_px)


def _merge(area, colour_sum, perimeter, tri_a, tri_b, length, edge_length, config: SegmentationConfig) -> np.ndarray:
    """Agglomerative merging with a heap (lazy deletion); returns a region root per triangle."""
    n = len(area)
    parent = list(range(n))
    size = area.tolist()
    csum = colour_sum.tolist()
    perim = perimeter.tolist()
    version = [0] * n
    adjacency: list[dict[int, list[float]]] = [dict() for _ in range(n)]
    for a, b, l_ab, e_ab in zip(tri_a.tolist(), tri_b.tolist(), length.tolist(), edge_length.tolist()):
        if a == b:
            continue
        entry = adjacency[a].get(b)
        if entry is None:
            adjacency[a][b] = adjacency[b][a] = [l_ab, e_ab]
        else:
            entry[0] += l_ab
            entry[1] += e_ab
    weight = config.edge_weight

    def cost(a: int, b: int, shared: list[float]) -> float:
        sa, sb = size[a], size[b]
        ca, cb = csum[a], csum[b]
        d = ((ca[0] / sa - cb[0] / sb) ** 2 + (ca[1] / sa - cb[1] / sb) ** 2 + (ca[2] / sa - cb[2] / sb) ** 2) ** 0.5
        ratio = shared[0] / max(min(perim[a], perim[b]), 1e-9)
        return (d + weight * shared[1] / max(shared[0], 1e-9)) / max(ratio, 1e-6) ** 0.5

    heap = [(cost(a, b, s), a, b, 0, 0) for a in range(n) for b, s in adjacency[a].items() if a < b]
    heapq.heapify(heap)

    def union(a: int, b: int) -> None:
        # Merge the smaller adjacency into the larger; the survivor keeps its index.
        if len(adjacency[a]) < len(adjacency[b]):
            a, b = b, a
        parent[b] = a
        shared = adjacency[a].pop(b)
        adjacency[b].pop(a)
        size[a] += size[b]
        csum[a] = [csum[a][k] + csum[b][k] for k in range(3)]
        perim[a] = perim[a] + perim[b] - 2 * shared[0]
        for c, s in adjacency[b].items():
            del adjacency[c][b]
            entry = adjacency[a].get(c)
            if entry is None:
                adjacency[a][c] = adjacency[c][a] = s
            else:
                entry[0] += s[0]
                entry[1] += s[1]
        adjacency[b] = {}
        version[a] += 1
        version[b] += 1
        for c, s in adjacency[a].items():
            heapq.heappush(heap, (cost(a, c, s), a, c, version[a], version[c]))

    while heap:
        value, a, b, va, vb = heapq.heappop(heap)
        if parent[a] != a or parent[b] != b or version[a] != va or version[b] != vb:
            continue
        if value > config.merge_threshold:
            break
        union(a, b)

    # Small leftovers join their cheapest neighbour.
    roots = [r for r in range(n) if parent[r] == r]
    for r in sorted(roots, key=lambda r: size[r]):
        if parent[r] != r or size[r] >= config.min_region_px or not adjacency[r]:
            continue
        best = min(adjacency[r].items(), key=lambda item: cost(r, item[0], item[1]))[0]
        union(best, r)

    def find(x: int) -> int:
        root = x
        while parent[root] != root:
            root = parent[root]
        while parent[x] != root:
            parent[x], x = root, parent[x]
        return root

    return np.array([find(t) for t in range(n)], np.int64)


@numba.njit(cache=True, nogil=True)
def _edge_costs(size, csum, perim, a, b, length, edge_length, weight):  # pragma: no cover - compiled
    """The normalized boundary cost of every region pair (a[k], b[k]); see the module's docstring."""
    mean = np.empty((3, len(size)))
    for r in range(len(size)):
        for k in range(3):
            mean[k, r] = csum[r, k] / size[r]
    cost = np.empty(len(a))
    for e in range(len(a)):
        d = 0.0  # |c_a - c_b|, summed in np.linalg.norm's order
        for k in range(3):
            diff = mean[k, a[e]] - mean[k, b[e]]
            d += diff * diff
        d = np.sqrt(d)
        ratio = length[e] / max(min(perim[a[e]], perim[b[e]]), 1e-9)
        cost[e] = (d + weight * edge_length[e] / max(length[e], 1e-9)) / np.sqrt(max(ratio, 1e-6))
    return cost


@numba.njit(cache=True, nogil=True)
def _merged_statistics(component, count, size, csum, perim, component_a, component_b, length):  # pragma: no cover
    """Size, colour sum and perimeter of each merged region (inner boundaries no longer count), summed
    in input order as ``np.bincount`` adds."""
    new_size, new_csum = np.zeros(count), np.zeros((count, 3))
    outer, inner = np.zeros(count), np.zeros(count)
    for r in range(len(component)):
        c = component[r]
        new_size[c] += size[r]
        for k in range(3):
            new_csum[c, k] += csum[r, k]
        outer[c] += perim[r]
    for e in range(len(component_a)):
        if component_a[e] == component_b[e]:
            inner[component_a[e]] += length[e]
    return new_size, new_csum, outer - 2.0 * inner


def _merge_rounds(area, colour_sum, perimeter, tri_a, tri_b, length, edge_length, config: SegmentationConfig,
                  max_rounds: int = 100) -> np.ndarray:
    """Agglomerative merging in vectorized (Boruvka) rounds; returns a region per triangle.

    Each round, every region picks its cheapest neighbour; the picked pairs whose
    cost is under the threshold are merged all at once (connected components),
    and the costs are recomputed from the merged regions' statistics.
    """
    n = len(area)
    label = np.arange(n)
    size = area.astype(np.float64).copy()
    csum = colour_sum.astype(np.float64).copy()
    perim = perimeter.astype(np.float64).copy()
    a, b, L, E = _aggregate_edges(np.minimum(tri_a, tri_b), np.maximum(tri_a, tri_b), length, edge_length, n)

    def merge(edges: np.ndarray) -> None:
        nonlocal a, b, L, E, size, csum, perim, label
        count, component = _components(len(size), a[edges], b[edges])
        component_a, component_b = component[a], component[b]
        inner = component_a == component_b
        size, csum, perim = _merged_statistics(component, count, size, csum, perim, component_a, component_b, L)
        label = component[label]
        keep = ~inner
        component_a, component_b = component_a[keep], component_b[keep]
        a, b, L, E = _aggregate_edges(np.minimum(component_a, component_b), np.maximum(component_a, component_b),
                                      L[keep], E[keep], count)

    def cheapest(cost: np.ndarray, from_mask: np.ndarray) -> np.ndarray:
        """Edge index of each masked region's cheapest edge (ties: all of them), sorted and unique."""
        return _cheapest_edges(a, b, cost, from_mask, len(size))

    for _ in range(max_rounds):
        if len(a) == 0:
            break
        cost = _edge_costs(size, csum, perim, a, b, L, E, config.edge_weight)
        picked = cheapest(cost, np.ones(len(size), bool))
        picked = picked[cost[picked] <= config.merge_threshold]  # still sorted and unique
        if len(picked) == 0:
            break
        merge(picked)
    for _ in range(max_rounds):  # small leftovers join their cheapest neighbour
        small = size < config.min_region_px
        if len(a) == 0 or not small.any():
            break
        cost = _edge_costs(size, csum, perim, a, b, L, E, config.edge_weight)
        picked = cheapest(cost, small)
        if len(picked) == 0:
            break
        merge(picked)
    return label


def _components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of the graph on ``n`` nodes with edges ``(a[k], b[k])``.

    Returns
    -------
    count : int
    component : (n,) int64
        Component of each node, numbered in the order of their smallest node
        (the numbering of ``scipy.sparse.csgraph.connected_components``).

    Union-find (compiled): every tree is rooted at its smallest node, the
    larger of two roots joined by an edge hooked under the smaller, paths
    compressed on the way.
    """
    return _components_kernel(n, np.asarray(a, np.int64), np.asarray(b, np.int64))


@numba.njit(cache=True, nogil=True)
def _components_kernel(n, a, b):  # pragma: no cover - compiled
    parent = np.arange(n)

    def find(x):
        root = x
        while parent[root] != root:
            root = parent[root]
        while parent[x] != root:  # path compression
            parent[x], x = root, parent[x]
        return root

    for k in range(len(a)):
        root_a, root_b = find(a[k]), find(b[k])
        if root_a != root_b:  # the smaller root stays the root: every tree is rooted at its smallest node
            parent[max(root_a, root_b)] = min(root_a, root_b)
    number = np.empty(n, np.int64)
    count = 0
    for x in range(n):  # roots numbered in increasing order; every other node after its (smaller) root
        root = find(x)
        if root == x:
            number[x] = count
            count += 1
        else:
            number[x] = number[root]
    return count, number


@numba.njit(cache=True, nogil=True)
def _cheapest_edges(a, b, cost, from_mask, n):  # pragma: no cover - compiled
    """Indices of the edges that are the cheapest of a masked end region (ties: all), in increasing order."""
    lowest = np.full(n, np.inf)
    for k in range(len(a)):
        lowest[a[k]] = min(lowest[a[k]], cost[k])
        lowest[b[k]] = min(lowest[b[k]], cost[k])
    picked = np.empty(len(a), np.int64)
    count = 0
    for k in range(len(a)):
        if (from_mask[a[k]] and cost[k] == lowest[a[k]]) or (from_mask[b[k]] and cost[k] == lowest[b[k]]):
            picked[count] = k
            count += 1
    return picked[:count]


def _aggregate_edges(a, b, length, edge_length, n):
    """Sum duplicate (a, b) region pairs."""
    if len(a) == 0:
        return a, b, length, edge_length
    keys = a.astype(np.int64) * n + b
    order = np.argsort(keys)
    keys = keys[order]
    first = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    unique = keys[first]
    return (unique // n).astype(np.int64), (unique % n).astype(np.int64), \
        np.add.reduceat(length[order], first), np.add.reduceat(edge_length[order], first)

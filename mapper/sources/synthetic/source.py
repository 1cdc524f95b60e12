"""A frame source that renders a synthetic building on the fly.

``synthetic:SEED`` is the procedural building of that seed; a ``.toml`` path
is a hand-written spec (``datasets/synthetic/``). Frames are rendered when
asked for, deterministically: frame i of a given source is always the same.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frame_parser.errors import InputError
from frame_parser.frame import RGBDFrame
from mapper.config import Config
from mapper.sources.base import FrameSource
from mapper.sources.intrinsics import PRIMESENSE_DEFAULT
from mapper.sources.synthetic.building import Building
from mapper.sources.synthetic.procedural import procedural_building
from mapper.sources.synthetic.render import Renderer, RenderedView
from mapper.sources.synthetic.spec import BuildingSpec, load_building_spec
from mapper.sources.synthetic.tour import random_views, tour

SYNTHETIC_PREFIX = "synthetic:"


def parse_synthetic(name: str) -> tuple[BuildingSpec, int]:
    """The spec and seed named by ``synthetic:SEED`` or a spec path."""
    if name.startswith(SYNTHETIC_PREFIX):
        text = name[len(SYNTHETIC_PREFIX):]
        try:
            seed = int(text)
        except ValueError:
            raise InputError(f"{name}: expected synthetic:SEED with an integer seed, e.g. synthetic:3") from None
        if seed < 0:
            raise InputError(f"{name}: the seed must be >= 0")
        return procedural_building(seed), seed
    spec = load_building_spec(name)
    return spec, spec.seed


class SyntheticSource(FrameSource):
    """Rendered frames of a synthetic building, with exact ground truth.

    Parameters
    ----------
    spec : BuildingSpec
    config : Config
        ``simulation`` sets frames, views and the camera path; ``sensor`` the depth model;
        ``camera`` (if set) the intrinsics, else the PrimeSense default.
    seed : int
        Seeds the camera path and the noise.
    name : str
        What the user named (for messages).
    """

    kind = "synthetic"

    def __init__(self, spec: BuildingSpec, config: Config, seed: int, name: str) -> None:
        sim = config.simulation
        if sim.frames < 1:
            raise InputError(f"simulation.frames must be >= 1, got {sim.frames}")
        if sim.views not in ("tour", "random"):
            raise InputError(f"simulation.views must be 'tour' or 'random', got {sim.views!r}")
        camera = config.camera
        intrinsics = camera.intrinsics() if camera is not None else PRIMESENSE_DEFAULT.intrinsics
        origin = "the [camera] section of the config" if camera is not None else "PrimeSense default (simulated Kinect v1)"
        self.spec = spec
        self.config = config
        self.seed = seed
        self.building = Building(spec)
        rng = np.random.default_rng([seed, 1])
        self.intrinsics = intrinsics
        self._renderer: Renderer | None = None
        if sim.views == "tour":
            poses = tour(self.building, sim.frames, sim, rng)
        else:
            def accept(pose: np.ndarray) -> bool:
                floor, clutter = self._get_renderer().coverage(pose)
                return floor >= sim.min_view_floor and clutter <= sim.max_view_clutter

            poses = random_views(self.building, sim.frames, sim, rng, accept)
        super().__init__(Path(name), intrinsics, origin, None, np.arange(sim.frames) / sim.fps, poses)
        self.notes.append(f"{sim.views} of {sim.frames} frames through {spec.name!r} "
                          f"({len(spec.rooms)} rooms, {len(spec.openings)} openings, {len(spec.clutter)} pieces of clutter)")
        self._cache: tuple[int, RenderedView] | None = None

    def _get_renderer(self) -> Renderer:
        if self._renderer is None:
            sim = self.config.simulation
            self._renderer = Renderer(self.building, self.intrinsics, self.config.sensor, sim.image_noise, sim.noise)
        return self._renderer

    @property
    def poses(self) -> np.ndarray:
        """(N, 4, 4) float64 — exact ``world_from_camera`` of every frame."""
        return self._ground_truth.copy()

    def render(self, index: int) -> RenderedView:
        """Frame ``index`` with all its ground truth (rendered once, then cached)."""
        if self._cache is not None and self._cache[0] == index:
            return self._cache[1]
        view = self._get_renderer().render(self._ground_truth[index], np.random.default_rng([self.seed, 2, index]))
        self._cache = (index, view)
        return view

    def _load(self, index: int) -> RGBDFrame:
        view = self.render(index)
        return RGBDFrame(view.rgb.copy(), view.depth_m.copy(), self.intrinsics, float(self.timestamps[index]), index)

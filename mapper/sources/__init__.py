"""Frame sources: every supported recording, behind one interface.

``open_source(path)`` detects the layout from the path:

- ``synthetic:SEED`` or a building spec ``.toml`` — rendered on the fly;
- a folder with ``rgb.txt`` + ``depth.txt`` (or ``associations.txt``) — TUM RGB-D;
- a folder with ``image/`` or ``color/`` and ``depth/`` — Redwood / Open3D (ICL-NUIM);

and :func:`open_pair` reads a single colour + depth pair.
"""

from __future__ import annotations

from pathlib import Path

from frame_parser.errors import InputError
from mapper.sources.base import FrameSource, SkippedFrame, frame_name


def open_source(path: str | Path, camera: str | Path | None = None, config=None, rgb_topic: str | None = None,
                depth_topic: str | None = None) -> FrameSource:
    """Open any supported recording.

    Parameters
    ----------
    path : str or Path
        A recording folder, an ``.mcap`` file, a building spec ``.toml``, or ``synthetic:SEED``.
    camera : path, optional
        A ``camera.json`` to use when the folder has none.
    config : mapper.config.Config, optional
        Defaults if omitted.
    rgb_topic, depth_topic : str, optional
        MCAP topics to read instead of the detected ones.

    Raises
    ------
    InputError
        The path does not exist, is no known layout, or its files do not pair.
    """
    from mapper.config import Config

    config = config if config is not None else Config()
    name = str(path)
    if camera is not None and not Path(camera).is_file():
        raise InputError(f"{camera}: camera file not found")
    from mapper.sources.synthetic.source import SYNTHETIC_PREFIX

    if name.startswith(SYNTHETIC_PREFIX) or (name.endswith(".toml") and Path(name).is_file()):
        from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic

        spec, seed = parse_synthetic(name)
        return SyntheticSource(spec, config, seed, name)
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or directory")
    if path.is_file() and path.suffix.lower() == ".mcap":
        from mapper.sources.mcap_source import McapSource

        return McapSource.open(path, camera, config, rgb_topic, depth_topic)
    from mapper.sources.redwood import RedwoodSource, is_redwood_folder
    from mapper.sources.tum import TumSource, is_tum_folder

    if is_tum_folder(path):
        return TumSource.open(path, camera, config)
    lists = [name for name in ("rgb.txt", "depth.txt") if (path / name).is_file()]
    if lists or (path / "groundtruth.txt").is_file():  # a TUM folder with a list missing, not a Redwood one
        missing = [name for name in ("rgb.txt", "depth.txt") if name not in lists]
        raise InputError(f"{path}: a TUM folder without {' and '.join(missing)} (or give associations.txt); "
                         "read as image folders it would lose its timestamps and ground truth")
    if is_redwood_folder(path):
        return RedwoodSource.open(path, camera, config)
    raise InputError(
        f"{path}: not a recording this tool reads (expected a TUM folder with rgb.txt and depth.txt, "
        "a Redwood folder with image/ or color/ and depth/, an .mcap file, a building spec .toml, or synthetic:SEED)"
    )


def open_pair(rgb: str | Path, depth: str | Path, camera: str | Path | None = None, config=None) -> FrameSource:
    """A one-frame source from a colour image and a 16-bit depth PNG."""
    from mapper.sources.pair import PairSource

    if camera is not None and not Path(camera).is_file():
        raise InputError(f"{camera}: camera file not found")
    return PairSource.open(rgb, depth, camera, config)


__all__ = ["FrameSource", "SkippedFrame", "frame_name", "open_pair", "open_source"]

"""Reading colour and depth images, with one clear error per failure.

OpenCV decodes; before it, the raw bytes are checked for the end markers of
PNG (``IEND``) and JPEG (``EOI``), because libjpeg silently returns a
half-grey image for a truncated file. What OpenCV, libpng and libjpeg print
on stderr while decoding is captured, never shown: a damaged file is one
:class:`InputError` (libjpeg's "Corrupt JPEG data" included, which otherwise
decodes to a silently wrong image), not a screenful of decoder warnings.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from frame_parser.errors import InputError

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"IEND\xaeB`\x82"


def _read_bytes(path: Path, what: str) -> bytes:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: {what} image not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a {what} image") from None
    except PermissionError:
        raise InputError(f"{path}: {what} image not readable (permission denied)") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read {what} image ({error.strerror or error})") from None
    if not data:
        raise InputError(f"{path}: {what} image is an empty (zero-byte) file")
    return data


def _check_complete(path: Path, data: bytes, what: str) -> None:
    if data.startswith(_PNG_SIGNATURE):
        if _PNG_END not in data[-64:]:
            raise InputError(f"{path}: truncated PNG ({what} image ends before its IEND chunk)")
    elif data.startswith(b"\xff\xd8"):
        if b"\xff\xd9" not in data[-64:]:
            raise InputError(f"{path}: truncated JPEG ({what} image ends before its end marker)")


_stderr_sink = None


def decode_quietly(data: bytes, flags: int) -> tuple[np.ndarray | None, str]:
    """``cv2.imdecode`` with whatever the decoders write to file descriptor 2 captured.

    Returns
    -------
    image : ndarray or None
        As ``cv2.imdecode``.
    said : str
        The decoders' messages ('' when they kept quiet).
    """
    global _stderr_sink
    buffer = np.frombuffer(data, np.uint8)
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable stderr: nothing to protect
        return cv2.imdecode(buffer, flags), ""
    try:
        if _stderr_sink is None:
            _stderr_sink = tempfile.TemporaryFile()
        _stderr_sink.seek(0)
        _stderr_sink.truncate()
        os.dup2(_stderr_sink.fileno(), 2)
        try:
            image = cv2.imdecode(buffer, flags)
        finally:
            os.dup2(saved, 2)
        _stderr_sink.seek(0)
        said = _stderr_sink.read(4096).decode("utf-8", "replace")
    finally:
        os.close(saved)
    return image, said


def _first_complaint(said: str) -> str:
    """The decoder's first message, without OpenCV's '[ERROR:0@0.1] global file.cpp:296 func' prefix."""
    lines = [line.strip() for line in said.splitlines() if line.strip()]
    errors = [line for line in lines if "ERROR" in line] or lines
    if not errors:
        return ""
    line = errors[0]
    if line.startswith("[") and "]" in line:
        words = line.split("]", 1)[1].split()
        line = " ".join(words[3:]) if len(words) > 3 and words[0] == "global" else " ".join(words)
    return line[:120]


def _decode(path: Path, data: bytes, flags: int, what: str) -> np.ndarray:
    _check_complete(path, data, what)
    image, said = decode_quietly(data, flags)
    complaint = _first_complaint(said)
    if image is None:
        detail = f": {complaint}" if complaint else ""
        raise InputError(f"{path}: not a readable image (corrupt or unsupported {what} file{detail})")
    if "Corrupt JPEG data" in said:
        raise InputError(f"{path}: corrupt JPEG ({what} image decodes with damage: {complaint})")
    return image


def read_color(path: str | Path) -> np.ndarray:
    """Read a colour image.

    Returns
    -------
    rgb : (H, W, 3) uint8
        RGB channel order (grey images are expanded to three channels).
    """
    path = Path(path)
    image = _decode(path, _read_bytes(path, "colour"), cv2.IMREAD_COLOR, "colour")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_depth(path: str | Path, depth_scale: float) -> np.ndarray:
    """Read a 16-bit depth PNG and convert it to metres.

    Parameters
    ----------
    path : path
        Single-channel uint16 PNG; 0 = no measurement.
    depth_scale : float
        Stored value per metre (TUM 5000, Redwood / ICL 1000).

    Returns
    -------
    depth_m : (H, W) float32
        Depth in metres, 0 = missing.
    """
    path = Path(path)
    image = _decode(path, _read_bytes(path, "depth"), cv2.IMREAD_UNCHANGED, "depth")
    if image.ndim != 2:
        raise InputError(f"{path}: depth must be single-channel, got {image.shape[2]} channels")
    if image.dtype != np.uint16:
        raise InputError(f"{path}: depth is not 16-bit (got {image.dtype}); expected a uint16 PNG")
    return (image.astype(np.float32) / np.float32(depth_scale)).astype(np.float32)


def write_depth(path: str | Path, depth_m: np.ndarray, depth_scale: float) -> None:
    """Write metres as a uint16 PNG (value = round(depth * scale), 0 = missing)."""
    stored = np.round(np.asarray(depth_m, np.float64) * depth_scale)
    stored[~np.isfinite(stored)] = 0
    if not cv2.imwrite(str(path), np.clip(stored, 0, 65535).astype(np.uint16)):
        raise InputError(f"{path}: could not write depth image")


def write_color(path: str | Path, rgb: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 RGB image (PNG or JPEG by extension)."""
    if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
        raise InputError(f"{path}: could not write colour image")

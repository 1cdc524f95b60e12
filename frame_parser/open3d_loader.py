"""Import open3d on a machine without system libraries.

The ``open3d-cpu`` Linux wheel links ``libusb-1.0.so.0`` (for RealSense
support) but does not ship it, so ``import open3d`` fails on a bare machine.
The ``libusb-package`` wheel carries that library; loading it globally first
satisfies the dynamic linker, since it matches already-loaded libraries by
soname. Everything in the project imports open3d through :func:`import_open3d`.
"""

from __future__ import annotations

import ctypes
import functools
import importlib
import os
import types


@functools.lru_cache(maxsize=1)
def import_open3d() -> types.ModuleType:
    """Return the ``open3d`` module, preloading libusb when the system lacks it."""
    try:
        return importlib.import_module("open3d")
    except ImportError as first_error:
        if "libusb" not in str(first_error):
            raise
        try:
            import libusb_package  # type: ignore[import-not-found]
        except ImportError:
            raise first_error from None
        package_dir = os.path.dirname(libusb_package.__file__)
        for name in sorted(os.listdir(package_dir)):
            if name.startswith("libusb-1.0") and ".so" in name:
                ctypes.CDLL(os.path.join(package_dir, name), mode=ctypes.RTLD_GLOBAL)
                break
        else:
            raise first_error from None
        return importlib.import_module("open3d")

"""The project's exceptions.

One root, :class:`FloorplanError`; the CLI turns any of them into one line on
stderr and exit code 2. Anything else is a bug and keeps its traceback.
A degenerate scene (no floor, no walls) is a value, never one of these.
"""

from __future__ import annotations


class FloorplanError(Exception):
    """Root of every error this project raises on purpose."""


class InputError(FloorplanError, ValueError):
    """Bad user input: a missing or unreadable file, an inconsistent array.

    The message names the file (or argument) and the problem, in one line.
    """


class ConfigError(InputError):
    """A configuration file or value that cannot be used (unknown key, wrong type)."""

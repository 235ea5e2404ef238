"""The exceptions jetflex raises. ``str(e)`` is the one-line message the CLI prints after
``error:``; the attributes carry what a program needs to act on it."""

from __future__ import annotations

import re
from typing import Optional


class JetflexError(Exception):
    """Base class of jetflex's errors."""


class SceneError(JetflexError, ValueError):
    """A scene that cannot be read, is not valid TOML, or has an impossible field value.

    Attributes:
        file: the scene file's path.
        line, column: 1-based position in the file (``None`` when the value came from
            ``Scene.set`` or the file could not be read).
        field: the dotted field path, e.g. ``actuator[0].stiffness`` (``None`` for a syntax
            error).
    """

    file: Optional[str] = None
    line: Optional[int] = None
    column: Optional[int] = None
    field: Optional[str] = None


class ArgumentError(JetflexError, ValueError):
    """An argument of a jetflex function has an impossible value (``argument`` names it)."""

    argument: Optional[str] = None


class RenderError(JetflexError, RuntimeError):
    """Rendering failed: no graphics adapter (install ``mesa-vulkan-drivers`` for software
    Vulkan, or run with ``render=False``), a bad image size or camera, a GPU error."""


class SimulationError(JetflexError, RuntimeError):
    """The simulation blew up (a non-finite or runaway state).

    Attributes:
        file: the scene file.
        time: simulated time of the blow-up (s).
        what: what was found, e.g. ``actuator `a`: chord angle 171.2°``.
        actuator: the actuator's name, or ``None`` when a body or object ran away.
    """

    file: Optional[str] = None
    time: Optional[float] = None
    what: Optional[str] = None

    @property
    def actuator(self) -> Optional[str]:
        m = re.match(r"actuator `(.*)`:", self.what or "")
        return m.group(1) if m else None


class OutputError(JetflexError, OSError):
    """An output could not be written, or the path holds something jetflex did not write (it
    is left untouched). ``file`` names the path."""

    file: Optional[str] = None


class ImageError(JetflexError, ValueError):
    """An image cannot be read or compared (unreadable, not an image, another size)."""

    file: Optional[str] = None

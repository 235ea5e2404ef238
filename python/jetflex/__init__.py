"""jetflex: pneumatic self-excited (jet-switching) soft actuators, simulated and rendered.

The same library as the ``jetflex`` command, with the CLI's rules and numbers, in Python's
idiom::

    import jetflex
    scene = jetflex.Scene.load("scenes/model_d.toml").set("actuator[0].flow_lpm", 40)
    result = jetflex.run(scene)
    t, theta = result.trace["t_s"], result.trace["d_theta_deg"]
    result.summary["actuators"][0]["frequency_hz"]

Units are the CLI's: the trace in seconds, degrees and millimetres (its column names say which),
``summary`` as ``summary.json`` (SI, with the paper's units where a key says so, e.g.
``flow_lpm``), images as RGBA ``uint8`` arrays of shape (height, width, 4).

Every long call releases the GIL, and Ctrl-C stops it within a second (signals are polled every
50 ms) with ``KeyboardInterrupt``. Errors are the exceptions below, with the CLI's one-line message.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _jetflex
from ._errors import (
    ArgumentError,
    ImageError,
    JetflexError,
    OutputError,
    RenderError,
    SceneError,
    SimulationError,
)

__all__ = [
    "Scene",
    "Result",
    "Comparison",
    "run",
    "snapshot",
    "sweep",
    "compare",
    "JetflexError",
    "SceneError",
    "ArgumentError",
    "RenderError",
    "SimulationError",
    "OutputError",
    "ImageError",
    "DEFAULT_TOLERANCE",
    "DEFAULT_MAX_PIXELS",
]

__version__: str = _jetflex.VERSION

#: ``compare``'s default per-pixel tolerance (levels of 255), as ``jetflex compare``.
DEFAULT_TOLERANCE: int = _jetflex.DEFAULT_TOLERANCE
#: ``compare``'s default budget of pixels beyond the tolerance, as ``jetflex compare``.
DEFAULT_MAX_PIXELS: int = _jetflex.DEFAULT_MAX_PIXELS

PathLike = Union[str, "os.PathLike[str]"]
TomlValue = Union[bool, int, float, str, Sequence[Any], Mapping[str, Any]]


def _toml_value(value: TomlValue) -> str:
    """A Python value as the TOML text ``--set`` takes."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if v != v or v in (float("inf"), float("-inf")):
            raise ArgumentError(f"argument value: must be a finite number (got {v})")
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ArgumentError(
        f"argument value: {type(value).__name__} is not a TOML value (give a number, bool, str, list or dict)"
    )


class Scene:
    """A validated scene: a scene file, and the fields set on it since.

    Create one with :meth:`Scene.load` or :meth:`Scene.from_toml`; change it with :meth:`set`,
    which checks the value exactly as ``jetflex run --set FIELD=VALUE`` does.
    """

    def __init__(self, native: "_jetflex.NativeScene") -> None:
        self._native = native

    @classmethod
    def load(cls, path: PathLike) -> "Scene":
        """Reads and validates the scene file at ``path``.

        Raises :class:`SceneError` (with ``file``, ``line``, ``column`` and ``field``) when the
        file is missing, is not TOML, or has an impossible value.
        """
        return cls(_jetflex.NativeScene.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, path: PathLike = "scene.toml") -> "Scene":
        """Validates a scene given as TOML text. ``path`` names it in errors and sets its name
        (the file stem) and the output directory's name."""
        return cls(_jetflex.NativeScene.from_toml(text, os.fspath(path)))

    def set(self, field: str, value: TomlValue) -> "Scene":
        """Sets ``field`` to ``value``, as ``--set FIELD=VALUE`` does, and returns the scene.

        ``field`` is a path of the scene format: ``ground.friction``, ``sim.dt``,
        ``actuator[0].flow_lpm``, ``actuator[fl].stiffness``, ``supply[*].flow_lpm``,
        ``body[chassis].mass_g``. ``value`` is a number, bool, str, list or dict, in the field's
        own units (the scene format's: mm, L/min, degrees where the name says so, else SI).
        A bad path or value raises :class:`SceneError` and leaves the scene as it was.
        """
        self._native = self._native.with_set(field, _toml_value(value))
        return self

    def copy(self) -> "Scene":
        """An independent copy (``set`` on one does not change the other)."""
        return Scene(self._native)

    def to_toml(self) -> str:
        """The scene's TOML text, with every ``set`` written in (comments and layout kept)."""
        return self._native.to_toml()

    @property
    def name(self) -> str:
        """The scene's name (its file stem): names the GIF and the default output folder."""
        return self._native.name

    @property
    def path(self) -> str:
        """The scene file's path (as given)."""
        return self._native.path

    @property
    def sets(self) -> List[str]:
        """The fields set so far, as ``FIELD=VALUE``."""
        return list(self._native.sets)

    @property
    def duration(self) -> float:
        """Simulated time of a run (s)."""
        return self._native.duration

    def __repr__(self) -> str:
        sets = "".join(f" --set {s}" for s in self.sets)
        return f"<jetflex.Scene {self.name!r} from {self.path!r}{sets}>"


class Result:
    """A finished run, in memory: what ``jetflex run`` writes, as Python values.

    Attributes:
        summary: ``summary.json`` as a dict (scene, engine, ``dt_s``, ``duration_s``, per
            actuator ``frequency_hz``, ``amplitude_deg``, ``sustained``, ``psi_deg``,
            ``thrust_n``…; a rig's ``rig`` section).
        trace: ``trace.csv``'s columns as float64 arrays, keyed by its header: ``t_s``, then per
            actuator ``<name>_theta_deg`` (chord angle, degrees), ``<name>_s`` (jet side ±1),
            ``<name>_tip_{x,y,z}_mm`` and in a rig ``<name>_contact`` (0/1), then per body or
            object ``<name>_{x,y,z}_mm`` and ``<name>_yaw_deg``. The CSV prints these values
            rounded to single precision; the arrays hold them at double precision.
        frames: the rendered frames, a uint8 array of shape (n, height, width, 4) (RGBA), or
            ``None`` when the run was not rendered.
        report: the table ``jetflex run`` prints.
    """

    def __init__(self, native: "_jetflex.NativeResult", rendered: bool) -> None:
        self._native = native
        self.summary: Dict[str, Any] = json.loads(native.summary_json())
        self.trace: Dict[str, np.ndarray] = {
            name: np.frombuffer(data, dtype="<f8") for name, data in native.trace_columns()
        }
        self.frames: Optional[np.ndarray] = None
        if rendered:
            n, h, w, data = native.frames()
            self.frames = np.frombuffer(data, dtype=np.uint8).reshape((n, h, w, 4))
        self.report: str = native.report()
        self._gif: Optional[bytes] = None

    def gif(self) -> bytes:
        """The animated GIF, the same bytes ``jetflex run`` writes as ``<scene>.gif``.

        Raises :class:`ArgumentError` when the run was not rendered (``run(scene,
        render=True)``).
        """
        if self._gif is None:
            data = self._native.gif()
            if data is None:
                raise ArgumentError(
                    "argument render: the run was not rendered: run it with jetflex.run(scene, render=True)"
                )
            self._gif = data
        return self._gif

    def trace_csv(self) -> str:
        """``trace.csv``'s text, byte for byte."""
        return self._native.trace_csv()

    def save(self, directory: PathLike) -> Path:
        """Writes the run's files into ``directory`` as ``jetflex run --out`` does:
        ``summary.json``, ``trace.csv``, a rig's plots and, when rendered, ``frames/`` and
        ``<scene>.gif`` as the scene asks. All or nothing; ``directory`` is replaced only if
        jetflex wrote it (or it is empty or absent), else :class:`OutputError` and nothing is
        touched. Returns the directory.
        """
        return Path(self._native.save(os.fspath(directory)))

    def __repr__(self) -> str:
        return f"<jetflex.Result of {self.summary['scene']!r}>\n{self.report}"

    def _repr_html_(self) -> str:
        table = f"<pre>{html.escape(self.report)}</pre>"
        if self.frames is None or len(self.frames) == 0:
            return table
        b64 = base64.b64encode(self.gif()).decode("ascii")
        return f'<img src="data:image/gif;base64,{b64}" alt="{html.escape(self.summary["scene"])}"/>' + table


def run(scene: Union[Scene, PathLike], render: bool = False, duration: Optional[float] = None) -> Result:
    """Simulates ``scene`` as ``jetflex run`` does and returns the :class:`Result`.

    Args:
        scene: a :class:`Scene`, or the path of a scene file.
        render: also draw the frames at the scene's ``render.fps`` (``Result.frames``,
            ``Result.gif()``). Needs a graphics adapter (software Vulkan will do); without one,
            :class:`RenderError`.
        duration: simulated time (s) instead of the scene's ``sim.duration``, as
            ``--duration``.

    Raises:
        SceneError: a bad scene or duration.
        SimulationError: the simulation blew up (``e.actuator`` names the actuator).
        RenderError: no adapter, or rendering failed.
        KeyboardInterrupt: Ctrl-C (the run stops within a second).
    """
    s = scene if isinstance(scene, Scene) else Scene.load(scene)
    native = _jetflex.run(s._native, bool(render), None if duration is None else float(duration))
    return Result(native, rendered=native.frame_count > 0)


def snapshot(scene: Union[Scene, PathLike], at: float = 1.0) -> np.ndarray:
    """The frame ``jetflex snapshot SCENE --at AT`` writes, as a uint8 array of shape
    (height, width, 4) (RGBA), the same pixels.

    Args:
        scene: a :class:`Scene`, or the path of a scene file.
        at: simulated time of the frame (s, 0 to 3600).
    """
    s = scene if isinstance(scene, Scene) else Scene.load(scene)
    h, w, data = _jetflex.snapshot(s._native, float(at))
    return np.frombuffer(data, dtype=np.uint8).reshape((h, w, 4))


_DEFAULT_FLOW: Tuple[float, float, float] = (10.0, 80.0, 5.0)


def _cell(text: str) -> Any:
    """A ``sweep.csv`` cell as a Python value: empty → None, integers, floats, else str."""
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _flow_arg(flow: Union[float, Sequence[float], str]) -> str:
    if isinstance(flow, str):
        return flow
    if isinstance(flow, (int, float)):
        return repr(float(flow))
    parts = list(flow)
    if len(parts) != 3:
        raise ArgumentError("argument flow: give (LO, HI, STEP) in L/min, e.g. (10, 80, 5)")
    return ":".join(repr(float(p)) for p in parts)


def sweep(
    scenes: Union[Scene, PathLike, Iterable[Union[Scene, PathLike]]],
    flow: Union[None, float, Sequence[float], str] = _DEFAULT_FLOW,
    engine: str = "rod",
    vary: Optional[Sequence[str]] = None,
    segments: Optional[Sequence[int]] = None,
    spread: Optional[int] = None,
    jobs: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """The rows of ``jetflex sweep``'s ``sweep.csv``, as dicts keyed by its header, so that
    ``pandas.DataFrame(rows)`` works. Empty cells are ``None``.

    Args:
        scenes: one scene or several (:class:`Scene` or paths).
        flow: ``(LO, HI, STEP)`` in L/min (or one flow), as ``--flow LO:HI:STEP``: every
            actuator of every scene at each flow.
        engine: ``"rod"`` (the exact rod model), ``"rapier"`` (the segment chain) or
            ``"both"``.
        vary: instead of a flow sweep, fields of one scene over grids, as ``--vary``:
            e.g. ``["supply[0].flow_lpm=400:800:100", "ground.friction=0.3:0.7:0.2"]``.
            Each row is then a grid cell with its gait (regime, speed, duty factors…).
        segments: segment counts for the Rapier engine (default: the scenes' own).
        spread: with ``vary``, run each cell ``spread`` ways and add ``_lo``/``_hi`` columns,
            as ``--spread``.
        jobs: worker threads (default: one per core).
    """
    if isinstance(scenes, (Scene, str, os.PathLike)):
        scenes = [scenes]
    natives = [(s if isinstance(s, Scene) else Scene.load(s))._native for s in scenes]
    flow_text: Optional[str]
    if vary is not None:
        flow_text = None if flow is _DEFAULT_FLOW or flow is None else _flow_arg(flow)
        vary = [vary] if isinstance(vary, str) else list(vary)
    else:
        if flow is None:
            raise ArgumentError("argument flow: give flow=(LO, HI, STEP), or vary")
        flow_text = _flow_arg(flow)
    text = _jetflex.sweep(
        natives,
        flow_text,
        engine,
        None if segments is None else [int(n) for n in segments],
        jobs,
        vary,
        spread,
    )
    reader = csv.reader(io.StringIO(text))
    header = next(reader)
    return [{k: _cell(v) for k, v in zip(header, row)} for row in reader]


class Comparison:
    """``jetflex compare``'s verdict and figures.

    Attributes:
        matches: the verdict: at most ``max_pixels`` pixels beyond ``tolerance`` (and the FLIP
            bounds, if given). ``bool(comparison)`` is the same.
        summary: the CLI's one-line summary.
        changed: pixels whose difference exceeds the tolerance.
        differing: pixels that differ at all.
        max_level: the largest difference of any channel (levels, 0–255).
        clusters, largest_cluster: 8-connected clusters of changed pixels, and the largest's size.
        bbox: the changed pixels' box ``(x0, y0, x1, y1)``, or ``None``.
        tolerance, max_pixels: the bounds used.
        budget_used: ``changed / max_pixels``.
        flip_mean, flip_p99: FLIP's mean and 99th-percentile error (0–1).
    """

    matches: bool
    summary: str
    changed: int
    differing: int
    max_level: int
    clusters: int
    largest_cluster: int
    bbox: Optional[Tuple[int, int, int, int]]
    tolerance: int
    max_pixels: int
    budget_used: float
    flip_mean: float
    flip_p99: float

    def __init__(self, figures: Mapping[str, Any]) -> None:
        for k, v in figures.items():
            setattr(self, k, v)

    def __bool__(self) -> bool:
        return bool(self.matches)

    def __repr__(self) -> str:
        return f"<jetflex.Comparison {'ok' if self.matches else 'differs'}: {self.summary}>"


def _image_arg(image: Union[PathLike, np.ndarray]) -> Any:
    if isinstance(image, np.ndarray):
        a = np.ascontiguousarray(image, dtype=np.uint8)
        if a.ndim != 3 or a.shape[2] != 4:
            raise ImageError(f"<array>: the array must have shape (height, width, 4), RGBA (got {a.shape})")
        return (a.shape[0], a.shape[1], a.tobytes())
    return os.fspath(image)


def compare(
    reference: Union[PathLike, np.ndarray],
    new: Union[PathLike, np.ndarray],
    tolerance: int = DEFAULT_TOLERANCE,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    max_mean: Optional[float] = None,
    max_p99: Optional[float] = None,
) -> Comparison:
    """Compares two images as ``jetflex compare REFERENCE NEW`` does.

    Args:
        reference, new: PNG paths, or RGBA uint8 arrays of shape (height, width, 4) (e.g. from
            :func:`snapshot`).
        tolerance: per-channel difference (levels of 255) a pixel may have and still count
            as unchanged (``--tolerance``).
        max_pixels: how many pixels may change before the images differ (``--max-pixels``).
        max_mean, max_p99: optional FLIP bounds (0–1), as ``--max-mean``/``--max-p99``.

    Returns a :class:`Comparison` (true when the images match); raises :class:`ImageError` for
    an unreadable image or images of different sizes.
    """
    return Comparison(
        _jetflex.compare(_image_arg(reference), _image_arg(new), int(tolerance), int(max_pixels), max_mean, max_p99)
    )

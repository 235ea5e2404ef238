"""jetflex: pneumatic self-excited (jet-switching) soft actuators, simulated and rendered.

The same library as the ``jetflex`` command, with the CLI's rules and numbers, in Python's
idiom::

    import jetflex
    scene = jetflex.Scene.load("scenes/model_d.toml").set("actuator[0].flow_lpm", 40)
    result = jetflex.run(scene)
    t, theta = result.trace["t_s"], result.trace["d_theta_deg"]
    result.summary["actuators"][0]["frequency_hz"]
    result.envelope_status                      # "inside", "stall" or "extrapolated"
    design = jetflex.design_gait("scenes/walker60.toml", {"body[0].mass_g": (40, 100)},
                                 budget=40, out="design")
    design.best_values, design.best_gait, jetflex.run(design.best_scene)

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
    "Design",
    "run",
    "snapshot",
    "sweep",
    "compare",
    "design_gait",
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

    @property
    def envelope(self) -> List[Dict[str, Any]]:
        """Each actuator's flows against its measured envelope, before any run: the dicts a
        run's :attr:`Result.envelope` holds (``name``, ``model``, ``status`` — ``"inside"``,
        ``"stall"`` or ``"extrapolated"`` —, ``flow_lpm`` ``[lo, hi]``, ``measured_flow_lpm``,
        ``stall_band_lpm``, ``worst_flow_lpm``, ``psi_deg``, ``nearest_measured``,
        ``flow_beyond_lpm``, ``psi_beyond_deg``)."""
        env: List[Dict[str, Any]] = json.loads(self._native.envelope_json())
        return env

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

    Properties read from ``summary``: :attr:`envelope` and :attr:`envelope_status` (where
    each actuator's flows lie against the flows its Ψ was measured at), and a rig's
    :attr:`speed_mm_s` and :attr:`speed_body_lengths_s`.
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
        self._videos: Dict[str, bytes] = {}

    @property
    def envelope(self) -> List[Dict[str, Any]]:
        """Per actuator, its flows against its measured envelope (``summary["actuators"][i]
        ["envelope"]``): ``name``, ``model`` (``"A"``…``"D"`` or ``None``), ``status``
        (``"inside"``, ``"stall"`` or ``"extrapolated"``), ``flow_lpm`` (``[lo, hi]`` over the
        run, L/min), ``measured_flow_lpm`` (the measured range), ``stall_band_lpm``,
        ``worst_flow_lpm``, ``psi_deg`` (Ψ there, degrees), ``nearest_measured`` (``[flow,
        Ψ]``), ``flow_beyond_lpm`` and ``psi_beyond_deg`` (how far outside; 0 unless
        extrapolated)."""
        return [dict(a["envelope"]) for a in self.summary["actuators"]]

    @property
    def envelope_status(self) -> str:
        """The worst of the actuators' envelope statuses: ``"inside"``, ``"stall"`` or
        ``"extrapolated"`` (``summary["envelope"]``; the largest Ψ extrapolation is
        ``summary["envelope_psi_beyond_deg"]``)."""
        status: str = self.summary["envelope"]
        return status

    def _first_solid(self, key: str) -> Optional[float]:
        solids = (self.summary.get("rig") or {}).get("solids") or []
        if not solids or solids[0].get(key) is None:
            return None
        return float(solids[0][key])

    @property
    def speed_mm_s(self) -> Optional[float]:
        """A rig's first body's (or object's) mean forward speed over the gait window (mm/s,
        ``summary["rig"]["solids"][0]["mean_speed_mm_s"]``); ``None`` without a rig or a
        measured speed."""
        return self._first_solid("mean_speed_mm_s")

    @property
    def uphill_speed_mm_s(self) -> Optional[float]:
        """On ground not level with gravity (a tilted ground), the first body's net speed along
        the surface's uphill direction (mm/s, negative downhill,
        ``summary["rig"]["solids"][0]["uphill_speed_mm_s"]``); ``None`` on level ground."""
        return self._first_solid("uphill_speed_mm_s")

    @property
    def speed_body_lengths_s(self) -> Optional[float]:
        """:attr:`speed_mm_s` in body lengths per second (the solid's extent along its forward
        axis, ``body_length_mm``); ``None`` without a rig or a measured speed."""
        return self._first_solid("mean_speed_body_lengths_s")

    def gif(self) -> bytes:
        """The animated GIF, the same bytes ``jetflex run`` writes as ``<scene>.gif``.

        Raises :class:`ArgumentError` when the run was not rendered (``run(scene,
        render=True)``).
        """
        return self.video("gif")

    def video(self, format: str = "mp4") -> bytes:
        """The run's video as bytes: ``"mp4"`` (H.264, every frame at the scene's fps and
        ``render.video_bitrate_kbps``; the bytes ``jetflex run --video mp4`` writes as
        ``<scene>.mp4``) or ``"gif"`` (as :meth:`gif`). Show an MP4 in Jupyter with
        ``IPython.display.Video(r.video(), embed=True, mimetype="video/mp4")``, or save it with
        ``Path("walk.mp4").write_bytes(r.video())``.

        Raises :class:`ArgumentError` for another format, or when the run was not rendered
        (``run(scene, render=True)``).
        """
        if format not in ("mp4", "gif"):
            raise ArgumentError(f'argument format: unknown video format {format!r}: use "mp4" or "gif"')
        if format not in self._videos:
            data = self._native.mp4() if format == "mp4" else self._native.gif()
            if data is None:
                raise ArgumentError(
                    "argument render: the run was not rendered: run it with jetflex.run(scene, render=True)"
                )
            self._videos[format] = data
        return self._videos[format]

    def gltf(self, rate: Optional[float] = None) -> bytes:
        """The run as a binary glTF 2.0 file (``.glb``), the bytes ``jetflex run --export gltf``
        writes as ``<scene>.glb``: the meshes in the renderer's colours, the motion as an
        animation sampled ``rate`` times per simulated second (the frames' capture rate when
        ``None``; ``--export-rate``), the jets and the camera, in metres with Y up. Open it in
        Blender, three.js or any glTF viewer; save it with ``Path("walk.glb").write_bytes(r.gltf())``.
        The run is simulated again to sample it (the same motion: runs are deterministic), with
        or without ``render``.

        Raises :class:`ArgumentError` for a rate that is not above 0 or is above the step rate.
        """
        return self._native.gltf(rate)

    def trace_csv(self) -> str:
        """``trace.csv``'s text, byte for byte."""
        return self._native.trace_csv()

    def save(self, directory: PathLike) -> Path:
        """Writes the run's files into ``directory`` as ``jetflex run --out`` does:
        ``summary.json``, ``trace.csv``, a rig's plots and, when rendered, ``frames/`` and
        ``<scene>.gif`` or ``<scene>.mp4`` as the scene's ``render.video`` asks. All or nothing; ``directory`` is replaced only if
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
        alt = html.escape(self.summary["scene"])
        if self._native.video_format in ("mp4", "both"):
            b64 = base64.b64encode(self.video("mp4")).decode("ascii")
            video = f'<video controls autoplay loop muted playsinline title="{alt}" src="data:video/mp4;base64,{b64}"></video>'
            return video + table
        b64 = base64.b64encode(self.gif()).decode("ascii")
        return f'<img src="data:image/gif;base64,{b64}" alt="{alt}"/>' + table


def run(
    scene: Union[Scene, PathLike],
    render: bool = False,
    duration: Optional[float] = None,
    uncertainty: bool = False,
) -> Result:
    """Simulates ``scene`` as ``jetflex run`` does and returns the :class:`Result`.

    Args:
        scene: a :class:`Scene`, or the path of a scene file.
        render: also draw the frames at the scene's ``render.fps`` (``Result.frames``,
            ``Result.gif()``). Needs a graphics adapter (software Vulkan will do); without one,
            :class:`RenderError`.
        duration: simulated time (s) instead of the scene's ``sim.duration``, as
            ``--duration``.
        uncertainty: for a rig, also run the members of ``--uncertainty`` (k ±5%, c ±10%, Ψ ±
            its reading) and put each gait number's median [min, max] in
            ``Result.summary["rig"]["spread"]``.

    Raises:
        SceneError: a bad scene or duration.
        SimulationError: the simulation blew up (``e.actuator`` names the actuator).
        RenderError: no adapter, or rendering failed.
        KeyboardInterrupt: Ctrl-C (the run stops within a second).
    """
    s = scene if isinstance(scene, Scene) else Scene.load(scene)
    native = _jetflex.run(
        s._native, bool(render), None if duration is None else float(duration), bool(uncertainty)
    )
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


def _cell(text: str, column: str = "") -> Any:
    """A ``sweep.csv`` cell as a Python value: empty → None, ``true``/``false`` → bool (and in a
    ``sustained`` column ``yes``/``no`` → bool, ``unknown`` → None), integers, floats, else str."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if column == "sustained" or column.endswith("_sustained"):
        if text in ("yes", "no"):
            return text == "yes"
        if text == "unknown":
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
    return [{k: _cell(v, k) for k, v in zip(header, row)} for row in reader]


def _arg_error(argument: str, message: str) -> ArgumentError:
    """The :class:`ArgumentError` the native half raises: ``argument NAME: message``."""
    e = ArgumentError(f"argument {argument}: {message}")
    e.argument = argument
    return e


def _number(x: Any, what: str) -> str:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise _arg_error("vary", f"{what}: {x!r} is not a number")
    return repr(float(x))


def _bound_arg(field: str, bounds: Any) -> str:
    """``FIELD=LO:HI[:STEP]`` from a field and ``(lo, hi[, step])`` or ``"LO:HI[:STEP]"``."""
    if not isinstance(field, str):
        raise _arg_error("vary", f"the field {field!r} is not a str (e.g. \"body[0].mass_g\")")
    if isinstance(bounds, str):
        return f"{field}={bounds}"
    try:
        parts = list(bounds)
    except TypeError:
        parts = []
    if len(parts) not in (2, 3):
        raise _arg_error("vary", f"give {field}'s bounds as (LO, HI) or (LO, HI, STEP) (got {bounds!r})")
    return f"{field}=" + ":".join(_number(p, field) for p in parts)


def _vary_args(vary: Any) -> List[str]:
    """``design_gait``'s ``vary`` as ``FIELD=LO:HI[:STEP]`` strings."""
    if isinstance(vary, str):
        return [vary]
    if isinstance(vary, Mapping):
        return [_bound_arg(k, v) for k, v in vary.items()]
    out: List[str] = []
    for item in vary:
        if isinstance(item, str):
            out.append(item)
        elif isinstance(item, (tuple, list)) and len(item) == 2 and not isinstance(item[1], (int, float, np.number)):
            out.append(_bound_arg(item[0], item[1]))
        elif isinstance(item, (tuple, list)) and len(item) in (3, 4):
            out.append(_bound_arg(item[0], item[1:]))
        else:
            raise _arg_error("vary", f"{item!r} is not \"FIELD=LO:HI[:STEP]\" or (FIELD, (LO, HI[, STEP]))")
    return out


def _count(value: Any, name: str) -> int:
    """A whole number argument that must not be negative."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise _arg_error(name, f"must be a whole number (got {value!r})")
    if value < 0:
        raise _arg_error(name, f"must not be negative (got {value})")
    return int(value)


def _set_args(sets: Union[None, Mapping[str, TomlValue], Sequence[str]]) -> List[str]:
    if sets is None:
        return []
    if isinstance(sets, str):
        return [sets]
    if isinstance(sets, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in sets.items()]
    return [str(s) for s in sets]


class Design:
    """What :func:`design_gait` found, and where it wrote it.

    Attributes:
        dir: the output directory (``best.toml``, ``convergence.csv``/``.png``/``.svg``,
            ``report.md``, ``design.json``, ``journal.jsonl``).
        best_score: the best candidate's score (mm/s for ``speed``; infeasible: −10⁶ or less).
        best_values: its fields' values, ``{field: value}`` in ``vary``'s order.
        best_gait: its gait line (regimes, speed in mm/s and body lengths/s, heading, cost of
            transport, duty factors, each median [min, max] over its runs), or
            ``"infeasible: …"``.
        best_infeasible: why the best candidate is infeasible, or ``None`` (it was run and
            scored). Every candidate was infeasible when this is not ``None``.
        best: the best candidate as ``design.json`` holds it (``values``, ``score``,
            ``infeasible``, ``measured`` with its intervals and penalties).
        candidates: evaluations in all; ``feasible``: how many of them were run and scored.
        generations, population, restarts: the search's shape (CMA-ES restarts after an early
            stop).
        resumed: candidates read from the journal instead of run (``resume=True``).
        report: ``report.md``'s text.
        summary: ``design.json`` as a dict.
    """

    def __init__(self, figures: Mapping[str, Any]) -> None:
        self.dir: Path = Path(figures["dir"])
        fields: List[str] = list(figures["fields"])
        self.best_score: float = float(figures["best_score"])
        self.best_values: Dict[str, float] = dict(zip(fields, (float(v) for v in figures["best_values"])))
        self.best_gait: str = figures["best_gait"]
        self.best_infeasible: Optional[str] = figures["best_infeasible"]
        self.best: Dict[str, Any] = json.loads(figures["best_json"])
        self.candidates: int = int(figures["candidates"])
        self.feasible: int = int(figures["feasible"])
        self.generations: int = int(figures["generations"])
        self.population: int = int(figures["population"])
        self.restarts: int = int(figures["restarts"])
        self.resumed: int = int(figures["resumed"])
        self.report: str = (self.dir / "report.md").read_text(encoding="utf-8")
        self.summary: Dict[str, Any] = json.loads((self.dir / "design.json").read_text(encoding="utf-8"))
        self._best_scene: Optional[Scene] = None

    @property
    def best_scene(self) -> Scene:
        """``best.toml``, the scene with the best candidate's fields written in, as a
        :class:`Scene` (``jetflex.run(design.best_scene)`` runs it). :class:`SceneError` when
        the best candidate failed the scene's checks (see :attr:`best_infeasible`)."""
        if self._best_scene is None:
            self._best_scene = Scene.load(self.dir / "best.toml")
        return self._best_scene.copy()

    @property
    def convergence(self) -> List[Dict[str, Any]]:
        """``convergence.csv``'s rows, one per generation: ``generation``, ``evaluated``,
        ``best_score``, ``median_score``, ``best_so_far``, ``best_objective_so_far`` and
        ``median_objective`` (the feasible, unpenalised candidates' objective; ``None`` where
        there is none), ``infeasible`` and ``penalised`` (counts)."""
        with open(self.dir / "convergence.csv", newline="", encoding="utf-8") as f:
            return [{k: _cell(v) for k, v in row.items()} for row in csv.DictReader(f)]

    def __repr__(self) -> str:
        return (
            f"<jetflex.Design best {self.best_score:.3f} ({self.candidates} candidates, "
            f"{self.feasible} feasible) in {str(self.dir)!r}>"
        )


def design_gait(
    scene: Union[Scene, PathLike],
    vary: Union[str, Mapping[str, Any], Sequence[Any]],
    budget: int,
    out: PathLike,
    objective: str = "speed",
    seed: int = 1,
    spread: int = 4,
    duration: Optional[float] = None,
    population: Optional[int] = None,
    max_flow_lpm: Optional[float] = None,
    envelope: str = "strict",
    jobs: Optional[int] = None,
    resume: bool = False,
    sets: Union[None, Mapping[str, TomlValue], Sequence[str]] = None,
    margins: bool = False,
    terrains: Optional[Sequence[Union[Mapping[str, TomlValue], Sequence[str]]]] = None,
    uncertainty_margins: bool = False,
) -> Design:
    """Searches a rig's fields for a robot that walks, as ``jetflex design gait`` does (CMA-ES,
    seeded, each generation's candidates in parallel), and returns the :class:`Design`.

    Args:
        scene: the rig: a :class:`Scene` read from a file (its ``set`` fields apply to every
            candidate) or a scene file's path. The search reads the file, so a scene made
            with :meth:`Scene.from_toml` must be saved first.
        vary: the fields to search and their bounds, as ``--vary``: ``{"body[0].mass_g": (40,
            100)}``, ``(LO, HI, STEP)`` for values on a grid (an integer field takes step 1),
            or strings ``["body[0].mass_g=40:100", "actuator[*].segments=2:6:1"]``.
        budget: evaluations in all, rounded down to whole generations (at least one).
        out: the output directory; replaced if jetflex wrote it (else :class:`OutputError`).
        objective: ``"speed"`` (the first body's forward speed), ``"cot"`` (its cost of
            transport, minimised) or ``"speed-at-flow"`` (speed with every actuator at most
            ``max_flow_lpm``).
        seed: the search's seed: the same seed, scene and settings give the same result.
        spread: each candidate runs as the first ``spread`` members of ``run --spread``
            (nominal, dt/2, 2× substeps, turned 90°, …), 1 to 12, and is scored on them all.
        duration: simulated time of each candidate's runs (s) instead of the scene's.
        population: candidates per generation (default CMA-ES's 4 + ⌊3 ln(fields)⌋).
        max_flow_lpm: the largest flow an actuator may get (L/min): needed by
            ``"speed-at-flow"``, a limit for the other objectives.
        envelope: ``"strict"``: a candidate with an actuator outside its measured envelope is
            infeasible; ``"warn"``: it runs.
        jobs: worker threads (default: one per core).
        resume: continue the search whose journal is in ``out`` (after Ctrl-C or a kill); it
            reaches the uninterrupted search's result.
        sets: more fields set on every candidate, ``{field: value}`` or ``["FIELD=VALUE"]``.
        margins: also run each feasible candidate at flow ×0.9 and ×1.1 and ground friction
            ×0.8 and ×1.2, penalising a margin run that does not step (as ``--margins``).
        uncertainty_margins: also run each feasible candidate with Table II's uncertainty (k
            ±5%, c ±10%, Ψ ± its reading), penalising a member that does not step (as
            ``--uncertainty-margins``).
        terrains: also score each candidate on these terrains, each a set of fields set on top
            of the candidate (``[{"ground.slope_deg": 3}]``, or ``[["ground.slope_deg=3"]]``);
            a candidate's score is the worst of its score on the scene and on each terrain (as
            ``--terrain``).

    Raises:
        ArgumentError: an impossible argument (``e.argument`` names it: ``vary``, ``budget``…).
        SceneError: a bad scene, or a field of ``vary`` or ``sets`` it does not have.
        OutputError: ``out`` holds something jetflex did not write, or cannot be written.
        KeyboardInterrupt: Ctrl-C: the search stops within a second; the exception's
            ``journal`` and ``done`` say where the finished candidates are and how many, and
            ``resume=True`` goes on from them.
    """
    s = scene if isinstance(scene, Scene) else Scene.load(scene)
    figures = _jetflex.design_gait(
        s._native,
        _vary_args(vary),
        _count(budget, "budget"),
        os.fspath(out),
        str(objective).replace("_", "-"),
        _count(seed, "seed"),
        _count(spread, "spread"),
        None if duration is None else float(duration),
        None if population is None else _count(population, "population"),
        None if max_flow_lpm is None else float(max_flow_lpm),
        str(envelope),
        None if jobs is None else _count(jobs, "jobs"),
        bool(resume),
        _set_args(sets),
        bool(margins),
        [_set_args(t) for t in (terrains or [])],
        bool(uncertainty_margins),
    )
    return Design(figures)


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

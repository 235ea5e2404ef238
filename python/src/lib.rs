//! `jetflex._jetflex`: the native half of the Python package. It holds jetflex's own types and
//! hands Python plain values (str, bytes, lists, dicts); `jetflex/__init__.py` builds numpy
//! arrays from the bytes and gives the API its Python shape. Every long call runs the library on
//! a worker thread with the GIL released, while this thread polls Python's signal handlers: a
//! Ctrl-C stops the run through `jetflex::interrupt` and is raised as `KeyboardInterrupt`.
//! jetflex's errors become the package's exceptions (`jetflex._errors`), with the CLI's
//! one-line message; a panic is caught and raised, never carried across the boundary.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use jetflex::Error;
use jetflex::run::RunResult;
use jetflex::scene::{Overrides, Scene, SetField};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// How often a running call looks for a pending signal (s): well inside the half second a
/// Ctrl-C must take.
const POLL: Duration = Duration::from_millis(50);

/// Runs `job` on a worker thread with the GIL released; Python's signal handlers run every
/// [`POLL`] meanwhile, and an exception they raise (KeyboardInterrupt) stops the job and is
/// raised once the worker has stopped.
fn interruptible<T: Send>(
    py: Python<'_>,
    job: impl FnOnce() -> jetflex::Result<T> + Send,
) -> PyResult<T> {
    let (out, raised) = std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let worker = s.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
            let _ = tx.send(());
            r
        });
        let mut raised: Option<PyErr> = None;
        let mut rx = rx;
        loop {
            // The receiver travels into the GIL-free wait and back (it is Send, not Sync).
            let (back, finished) = py.detach(move || {
                let waited = rx.recv_timeout(POLL);
                (rx, !matches!(waited, Err(mpsc::RecvTimeoutError::Timeout)))
            });
            rx = back;
            if finished {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    raised = Some(e);
                    jetflex::interrupt::request(2);
                }
            }
        }
        (worker.join(), raised)
    });
    if let Some(e) = raised {
        jetflex::interrupt::clear();
        // A search says what it finished (its journal): that message, on a KeyboardInterrupt.
        if let Ok(Ok(Err(stopped @ Error::SearchInterrupted { .. }))) = &out
            && e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py)
        {
            return Err(to_py(py, stopped));
        }
        return Err(e);
    }
    match out {
        Ok(Ok(Ok(v))) => Ok(v),
        Ok(Ok(Err(e))) => Err(to_py(py, &e)),
        Ok(Err(panic)) | Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            Err(PyRuntimeError::new_err(format!(
                "jetflex failed inside (a bug, please report it): {what}"
            )))
        }
    }
}

/// jetflex's error as the package's exception: its class (from `jetflex._errors`) by kind,
/// `str(e)` the CLI's message, and the fields a program needs as attributes.
fn to_py(py: Python<'_>, e: &Error) -> PyErr {
    match build_error(py, e) {
        Ok(err) => err,
        Err(err) => err,
    }
}

fn build_error(py: Python<'_>, e: &Error) -> PyResult<PyErr> {
    let errors = py.import("jetflex._errors")?;
    let message = e.to_string();
    let attrs = PyDict::new(py);
    let class = match e {
        Error::SceneSyntax { path, location, .. } => {
            attrs.set_item("file", path.display().to_string())?;
            attrs.set_item("line", location.map(|l| l.line))?;
            attrs.set_item("column", location.map(|l| l.column))?;
            attrs.set_item("field", py.None())?;
            "SceneError"
        }
        Error::SceneField {
            path,
            field,
            location,
            ..
        } => {
            attrs.set_item("file", path.display().to_string())?;
            attrs.set_item("line", location.map(|l| l.line))?;
            attrs.set_item("column", location.map(|l| l.column))?;
            attrs.set_item("field", field)?;
            "SceneError"
        }
        Error::Io { path, action, .. } if *action == jetflex::error::READ_SCENE => {
            attrs.set_item("file", path.display().to_string())?;
            attrs.set_item("line", py.None())?;
            attrs.set_item("column", py.None())?;
            attrs.set_item("field", py.None())?;
            "SceneError"
        }
        Error::Diverged { scene, time, what } => {
            attrs.set_item("file", scene.display().to_string())?;
            attrs.set_item("time", time)?;
            attrs.set_item("what", what)?;
            "SimulationError"
        }
        Error::Render(_) => "RenderError",
        Error::BadArgument { arg, .. } => {
            attrs.set_item("argument", arg)?;
            "ArgumentError"
        }
        Error::BadImage { path, .. } => {
            attrs.set_item("file", path.display().to_string())?;
            "ImageError"
        }
        Error::NotOurs { path, .. } => {
            attrs.set_item("file", path.display().to_string())?;
            "OutputError"
        }
        Error::Io { path, .. } | Error::Encode { path, .. } | Error::Shards { path, .. } => {
            attrs.set_item("file", path.display().to_string())?;
            "OutputError"
        }
        Error::Interrupted { .. } => {
            return Ok(pyo3::exceptions::PyKeyboardInterrupt::new_err(message));
        }
        Error::SearchInterrupted {
            signal,
            journal,
            done,
        } => {
            let exc = py
                .get_type::<pyo3::exceptions::PyKeyboardInterrupt>()
                .call1((format!(
                    "interrupted by {}: the {done} candidate(s) finished are in {}; continue with the same call and resume=True",
                    jetflex::interrupt::signal_name(*signal),
                    journal.display()
                ),))?;
            exc.setattr("journal", journal.display().to_string())?;
            exc.setattr("done", *done)?;
            return Ok(PyErr::from_value(exc));
        }
        _ => "JetflexError",
    };
    let exc = errors.getattr(class)?.call1((message,))?;
    for (k, v) in attrs.iter() {
        exc.setattr(k.extract::<String>()?, v)?;
    }
    Ok(PyErr::from_value(exc))
}

/// A validated scene, with the text it came from and the `--set` overrides written onto it.
#[pyclass(frozen, module = "jetflex._jetflex")]
struct NativeScene {
    path: PathBuf,
    source: String,
    sets: Vec<SetField>,
    scene: Scene,
}

impl NativeScene {
    fn build(py: Python<'_>, path: PathBuf, source: String, sets: Vec<SetField>) -> PyResult<Self> {
        let scene = Scene::parse_with_sets(&path, &source, &Overrides::default(), &sets)
            .map_err(|e| to_py(py, &e))?;
        Ok(Self {
            path,
            source,
            sets,
            scene,
        })
    }
}

#[pymethods]
impl NativeScene {
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let source = std::fs::read_to_string(&path).map_err(|source| {
            to_py(
                py,
                &Error::Io {
                    path: path.clone(),
                    action: jetflex::error::READ_SCENE,
                    source,
                },
            )
        })?;
        Self::build(py, path, source, Vec::new())
    }

    #[staticmethod]
    fn from_toml(py: Python<'_>, text: String, path: PathBuf) -> PyResult<Self> {
        Self::build(py, path, text, Vec::new())
    }

    /// This scene with `field` set to `value` (TOML text), checked as `--set` checks it.
    fn with_set(&self, py: Python<'_>, field: String, value: String) -> PyResult<Self> {
        let mut sets = self.sets.clone();
        sets.push(SetField { path: field, value });
        Self::build(py, self.path.clone(), self.source.clone(), sets)
    }

    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        if self.sets.is_empty() {
            return Ok(self.source.clone());
        }
        jetflex::scene::apply_sets(&self.path, &self.source, &self.sets)
            .map(|(text, _)| text)
            .map_err(|e| to_py(py, &e))
    }

    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }

    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    #[getter]
    fn sets(&self) -> Vec<String> {
        self.sets
            .iter()
            .map(|s| format!("{}={}", s.path, s.value))
            .collect()
    }

    #[getter]
    fn duration(&self) -> f64 {
        self.scene.sim.duration
    }

    #[getter]
    fn is_rig(&self) -> bool {
        self.scene.is_rig()
    }

    /// Each actuator against its measured envelope (`summary.json`'s per-actuator `envelope`),
    /// as JSON text: `[{name, model, status, flow_lpm, …}]`.
    fn envelope_json(&self) -> String {
        serde_json::to_string(&jetflex::scene::envelope::envelope(&self.scene))
            .expect("an envelope serialises")
    }
}

/// A finished run, in memory.
#[pyclass(frozen, module = "jetflex._jetflex")]
struct NativeResult {
    scene: Scene,
    result: RunResult,
    images: Vec<image::RgbaImage>,
}

#[pymethods]
impl NativeResult {
    /// `summary.json`'s text.
    fn summary_json(&self) -> String {
        jetflex::run::summary_json(&self.scene, &self.result)
    }

    /// `trace.csv`'s columns: `[(name, float64 bytes, little-endian)]`.
    fn trace_columns<'py>(&self, py: Python<'py>) -> Vec<(String, Bound<'py, PyBytes>)> {
        self.result
            .trace
            .columns()
            .into_iter()
            .map(|(name, v)| {
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                (name, PyBytes::new(py, &bytes))
            })
            .collect()
    }

    /// The table `jetflex run` prints (actuators, and a rig's gait lines).
    fn report(&self) -> String {
        jetflex::cli::run_report(&self.scene, &self.result)
    }

    /// `trace.csv`'s text.
    fn trace_csv(&self, py: Python<'_>) -> String {
        py.detach(|| self.result.trace.to_csv())
    }

    /// How many frames were drawn (0 when not rendered).
    #[getter]
    fn frame_count(&self) -> usize {
        self.images.len()
    }

    /// The frames: `(n, height, width, RGBA bytes)`.
    fn frames<'py>(&self, py: Python<'py>) -> (usize, u32, u32, Bound<'py, PyBytes>) {
        let (w, h) = self.images.first().map_or((0, 0), |i| i.dimensions());
        let mut bytes = Vec::with_capacity(self.images.len() * (w * h * 4) as usize);
        for i in &self.images {
            bytes.extend_from_slice(i.as_raw());
        }
        (self.images.len(), h, w, PyBytes::new(py, &bytes))
    }

    /// The GIF `run` writes, as bytes (`None` when nothing was rendered).
    fn gif<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyBytes>>> {
        if self.images.is_empty() {
            return Ok(None);
        }
        let bytes = interruptible(py, || jetflex::run::gif_bytes(&self.scene, &self.images))?;
        Ok(Some(PyBytes::new(py, &bytes)))
    }

    /// The MP4 `run --video mp4` writes, as bytes (`None` when nothing was rendered).
    fn mp4<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyBytes>>> {
        if self.images.is_empty() {
            return Ok(None);
        }
        let bytes = interruptible(py, || jetflex::run::mp4_bytes(&self.scene, &self.images))?;
        Ok(Some(PyBytes::new(py, &bytes)))
    }

    /// The `.glb` `run --export gltf [--export-rate RATE]` writes, as bytes: the run simulated
    /// again (the same motion), sampled at `rate` per simulated second (the frames' capture
    /// rate when `None`).
    #[pyo3(signature = (rate=None))]
    fn gltf<'py>(&self, py: Python<'py>, rate: Option<f64>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = interruptible(py, || {
            let export = jetflex::run::GltfExport::new(&self.scene, rate, "rate")?;
            jetflex::run::gltf_bytes(&self.scene, &export)
        })?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// The scene's `render.video`: "gif", "mp4", "both" or "none".
    #[getter]
    fn video_format(&self) -> &'static str {
        use jetflex::scene::VideoFormat;
        match self.scene.render.video {
            VideoFormat::Gif => "gif",
            VideoFormat::Mp4 => "mp4",
            VideoFormat::Both => "both",
            VideoFormat::None => "none",
        }
    }

    /// Writes the run's files into `out` as `jetflex run` does; returns the directory.
    fn save(&self, py: Python<'_>, out: PathBuf) -> PyResult<String> {
        let command = format!("jetflex.run (Python) {}", self.scene.path.display());
        let dir = interruptible(py, || {
            jetflex::run::save(&self.scene, &self.result, &self.images, &out, &command)
        })?;
        Ok(dir.display().to_string())
    }
}

/// Runs `scene` (for `duration` s if given); renders its frames when `render`; with
/// `uncertainty`, also runs the members of `run --uncertainty` and folds their intervals into
/// the rig report.
#[pyfunction]
#[pyo3(signature = (scene, render, duration=None, uncertainty=false))]
fn run(
    py: Python<'_>,
    scene: &NativeScene,
    render: bool,
    duration: Option<f64>,
    uncertainty: bool,
) -> PyResult<NativeResult> {
    let scene = match duration {
        None => scene.scene.clone(),
        Some(d) => scene
            .scene
            .with_overrides(&Overrides {
                duration: Some(d),
                ..Default::default()
            })
            .map_err(|e| to_py(py, &e))?,
    };
    let (mut result, images) = interruptible(py, || jetflex::run::simulate_images(&scene, render))?;
    if uncertainty {
        let members = interruptible(py, || jetflex::spread::run_uncertainty(&scene))?;
        if let Some(rig) = result.rig.as_mut() {
            rig.spread = Some(members.with_nominal(rig));
        }
    }
    Ok(NativeResult {
        scene,
        result,
        images,
    })
}

/// The frame `jetflex snapshot` writes: `(height, width, RGBA bytes)`.
#[pyfunction]
fn snapshot<'py>(
    py: Python<'py>,
    scene: &NativeScene,
    at: f64,
) -> PyResult<(u32, u32, Bound<'py, PyBytes>)> {
    let img = interruptible(py, || jetflex::snapshot::snapshot_image(&scene.scene, at))?;
    let (w, h) = img.dimensions();
    Ok((h, w, PyBytes::new(py, img.as_raw())))
}

/// A sweep, `sweep.csv`'s text: over `flow` (`LO:HI:STEP`) with `engine` and `segments`, or
/// over the `vary` fields (`FIELD=LO:HI:STEP`) of one scene, each cell `spread` ways.
#[pyfunction]
#[pyo3(signature = (scenes, flow, engine, segments, jobs, vary, spread))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    scenes: Vec<PyRef<'_, NativeScene>>,
    flow: Option<String>,
    engine: String,
    segments: Option<Vec<usize>>,
    jobs: Option<usize>,
    vary: Option<Vec<String>>,
    spread: Option<usize>,
) -> PyResult<String> {
    use jetflex::scene::Engine;
    let bad = |arg: &'static str, message: String| to_py(py, &Error::BadArgument { arg, message });
    let jobs = jetflex::sweep::worker_count(jobs, "jobs").map_err(|e| to_py(py, &e))?;
    if let Some(vary) = vary {
        if flow.is_some() {
            return Err(bad("vary", "cannot be combined with flow: vary the flow as a field, e.g. vary=[\"supply[0].flow_lpm=400:800:100\"]".into()));
        }
        let [scene] = scenes.as_slice() else {
            return Err(bad("vary", "sweeps one scene: give a single scene".into()));
        };
        if vary.is_empty() {
            return Err(bad("vary", "give at least one FIELD=LO:HI:STEP".into()));
        }
        let vary = vary
            .iter()
            .map(|v| jetflex::sweep::Vary::parse(v).map_err(|m| bad("vary", m)))
            .collect::<PyResult<Vec<_>>>()?;
        let (path, source, sets) = (scene.path.clone(), scene.source.clone(), scene.sets.clone());
        return interruptible(py, move || {
            let (first, rows) = jetflex::sweep::vary::run_grid(
                &path,
                &source,
                &sets,
                &vary,
                jobs,
                spread.map(jetflex::spread::Bounds::Spread),
                &|_, _| {},
            )?;
            Ok(jetflex::sweep::vary::to_csv(
                &first,
                &vary,
                &rows,
                spread.is_some(),
            ))
        });
    }
    if spread.is_some() {
        return Err(bad(
            "spread",
            "bounds a rig's gait: use it with vary (a flow sweep has no gait)".into(),
        ));
    }
    let flow = flow.ok_or_else(|| bad("flow", "give flow=(LO, HI, STEP), or vary".into()))?;
    let flow = jetflex::sweep::FlowRange::parse(&flow).map_err(|m| bad("flow", m))?;
    let engines = match engine.as_str() {
        "rod" => vec![Engine::Rod],
        "rapier" => vec![Engine::Rapier],
        "both" => vec![Engine::Rod, Engine::Rapier],
        other => {
            return Err(bad(
                "engine",
                format!("must be \"rod\", \"rapier\" or \"both\" (got {other:?})"),
            ));
        }
    };
    let scenes: Vec<Scene> = scenes.iter().map(|s| s.scene.clone()).collect();
    let segments = segments.unwrap_or_default();
    jetflex::sweep::check_segments(&segments, "segments").map_err(|e| to_py(py, &e))?;
    let segments = jetflex::sweep::segments_or_own(&scenes, segments);
    let spec = jetflex::sweep::SweepSpec {
        scenes,
        engines,
        segments,
        flows: flow.flows(),
        sets: Vec::new(),
    };
    interruptible(py, || {
        jetflex::sweep::run(&spec, jobs, &|_, _| {}).map(|rows| jetflex::sweep::to_csv(&rows))
    })
}

/// A `design gait` argument error named as the Python argument (`budget`, not `--budget`).
fn python_arg(e: Error) -> Error {
    match e {
        Error::BadArgument { arg, message } => Error::BadArgument {
            arg: match arg {
                "--vary" => "vary",
                "--budget" => "budget",
                "--spread" => "spread",
                "--population" => "population",
                "--max-flow-lpm" => "max_flow_lpm",
                "--duration" => "duration",
                "--jobs" => "jobs",
                "--resume" => "resume",
                other => other,
            },
            message,
        },
        other => other,
    }
}

/// `jetflex design gait`: searches `vary` (`FIELD=LO:HI[:STEP]`) of `scene` (a scene file, with
/// its sets and `sets`) into `out`; returns the outcome's figures as a dict.
#[pyfunction]
#[pyo3(signature = (scene, vary, budget, out, objective, seed, spread, duration, population, max_flow_lpm, envelope, jobs, resume, sets, margins, terrains, uncertainty_margins=false))]
#[allow(clippy::too_many_arguments)]
fn design_gait<'py>(
    py: Python<'py>,
    scene: &NativeScene,
    vary: Vec<String>,
    budget: usize,
    out: PathBuf,
    objective: String,
    seed: u64,
    spread: usize,
    duration: Option<f64>,
    population: Option<usize>,
    max_flow_lpm: Option<f64>,
    envelope: String,
    jobs: Option<usize>,
    resume: bool,
    sets: Vec<String>,
    margins: bool,
    terrains: Vec<Vec<String>>,
    uncertainty_margins: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use jetflex::design::gait::{Bound as Field, DesignSpec, Objective};
    use jetflex::scene::EnvelopeMode;
    let bad = |arg: &'static str, message: String| to_py(py, &Error::BadArgument { arg, message });
    // The search reads the scene's file (and names it in its outputs): it must be the text
    // this scene was made from.
    match std::fs::read_to_string(&scene.path) {
        Ok(text) if text == scene.source => {}
        Ok(_) => {
            return Err(bad(
                "scene",
                format!(
                    "{} has changed since the scene was read: load it again (Scene.load), or save this scene to a file and give that",
                    scene.path.display()
                ),
            ));
        }
        Err(_) => {
            return Err(bad(
                "scene",
                format!(
                    "{} is not a file: design_gait searches a scene file; save the scene first (e.g. Path(\"s.toml\").write_text(scene.to_toml())) and give its path",
                    scene.path.display()
                ),
            ));
        }
    }
    let bounds = vary
        .iter()
        .map(|v| Field::parse(v).map_err(|m| bad("vary", m)))
        .collect::<PyResult<Vec<_>>>()?;
    let objective = Objective::from_name(&objective).ok_or_else(|| {
        bad(
            "objective",
            format!("must be \"speed\", \"cot\" or \"speed-at-flow\" (got {objective:?})"),
        )
    })?;
    let envelope = EnvelopeMode::from_name(&envelope).ok_or_else(|| {
        bad(
            "envelope",
            format!("must be \"strict\" or \"warn\" (got {envelope:?})"),
        )
    })?;
    let mut all_sets = scene.sets.clone();
    for s in &sets {
        all_sets.push(SetField::parse(s).map_err(|m| bad("sets", m))?);
    }
    let terrains = terrains
        .iter()
        .map(|t| {
            t.iter()
                .map(|s| SetField::parse(s).map_err(|m| bad("terrains", m)))
                .collect::<PyResult<Vec<_>>>()
        })
        .collect::<PyResult<Vec<_>>>()?;
    let jobs = jetflex::sweep::worker_count(jobs, "jobs").map_err(|e| to_py(py, &e))?;
    let spec = DesignSpec {
        scene: scene.path.clone(),
        sets: all_sets,
        bounds,
        objective,
        max_flow_lpm,
        budget,
        seed,
        spread,
        margins,
        uncertainty_margins,
        terrains,
        duration,
        population,
        envelope,
        jobs,
        out,
        resume,
        shard: None,
        launcher: jetflex::design::gait::launcher::Launcher::Local,
    };
    let o = interruptible(py, || {
        jetflex::design::gait::run(&spec, &|_| {}).map_err(python_arg)
    })?;
    let d = PyDict::new(py);
    d.set_item("dir", o.dir.display().to_string())?;
    d.set_item(
        "fields",
        spec.bounds
            .iter()
            .map(|b| b.path.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("best_score", o.best.score)?;
    d.set_item("best_values", o.best.values.clone())?;
    d.set_item("best_infeasible", o.best.infeasible.clone())?;
    d.set_item(
        "best_gait",
        jetflex::design::gait::outputs::gait_line(&o.best),
    )?;
    d.set_item(
        "best_json",
        serde_json::to_string(&o.best).expect("a candidate serialises"),
    )?;
    d.set_item("candidates", o.candidates.len())?;
    d.set_item(
        "feasible",
        o.candidates.iter().filter(|c| c.measured.is_some()).count(),
    )?;
    d.set_item("generations", o.generations)?;
    d.set_item("restarts", o.restarts)?;
    d.set_item("resumed", o.resumed)?;
    d.set_item("population", o.population)?;
    Ok(d)
}

/// An image given as a path (read as the CLI reads it) or as `(height, width, RGBA bytes)`.
fn image_arg(
    py: Python<'_>,
    v: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<(image::RgbaImage, String)> {
    if let Ok((h, w, bytes)) = v.extract::<(u32, u32, Vec<u8>)>() {
        let name = format!("<{what} array>");
        return image::RgbaImage::from_raw(w, h, bytes)
            .map(|i| (i, name.clone()))
            .ok_or_else(|| {
                to_py(
                    py,
                    &Error::BadImage {
                        path: name.into(),
                        message: "the array is not height × width × 4 bytes".into(),
                    },
                )
            });
    }
    let path: PathBuf = v.extract()?;
    let img = jetflex::compare::read_image(&path).map_err(|e| to_py(py, &e))?;
    Ok((img, path.display().to_string()))
}

/// `jetflex compare`'s verdict and figures, as a dict.
#[pyfunction]
#[pyo3(signature = (reference, new, tolerance, max_pixels, max_mean, max_p99))]
fn compare<'py>(
    py: Python<'py>,
    reference: &Bound<'py, PyAny>,
    new: &Bound<'py, PyAny>,
    tolerance: u8,
    max_pixels: u32,
    max_mean: Option<f32>,
    max_p99: Option<f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let flip = jetflex::compare::FlipBounds { max_mean, max_p99 };
    flip.check(["max_mean", "max_p99"])
        .map_err(|e| to_py(py, &e))?;
    let (a, a_name) = image_arg(py, reference, "reference")?;
    let (b, b_name) = image_arg(py, new, "new")?;
    let bounds = jetflex::compare::Bounds {
        tolerance,
        max_pixels,
    };
    let c = interruptible(py, || {
        jetflex::compare::compare_named(&a, &b, bounds, Path::new(&a_name), Path::new(&b_name))
    })?;
    let d = PyDict::new(py);
    let p = &c.pixels;
    d.set_item("matches", c.matches(flip))?;
    d.set_item("summary", c.summary(flip))?;
    d.set_item("changed", p.changed)?;
    d.set_item("differing", p.differing)?;
    d.set_item("max_level", p.max_level)?;
    d.set_item("clusters", p.clusters)?;
    d.set_item("largest_cluster", p.largest_cluster)?;
    d.set_item("bbox", p.bbox.map(|r| (r.x0, r.y0, r.x1, r.y1)))?;
    d.set_item("tolerance", tolerance)?;
    d.set_item("max_pixels", max_pixels)?;
    d.set_item("budget_used", c.budget_used())?;
    d.set_item("flip_mean", c.flip.mean)?;
    d.set_item("flip_p99", c.flip.p99)?;
    Ok(d)
}

#[pymodule]
fn _jetflex(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeScene>()?;
    m.add_class::<NativeResult>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(snapshot, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(design_gait, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add("DEFAULT_TOLERANCE", jetflex::compare::DEFAULT_TOLERANCE)?;
    m.add("DEFAULT_MAX_PIXELS", jetflex::compare::DEFAULT_MAX_PIXELS)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

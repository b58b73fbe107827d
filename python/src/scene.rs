//! `grasplab.Scene`: a loaded, validated scene and what can be done with it.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use grasplab::model::Model;
use grasplab::record::{RecordError, RecordOptions};
use grasplab::trial::{NoObserver, TrialResult};

use crate::args;
use crate::errors::{self, one_line, with_context};
use crate::observe::Observation;

/// A scene loaded and validated from its TOML file (with its object and hand assets).
///
/// Immutable: every trial, plan and render of a scene reads it and none changes it, so one
/// scene can serve many threads at once (each call releases the GIL while it computes).
#[pyclass(frozen, module = "grasplab")]
pub struct Scene {
    model: Model,
}

/// Serialized JSON text as Python objects, through the standard `json` module: the dicts
/// equal what `json.load` gives for the CLI's files (same float parsing, same key order).
fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// Serialising a result failed (not expected: the library's types serialise to JSON).
fn json_error(e: &serde_json::Error) -> PyErr {
    errors::GrasplabError::new_err(format!("serialising the result: {e}"))
}

/// How a trial ended when it could not give a result (made without the GIL, raised with
/// it).
enum RunFailure {
    Trial(grasplab::trial::TrialError),
    Record(String),
    Json(serde_json::Error),
}

impl RunFailure {
    fn raise(&self, py: Python<'_>) -> PyErr {
        match self {
            RunFailure::Trial(e) => errors::trial_error(py, e),
            RunFailure::Record(msg) => errors::RecordError::new_err(msg.clone()),
            RunFailure::Json(e) => json_error(e),
        }
    }
}

#[pymethods]
impl Scene {
    /// Loads and validates the scene file at `path` (and the assets it names), as `sim`
    /// does.
    ///
    /// Raises `SceneError` naming the file, the dotted key, the value and the accepted
    /// range, exactly as `sim` prints it (without its `error: ` prefix). Relative asset
    /// paths are resolved from the scene file's directory; `path` itself from the current
    /// directory.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        let loaded = py.detach(move || Model::load(&path));
        match loaded {
            Ok(model) => Ok(Scene { model }),
            Err(e) => Err(errors::scene_error(py, &e)),
        }
    }

    /// The scene's name (its `name` key, else the file stem): names its output directory
    /// and seeds its trials' positioning errors.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// The scene file's path as given to `load`.
    #[getter]
    fn path(&self) -> String {
        self.model.scene_path.display().to_string()
    }

    /// The scene's own seed (`seed` key): what `run_trial` and friends use without one.
    #[getter]
    fn seed(&self) -> u64 {
        self.model.seed
    }

    /// The scene's `group` key (batch summaries gather scenes by it), or None.
    #[getter]
    fn group(&self) -> Option<&str> {
        self.model.group.as_deref()
    }

    /// The scene's own loop mode, "closed" or "open" (`[closed_loop] enabled`).
    #[getter]
    fn loop_mode(&self) -> &'static str {
        grasplab::trial::LoopMode::of(&self.model).as_str()
    }

    /// The object asset's name.
    #[getter]
    fn object(&self) -> &str {
        &self.model.object.asset.name
    }

    /// Whether the scene gives its own grasp (`[grasp]`), executed instead of the
    /// planner's best.
    #[getter]
    fn has_grasp(&self) -> bool {
        self.model.grasp.is_some()
    }

    /// What loading the object changed (holes ignored, collider simplified), as the
    /// results file's `object_notes`.
    #[getter]
    fn object_notes(&self) -> Vec<String> {
        self.model.object.asset.notes.clone()
    }

    /// The scene's `[errors]` (σ per axis, mm and degrees): the keys `errors=` overrides.
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = &self.model.errors;
        let d = PyDict::new(py);
        d.set_item("finger_sigma_mm", e.finger_sigma_m * 1e3)?;
        d.set_item("object_sigma_mm", e.object_sigma_m * 1e3)?;
        d.set_item("object_sigma_deg", e.object_sigma_rad.to_degrees())?;
        d.set_item("camera_sigma_mm", e.camera_sigma_m * 1e3)?;
        d.set_item("camera_sigma_deg", e.camera_sigma_rad.to_degrees())?;
        Ok(d)
    }

    /// Runs one trial and returns its entry of `results.json`, exactly as `sim` writes it
    /// for this scene and seed (a dict of the `trials` array; `schemas/results.schema.json`).
    ///
    /// `seed`: the trial's seed (default: the scene's). `loop`: "closed" or "open"
    /// (default: the scene's). `errors`: overrides of the scene's `[errors]` σ, e.g.
    /// `{"finger_sigma_mm": 3.0}` (keys `finger_sigma_mm`, `object_sigma_mm`,
    /// `object_sigma_deg`, `camera_sigma_mm`, `camera_sigma_deg`; the ranges the scene file
    /// accepts). `record`: a path to write the trial's rerun recording (`.rrd`, logging
    /// every `record_every`-th physics step) — the result is the same with or without.
    ///
    /// The GIL is released while the trial runs. Raises `TrialError` when the trial cannot
    /// run at all (a grasp that fails is a result, not an error), `RecordError` when the
    /// recording cannot be written.
    #[pyo3(signature = (seed=None, r#loop=None, errors=None, record=None, record_every=5))]
    fn run_trial<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        r#loop: Option<&str>,
        errors: Option<&Bound<'py, PyAny>>,
        record: Option<PathBuf>,
        record_every: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let run = args::run_config(&self.model, seed, r#loop, errors)?;
        if record_every == 0 {
            return Err(PyValueError::new_err(
                "record_every: must be at least 1, got 0",
            ));
        }
        let model = &self.model;
        let out = py.detach(move || -> Result<String, RunFailure> {
            let result = match &record {
                None => grasplab::trial::run_trial(model, &run, &mut NoObserver)
                    .map_err(RunFailure::Trial)?,
                Some(path) => record_trial(model, &run, path, record_every)?,
            };
            serde_json::to_string(&result).map_err(RunFailure::Json)
        });
        match out {
            Ok(text) => json_to_py(py, &text),
            Err(f) => Err(f.raise(py)),
        }
    }

    /// Runs one trial watched by the tactile pads and the closed loop's matcher, and
    /// returns `{"result": ..., "tactile": ..., "matches": ...}`: the trial's
    /// `results.json` entry (as `run_trial` gives it), every tactile sample of the three
    /// pads (per finger, `frames x rows x cols` float32 pressures in Pa, with times,
    /// phases, forces and pad poses), and every tactile–visual match of the closed loop as
    /// stacked arrays (motion vectors, MAD, the MAD surface, the blocks, G_e and its
    /// coding). Arguments as `run_trial`. The GIL is released while the trial runs.
    #[pyo3(signature = (seed=None, r#loop=None, errors=None))]
    fn observe_trial<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        r#loop: Option<&str>,
        errors: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let run = args::run_config(&self.model, seed, r#loop, errors)?;
        let model = &self.model;
        let out = py.detach(|| {
            let mut obs = Observation::default();
            let result = grasplab::trial::run_trial(model, &run, &mut obs)?;
            Ok::<_, grasplab::trial::TrialError>((serde_json::to_string(&result), obs))
        });
        let (text, obs) = out.map_err(|e| errors::trial_error(py, &e))?;
        if let Some(e) = obs.error() {
            return Err(errors::TrialError::new_err(format!(
                "{}: tactile observer: {e}",
                self.path()
            )));
        }
        let d = PyDict::new(py);
        let text = text.map_err(|e| json_error(&e))?;
        d.set_item("result", json_to_py(py, &text)?)?;
        d.set_item("tactile", obs.tactile_dict(py, model)?)?;
        d.set_item("matches", obs.matches_dict(py, model)?)?;
        Ok(d)
    }

    /// The grasp map, as `sim --plan-only` writes it to `grasp_map.json`
    /// (`schemas/grasp_map.schema.json`).
    ///
    /// Planned from the camera frame of `seed` (default: the scene's) through vision, or,
    /// with `true_polygon=True`, on the object's true polygon (`sim --plan-only
    /// --true-polygon`; the seed plays no part). Raises `PlanError` when the camera
    /// pipeline or the planner fails. The GIL is released while it plans.
    #[pyo3(signature = (true_polygon=false, seed=None))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        true_polygon: bool,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let seed = args::seed(&self.model, seed)?;
        let model = &self.model;
        let scene = self.path();
        // The CLI's contexts (`bin/sim/plan.rs`), so the messages read the same.
        let out = py.detach(|| {
            let map = if true_polygon {
                grasplab::trial::plan_true_polygon(model)
                    .map_err(|e| with_context(&format!("planning {scene}"), &e))?
            } else {
                grasplab::trial::plan_from_camera(model, seed)
                    .map_err(|e| with_context(&format!("planning {scene} from the camera"), &e))?
                    .map
            };
            Ok::<_, String>(serde_json::to_string(&map))
        });
        match out {
            Ok(Ok(text)) => json_to_py(py, &text),
            Ok(Err(e)) => Err(json_error(&e)),
            Err(msg) => Err(errors::PlanError::new_err(msg)),
        }
    }

    /// The scene camera's frame (8-bit grey, `height x width` uint8): the object at its
    /// scene pose before the hand moves, with the camera's sensor noise of `seed` (default:
    /// the scene's) — the frame `sim --plan-only --frame` writes and the planner sees.
    /// (A trial renders through its own camera, with the calibration error it draws.)
    #[pyo3(signature = (seed=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use numpy::IntoPyArray as _;
        let seed = args::seed(&self.model, seed)?;
        let model = &self.model;
        let rendered = py.detach(|| {
            let mut frame = image::GrayImage::new(1, 1);
            grasplab::camera::render(
                &model.camera,
                &grasplab::trial::render_scene(model),
                seed,
                &mut frame,
            )
            .map(|()| frame)
        });
        let frame = rendered.map_err(|e| {
            errors::RenderError::new_err(format!("{}: camera: {}", self.path(), one_line(&e)))
        })?;
        let (w, h) = frame.dimensions();
        let a = numpy::ndarray::Array2::from_shape_vec((h as usize, w as usize), frame.into_raw())
            .map_err(|e| errors::RenderError::new_err(format!("camera frame: {e}")))?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// Pickles as a reload of the same path (relative to the current directory), so a
    /// scene can be sent to worker processes that see the same files.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let load = slf.get_type().getattr("load")?;
        let path = slf.get().model.scene_path.clone();
        PyTuple::new(py, [load, PyTuple::new(py, [path])?.into_any()])
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        // Python's own quoting of the strings, as a dataclass repr would show them.
        let q = |s: &str| -> PyResult<String> { Ok(PyString::new(py, s).repr()?.to_string()) };
        Ok(format!(
            "Scene(name={}, path={})",
            q(&self.model.name)?,
            q(&self.path())?
        ))
    }
}

/// A trial recorded into the rerun file at `path` (parent directories created, as the CLI
/// does); the trial's own error stays a trial error.
fn record_trial(
    model: &Model,
    run: &grasplab::trial::RunConfig,
    path: &std::path::Path,
    every_k_steps: u64,
) -> Result<TrialResult, RunFailure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| RunFailure::Record(format!("creating {}: {e}", dir.display())))?;
    }
    let options = RecordOptions { every_k_steps };
    match grasplab::record::record_trial_to_file(model, run, path, options) {
        Ok((result, _stats)) => Ok(result),
        Err(RecordError::Trial(t)) => Err(RunFailure::Trial(t)),
        Err(e) => Err(RunFailure::Record(with_context(
            &format!("recording to {}", path.display()),
            &e,
        ))),
    }
}

//! Runs of many trials from Python: `Run` (the jobs of a batch or sweep, numbered as `sim`
//! numbers them), `Journal` (the run's journal, appended as results arrive) and `finish`
//! (the final files, made by the library from the journals). `grasplab.ray` drives them
//! on Ray; a Python loop or any other scheduler can too.

// pyo3 extracts owned arguments (`Vec`, `PathBuf`) from Python objects.
#![allow(clippy::needless_pass_by_value)]

use std::path::PathBuf;

use grasplab::model::Model;
use grasplab::runs::{Finished, JournalWriter, Modes, Run as LibRun, RunShape, RunSpec, Shard};
use grasplab::trial::BatchEntry;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::{self, GrasplabError};

fn runs_error(e: &grasplab::runs::RunsError) -> PyErr {
    GrasplabError::new_err(errors::one_line(e))
}

fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The jobs of a batch or σ sweep of scenes, as `sim SCENES --trials N [--loop MODE]
/// [--seed S] [--sweep σ,...]` runs them: job `i` is the same trial wherever it runs.
#[pyclass(module = "grasplab._grasplab", frozen)]
pub struct Run {
    models: Vec<Model>,
    shape: RunShape,
}

impl Run {
    fn lib(&self) -> LibRun<'_> {
        LibRun {
            models: &self.models,
            shape: self.shape.clone(),
        }
    }
}

#[pymethods]
impl Run {
    /// Loads `scenes` (with the CLI's validation: `SceneError` on a bad file) and numbers
    /// the run's jobs. `loop`: "open", "closed", "both" or None (each scene's own; a sweep
    /// runs both); `sweep_mm`: the σ values of a sweep, mm, or None for a batch.
    #[new]
    #[pyo3(signature = (scenes, *, trials = 1, seed = None, r#loop = None, sweep_mm = None))]
    fn new(
        py: Python<'_>,
        scenes: Vec<PathBuf>,
        trials: u64,
        seed: Option<u64>,
        r#loop: Option<&str>,
        sweep_mm: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let modes = match r#loop {
            None => Modes::Scene,
            Some("open") => Modes::Open,
            Some("closed") => Modes::Closed,
            Some("both") => Modes::Both,
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "loop must be \"open\", \"closed\", \"both\" or None, got {other:?}"
                )));
            }
        };
        let spec = RunSpec {
            trials,
            seed,
            modes,
            sweep_mm,
        };
        let mut models = Vec::with_capacity(scenes.len());
        for path in &scenes {
            let loaded = py.detach(|| Model::load(path));
            models.push(loaded.map_err(|e| errors::scene_error(py, &e))?);
        }
        spec.check(&models)
            .map_err(|e| PyValueError::new_err(errors::one_line(&e)))?;
        let shape = RunShape::new(&models, &spec);
        Ok(Run { models, shape })
    }

    /// The number of jobs.
    fn __len__(&self) -> usize {
        self.shape.len()
    }

    /// The run's shape (scenes, modes, trials, seeds, σ values) as the journal's header
    /// holds it.
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.shape)
            .map_err(|e| GrasplabError::new_err(e.to_string()))?;
        json_loads(py, &text)
    }

    /// Runs the jobs `jobs` (indices in `0..len(run)`) one after the other, with the GIL
    /// released: their journal lines (JSON text with its newline), in the order given. A
    /// trial that cannot run is a line recording its error, as in `sim`'s batches.
    fn run_jobs(&self, py: Python<'_>, jobs: Vec<usize>) -> PyResult<Vec<String>> {
        let n = self.shape.len();
        if let Some(bad) = jobs.iter().find(|&&j| j >= n) {
            return Err(PyValueError::new_err(format!(
                "job {bad} of a run of {n} jobs"
            )));
        }
        let run = self.lib();
        Ok(py.detach(|| {
            jobs.iter()
                .map(|&i| grasplab::runs::journal_line(i, &BatchEntry::run(&run.job(i))))
                .collect()
        }))
    }

    /// Opens the run's journal in `out` (created if needed), as `sim ... --out out
    /// [--shard K/N] [--resume]` does: with `resume`, a journal of the same run there is
    /// continued (`GrasplabError` if it is of another run); otherwise it starts afresh.
    #[pyo3(signature = (out, *, shard = None, resume = false))]
    fn open_journal(&self, out: PathBuf, shard: Option<&str>, resume: bool) -> PyResult<Journal> {
        let shard = shard
            .map(Shard::parse)
            .transpose()
            .map_err(|e| PyValueError::new_err(errors::one_line(&e)))?;
        grasplab::fsio::ensure_writable_dir(&out).map_err(|e| {
            GrasplabError::new_err(format!("output directory {}: {e}", out.display()))
        })?;
        let prepared = grasplab::runs::prepare(&out, &self.shape, shard, resume)
            .map_err(|e| runs_error(&e))?;
        Ok(Journal {
            shape: self.shape.clone(),
            pending: prepared.pending,
            done: prepared.done,
            writer: prepared.writer,
        })
    }

    /// Writes the run's final files into `out` from the journals there (its own, or its
    /// shards'): what `sim` writes for the same run, byte for byte. Returns what they say
    /// (see `grasplab.finish`).
    fn finish<'py>(&self, py: Python<'py>, out: PathBuf) -> PyResult<Bound<'py, PyAny>> {
        finish(py, out.clone(), vec![out])
    }
}

/// A run's journal open for appending.
#[pyclass(module = "grasplab._grasplab", frozen)]
pub struct Journal {
    shape: RunShape,
    pending: Vec<usize>,
    done: usize,
    writer: JournalWriter,
}

#[pymethods]
impl Journal {
    /// The jobs not yet in the journal (of this shard), in order.
    #[getter]
    fn pending(&self) -> Vec<usize> {
        self.pending.clone()
    }

    /// How many jobs the journal held when it was opened.
    #[getter]
    fn done(&self) -> usize {
        self.done
    }

    /// The journal file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.writer.path().to_path_buf()
    }

    /// Appends one journal line (from `Run.run_jobs`), flushed to the file at once;
    /// returns its job. A line that is not a journal line of this run is refused.
    fn append(&self, line: &str) -> PyResult<usize> {
        let job = grasplab::runs::check_line(line, &self.shape)
            .map_err(|e| PyValueError::new_err(errors::one_line(&e)))?;
        self.writer.append(line).map_err(|e| runs_error(&e))?;
        Ok(job)
    }
}

/// Writes the final files of the run whose journals are in `dirs` into `out`, as `sim
/// merge out DIR...` does. Returns `{"kind": "batch", "reports": [{"label", "summary",
/// "json", "csv", "object_notes"}]}` or `{"kind": "sweep", "title", "summaries", "files":
/// {...}}`.
#[pyfunction]
pub fn finish<'py>(
    py: Python<'py>,
    out: PathBuf,
    dirs: Vec<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let finished = py.detach(|| -> Result<Finished, grasplab::runs::RunsError> {
        let mut journals = Vec::new();
        for d in &dirs {
            journals.extend(grasplab::runs::journals_in(d)?);
        }
        grasplab::runs::finish(&out, &journals)
    });
    let finished = finished.map_err(|e| runs_error(&e))?;
    let value = match &finished {
        Finished::Batch(reports) => serde_json::json!({
            "kind": "batch",
            "reports": reports.iter().map(|r| serde_json::json!({
                "label": r.label,
                "summary": r.summary,
                "json": r.json.display().to_string(),
                "csv": r.csv.display().to_string(),
                "object_notes": r.object_notes,
            })).collect::<Vec<_>>(),
        }),
        Finished::Sweep(s) => {
            let f = &s.files;
            let path = |p: &std::path::Path| p.display().to_string();
            serde_json::json!({
                "kind": "sweep",
                "title": s.title,
                "summaries": s.summaries,
                "files": {
                    "csv": path(&f.csv),
                    "png": path(&f.png),
                    "groups_png": f.groups_png.as_deref().map(path),
                    "causes_png": path(&f.causes_png),
                    "confusion_png": path(&f.confusion_png),
                    "json": path(&f.json),
                    "trials_csv": path(&f.trials_csv),
                },
            })
        }
    };
    json_loads(py, &value.to_string())
}

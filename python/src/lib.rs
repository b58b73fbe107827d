//! `grasplab._grasplab`: the Python extension module of grasplab.
//!
//! A thin layer over the library in the repository root: it loads scenes with the
//! library's own validation, runs, plans, renders and observes trials with the library's
//! own functions, and hands results to Python as the JSON the CLI writes (through the
//! `json` module, so a dict equals the CLI's file entry) and as numpy arrays. Nothing
//! here re-implements a stage of the pipeline; the Python half of the package is
//! `python/grasplab/`.

mod args;
mod errors;
mod observe;
mod runs;
mod scene;

use pyo3::prelude::*;

/// The module's contents: the `Scene` class, runs (`Run`, `Journal`, `finish`), the exception hierarchy and the versions.
#[pymodule]
fn _grasplab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<scene::Scene>()?;
    m.add_class::<runs::Run>()?;
    m.add_class::<runs::Journal>()?;
    m.add_function(wrap_pyfunction!(runs::finish, m)?)?;
    m.add("GrasplabError", py.get_type::<errors::GrasplabError>())?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("TrialError", py.get_type::<errors::TrialError>())?;
    m.add("PlanError", py.get_type::<errors::PlanError>())?;
    m.add("RenderError", py.get_type::<errors::RenderError>())?;
    m.add("RecordError", py.get_type::<errors::RecordError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RESULTS_SCHEMA", grasplab::report::RESULTS_SCHEMA)?;
    Ok(())
}

//! The exception hierarchy and the conversion of the library's errors into it.
//!
//! One Python type per kind of failure, all under `GrasplabError`, so a caller can catch
//! what it can handle (a bad scene file, a trial that could not run) and let the rest
//! propagate. Messages are the CLI's one-line reasons without its `error: ` prefix: a
//! script that reports `str(e)` says what `sim` would have said about the same input.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    grasplab,
    GrasplabError,
    PyException,
    "The base of every error grasplab raises (Python argument errors are `ValueError` / \
     `TypeError`)."
);
create_exception!(
    grasplab,
    SceneError,
    GrasplabError,
    "A scene or asset file that cannot become a scene: unreadable, not valid TOML, an \
     unknown or missing key, or a value out of range. The message names the file and the \
     dotted key as `sim` prints them; `path`, `key`, `line`, `column` and `kind` \
     (\"io\", \"parse\", \"invalid\" or \"polygon\") carry them as data."
);
create_exception!(
    grasplab,
    TrialError,
    GrasplabError,
    "A trial that could not run at all (as opposed to a grasp that failed, which is a \
     result): the camera pipeline found no object, or the tactile correction could not be \
     set up. `scene` is the scene file, `stage` \"pipeline\" or \"closed_loop\"."
);
create_exception!(
    grasplab,
    PlanError,
    GrasplabError,
    "Planning the grasp map failed: the camera pipeline (render, vision) or the planner \
     refused its input."
);
create_exception!(
    grasplab,
    RenderError,
    GrasplabError,
    "The camera frame could not be rendered."
);
create_exception!(
    grasplab,
    RecordError,
    GrasplabError,
    "A rerun recording could not be written (the trial itself ran or raised `TrialError`)."
);

/// The error and its causes on one line, each cause once, whitespace collapsed: what
/// `sim` prints after `error: ` (`bin/sim/main.rs`, `one_line`), so both say the same.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    chain_line(None, e)
}

/// `context: error: causes` on one line, as the CLI prints an error it gave a context
/// (anyhow's `with_context`): the context is the first link of the chain.
pub fn with_context(context: &str, e: &(dyn std::error::Error + 'static)) -> String {
    chain_line(Some(context), e)
}

fn chain_line(context: Option<&str>, e: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = context.unwrap_or_default().to_string();
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        // The library's errors print their cause in their own message *and* return it as
        // their source (thiserror's `{0}` with `#[from]`): each text once.
        let text = c.to_string();
        if !msg.contains(&text) {
            if !msg.is_empty() {
                msg.push_str(": ");
            }
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Sets `attrs` on the exception `err` carries (the data its message spells out).
fn with_attrs<'py>(py: Python<'py>, err: PyErr, attrs: &[(&str, Bound<'py, PyAny>)]) -> PyErr {
    let value = err.value(py);
    for (name, v) in attrs {
        if let Err(e) = value.setattr(*name, v) {
            return e;
        }
    }
    err
}

/// A scene loading error as `SceneError`, with the file, key and position as attributes.
pub fn scene_error(py: Python<'_>, e: &grasplab::model::ModelError) -> PyErr {
    use grasplab::model::ModelError as M;
    let none = || py.None().into_bound(py);
    let str_of = |s: String| s.into_pyobject(py).map_or_else(|_| none(), Bound::into_any);
    let int_of = |n: usize| n.into_pyobject(py).map_or_else(|_| none(), Bound::into_any);
    let (kind, path, key, line, column) = match e {
        M::Io { path, .. } => ("io", path, none(), none(), none()),
        M::Parse {
            path, line, column, ..
        } => {
            // The parser gives no position for some errors (0, 0): None, not a line 0.
            let pos = |n: usize| if n == 0 { none() } else { int_of(n) };
            ("parse", path, none(), pos(*line), pos(*column))
        }
        M::Invalid { path, key, .. } => ("invalid", path, str_of(key.clone()), none(), none()),
        M::Polygon { path, key, .. } => ("polygon", path, str_of(key.clone()), none(), none()),
    };
    let err = SceneError::new_err(one_line(e));
    with_attrs(
        py,
        err,
        &[
            ("kind", str_of(kind.to_string())),
            ("path", str_of(path.display().to_string())),
            ("key", key),
            ("line", line),
            ("column", column),
        ],
    )
}

/// A trial that could not run as `TrialError`, with its scene file and stage.
pub fn trial_error(py: Python<'_>, e: &grasplab::trial::TrialError) -> PyErr {
    use grasplab::trial::TrialError as T;
    let (scene, stage) = match e {
        T::Pipeline { scene, .. } => (scene, "pipeline"),
        T::ClosedLoop { scene, .. } => (scene, "closed_loop"),
    };
    let err = TrialError::new_err(one_line(e));
    let s = |v: &str| {
        v.into_pyobject(py)
            .map_or_else(|_| py.None().into_bound(py), Bound::into_any)
    };
    with_attrs(py, err, &[("scene", s(scene)), ("stage", s(stage))])
}

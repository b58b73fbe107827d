//! Python arguments into the library's run configuration, refused with a `ValueError`
//! naming the argument, the value and what is accepted (the CLI's style for flags).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use grasplab::model::{ErrorModel, Model};
use grasplab::trial::{LoopMode, RunConfig};

/// The seed of a trial: the scene's own when `None`, else a non-negative integer that fits
/// 64 bits (the CLI's `--seed`).
pub fn seed(model: &Model, seed: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    let Some(s) = seed.filter(|s| !s.is_none()) else {
        return Ok(model.seed);
    };
    // A bool is an int in Python, and a float converts to one with a warning (3.9): as a
    // seed either is a slip, not a choice. Integer types with `__index__` (numpy's) pass.
    if s.is_instance_of::<pyo3::types::PyBool>() || s.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(PyTypeError::new_err(format!(
            "seed: must be an int, got {}",
            type_name(s)
        )));
    }
    let wide: i128 = s
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("seed: must be an int, got {}", type_name(s))))?;
    u64::try_from(wide).map_err(|_| {
        PyValueError::new_err(format!(
            "seed: must be a non-negative integer below 2**64, got {wide}"
        ))
    })
}

/// The loop mode: the scene's own (`[closed_loop] enabled`) when `None`.
pub fn loop_mode(model: &Model, mode: Option<&str>) -> PyResult<LoopMode> {
    match mode {
        None => Ok(LoopMode::of(model)),
        Some("closed") => Ok(LoopMode::Closed),
        Some("open") => Ok(LoopMode::Open),
        Some(other) => Err(PyValueError::new_err(format!(
            "loop: must be \"closed\" or \"open\", got {other:?}"
        ))),
    }
}

/// One key of `errors=`: its name (the scene's `[errors]` key), the accepted range in the
/// key's unit, the unit, and where it goes in the [`ErrorModel`] (SI).
struct ErrorKey {
    name: &'static str,
    max: f64,
    unit: &'static str,
    set: fn(&mut ErrorModel, f64),
}

/// The keys of `errors=`, with the ranges the scene loader accepts for `[errors]`
/// (`src/model/uncertainty.rs`, `validate_errors`, which is not public: kept in step by
/// hand, and by the test that feeds each bound through both).
const ERROR_KEYS: [ErrorKey; 5] = [
    ErrorKey {
        name: "finger_sigma_mm",
        max: 50.0,
        unit: "mm",
        set: |e, v| e.finger_sigma_m = v * 1e-3,
    },
    ErrorKey {
        name: "object_sigma_mm",
        max: 50.0,
        unit: "mm",
        set: |e, v| e.object_sigma_m = v * 1e-3,
    },
    ErrorKey {
        name: "object_sigma_deg",
        max: 45.0,
        unit: "deg",
        set: |e, v| e.object_sigma_rad = v.to_radians(),
    },
    ErrorKey {
        name: "camera_sigma_mm",
        max: 50.0,
        unit: "mm",
        set: |e, v| e.camera_sigma_m = v * 1e-3,
    },
    ErrorKey {
        name: "camera_sigma_deg",
        max: 45.0,
        unit: "deg",
        set: |e, v| e.camera_sigma_rad = v.to_radians(),
    },
];

/// The names `errors=` accepts, in the order of the scene's `[errors]` section.
pub fn error_key_names() -> Vec<&'static str> {
    ERROR_KEYS.iter().map(|k| k.name).collect()
}

/// The scene's error model with the keys of `errors` overriding its `[errors]` (keys not
/// given keep the scene's value). Units are the scene file's: mm and degrees.
pub fn error_model(model: &Model, errors: Option<&Bound<'_, PyAny>>) -> PyResult<ErrorModel> {
    let mut out = model.errors;
    let Some(errors) = errors.filter(|e| !e.is_none()) else {
        return Ok(out);
    };
    let dict = errors.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "errors: must be a dict such as {{\"finger_sigma_mm\": 3.0}}, got {}",
            type_name(errors)
        ))
    })?;
    for (k, v) in dict.iter() {
        if !k.is_instance_of::<PyString>() {
            return Err(PyTypeError::new_err("errors: keys must be strings"));
        }
        let name: String = k.extract()?;
        let Some(key) = ERROR_KEYS.iter().find(|e| e.name == name) else {
            return Err(PyValueError::new_err(format!(
                "errors: unknown key {name:?}; accepted: {}",
                error_key_names().join(", ")
            )));
        };
        let value: f64 = if v.is_instance_of::<pyo3::types::PyBool>() {
            None
        } else {
            v.extract().ok()
        }
        .ok_or_else(|| {
            PyTypeError::new_err(format!(
                "errors.{name}: must be a number, got {}",
                type_name(&v)
            ))
        })?;
        if !(value.is_finite() && (0.0..=key.max).contains(&value)) {
            return Err(PyValueError::new_err(range_refusal(
                &name, value, key.max, key.unit,
            )));
        }
        (key.set)(&mut out, value);
    }
    Ok(out)
}

/// The run of one trial: the scene's with these overrides.
pub fn run_config(
    model: &Model,
    seed_arg: Option<&Bound<'_, PyAny>>,
    loop_arg: Option<&str>,
    errors: Option<&Bound<'_, PyAny>>,
) -> PyResult<RunConfig> {
    let run = RunConfig::of(model)
        .with_seed(seed(model, seed_arg)?)
        .with_loop(loop_mode(model, loop_arg)?);
    Ok(RunConfig {
        errors: error_model(model, errors)?,
        ..run
    })
}

/// The scene loader's refusal of an `[errors]` value, without the file name
/// (`src/model/check.rs`, `Check::bounded` and `num`, which are crate-private):
/// `` `errors.finger_sigma_mm`: must lie in [0, 50] mm, got 60 ``.
fn range_refusal(name: &str, value: f64, max: f64, unit: &str) -> String {
    let range = format!("[0, {}] {unit}", num(max));
    let reason = if value.is_finite() {
        format!("must lie in {range}, got {}", num(value))
    } else {
        format!("must be a finite number in {range}, got {value}")
    };
    format!("`errors.{name}`: {reason}")
}

/// A number as the loader's messages print it: plain when readable, scientific when very
/// large or small.
fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

//! Small validators that turn a bad number into a [`ModelError::Invalid`] naming the file,
//! the dotted key, the value, the unit and the accepted range.
//!
//! Every numeric key of a scene or asset has a range of physically meaningful values,
//! not only "finite" or "positive": a 1e300 kg object or a 1e9 s hold parsed, ran, and
//! reported an outcome that meant nothing (or never finished).

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use super::ModelError;

/// One accepted range as the loader checks it: recorded while [`recording`] runs, so the
/// scene reference (`sim --print-scene`) states exactly what validation enforces.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AcceptedRange {
    /// The file the key was read from (`None`: a section of the scene file validated
    /// outside [`Check`], e.g. `[camera]`).
    pub file: Option<PathBuf>,
    /// Dotted key, element suffixes (`[0]`) removed.
    pub key: String,
    /// The accepted values in words, e.g. `[1e-05, 0.02] s`.
    pub accepted: String,
}

thread_local! {
    static RECORDED: RefCell<Option<Vec<AcceptedRange>>> = const { RefCell::new(None) };
}

/// Runs `f` (a load) and returns what it produced together with every range checked
/// during it, in the order checked.
pub(crate) fn recording<T>(f: impl FnOnce() -> T) -> (T, Vec<AcceptedRange>) {
    let outer = RECORDED.with(|r| r.borrow_mut().replace(Vec::new()));
    let out = f();
    let got = RECORDED.with(|r| std::mem::replace(&mut *r.borrow_mut(), outer));
    (out, got.unwrap_or_default())
}

/// Records that `key` (dotted, from the scene's root) accepts `accepted`, when a
/// [`recording`] runs; otherwise does nothing (the closures are not called).
pub(crate) fn note(
    file: Option<&Path>,
    key: impl FnOnce() -> String,
    accepted: impl FnOnce() -> String,
) {
    RECORDED.with(|r| {
        if let Some(v) = r.borrow_mut().as_mut() {
            let key = strip_index(&key());
            let file = file.map(Path::to_path_buf);
            if !v.iter().any(|a| a.key == key && a.file == file) {
                v.push(AcceptedRange {
                    file,
                    key,
                    accepted: accepted(),
                });
            }
        }
    });
}

/// `a.b[2].c[0]` → `a.b.c`: one entry per key, whatever element was checked.
fn strip_index(key: &str) -> String {
    let mut out = String::with_capacity(key.len());
    let mut depth = 0;
    for ch in key.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => out.push(ch),
            _ => {}
        }
    }
    out
}

/// Validation context: the file being validated and a key prefix.
pub(crate) struct Check<'a> {
    pub path: &'a Path,
    pub prefix: String,
}

/// A number for a message: plain when readable, scientific when very large or small.
pub(crate) fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `" mm"` for a unit, nothing for a pure number.
fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

impl<'a> Check<'a> {
    pub fn new(path: &'a Path, prefix: &str) -> Self {
        Self {
            path,
            prefix: prefix.to_string(),
        }
    }

    pub fn key(&self, name: &str) -> String {
        if self.prefix.is_empty() {
            name.to_string()
        } else {
            format!("{}.{}", self.prefix, name)
        }
    }

    pub fn err(&self, name: &str, reason: impl Into<String>) -> ModelError {
        ModelError::invalid(self.path, self.key(name), reason)
    }

    fn bounded(
        &self,
        name: &str,
        v: f64,
        lo: f64,
        lo_open: bool,
        hi: f64,
        unit: &str,
    ) -> Result<f64, ModelError> {
        let range = || {
            format!(
                "{}{}, {}]{}",
                if lo_open { "(" } else { "[" },
                num(lo),
                num(hi),
                unit_suffix(unit)
            )
        };
        note(Some(self.path), || self.key(name), range);
        let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            return Ok(v);
        }
        let range = range();
        let reason = if v.is_finite() {
            format!("must lie in {range}, got {}", num(v))
        } else {
            format!("must be a finite number in {range}, got {v}")
        };
        Err(self.err(name, reason))
    }

    /// `v` in the closed interval [lo, hi] (in `unit`).
    pub fn range(
        &self,
        name: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, ModelError> {
        self.bounded(name, v, lo, false, hi, unit)
    }

    /// `v` in (lo, hi] (in `unit`): a quantity that must not vanish.
    pub fn above(
        &self,
        name: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, ModelError> {
        self.bounded(name, v, lo, true, hi, unit)
    }

    /// Each element of `v` in [lo, hi] (in `unit`); the key names the element.
    pub fn pair(
        &self,
        name: &str,
        v: [f64; 2],
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<[f64; 2], ModelError> {
        note(
            Some(self.path),
            || self.key(name),
            || format!("each in [{}, {}]{}", num(lo), num(hi), unit_suffix(unit)),
        );
        for (i, &x) in v.iter().enumerate() {
            self.range(&format!("{name}[{i}]"), x, lo, hi, unit)?;
        }
        Ok(v)
    }

    /// An integer count in [lo, hi].
    pub fn count(&self, name: &str, v: usize, lo: usize, hi: usize) -> Result<usize, ModelError> {
        note(
            Some(self.path),
            || self.key(name),
            || format!("integer in [{lo}, {hi}]"),
        );
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(name, format!("must lie in [{lo}, {hi}], got {v}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_give_value_unit_and_range() {
        let c = Check::new(Path::new("s.toml"), "object");
        let e = c.above("mass_kg", 1e300, 0.0, 50.0, "kg").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: `object.mass_kg`: must lie in (0, 50] kg, got 1e300"
        );
        let e = c.range("x", f64::NAN, -1.0, 1.0, "").unwrap_err();
        assert!(
            e.to_string().contains("finite number in [-1, 1], got NaN"),
            "{e}"
        );
        assert_eq!(c.range("x", 1.0, 1.0, 1.0, "").unwrap(), 1.0);
        assert!(c.above("x", 0.0, 0.0, 1.0, "").is_err());
    }
}

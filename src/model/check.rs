//! Small validators that turn a bad number into a [`ModelError::Invalid`] naming file and key.

use std::path::Path;

use super::ModelError;

/// Validation context: the file being validated and a key prefix.
pub(crate) struct Check<'a> {
    pub path: &'a Path,
    pub prefix: String,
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

    pub fn finite(&self, name: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(name, format!("must be a finite number, got {v}")))
        }
    }

    pub fn positive(&self, name: &str, v: f64) -> Result<f64, ModelError> {
        self.finite(name, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(name, format!("must be > 0, got {v}")))
        }
    }

    pub fn non_negative(&self, name: &str, v: f64) -> Result<f64, ModelError> {
        self.finite(name, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(name, format!("must be >= 0, got {v}")))
        }
    }

    pub fn range(&self, name: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ModelError> {
        self.finite(name, v)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(name, format!("must lie in [{lo}, {hi}], got {v}")))
        }
    }

    pub fn finite2(&self, name: &str, v: [f64; 2]) -> Result<[f64; 2], ModelError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(v)
        } else {
            Err(self.err(name, format!("must be two finite numbers, got {v:?}")))
        }
    }
}

//! Errors raised while loading and validating scenes and assets.

use std::path::PathBuf;

use thiserror::Error;

use crate::geometry::PolygonError;

/// A scene or asset file that cannot become a [`crate::model::Model`].
///
/// Every variant names the file; validation errors also name the key and the reason.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The file could not be read: missing, not a regular file, too large, not UTF-8.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (the read is refused before opening anything but a regular file of at
        /// most [`crate::fsio::MAX_TOML_BYTES`]).
        cause: crate::fsio::ReadError,
    },
    /// The file is not valid TOML, or a key is unknown, missing or of the wrong type.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending text (0 when the parser gave no position).
        line: usize,
        /// 1-based column of the offending text (0 when the parser gave no position).
        column: usize,
        /// The parser's message (names the key for unknown or missing keys).
        message: String,
    },
    /// A value parsed but is out of range or inconsistent.
    #[error("{path}: `{key}`: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key of the offending value, for example `trial.dt_s`.
        key: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// An object asset's vertex list is not a valid simple polygon.
    #[error("{path}: `{key}`: invalid polygon: {cause}")]
    Polygon {
        /// The asset file.
        path: PathBuf,
        /// The key holding the vertices.
        key: String,
        /// What is wrong with the polygon.
        cause: PolygonError,
    },
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(
        path: &std::path::Path,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Says that the file was read as the `role` asset that `key` of `scene` names: a
    /// scene given where an object asset belongs otherwise reads as a bare "unknown
    /// field" in the wrong file.
    pub(crate) fn read_as_asset(self, role: &str, scene: &std::path::Path, key: &str) -> Self {
        match self {
            Self::Parse {
                path,
                line,
                column,
                message,
            } => Self::Parse {
                message: format!(
                    "while reading {role} asset {} (named by `{key}` in {}): {message}",
                    path.display(),
                    scene.display()
                ),
                path,
                line,
                column,
            },
            other => other,
        }
    }

    /// Converts a TOML error into [`ModelError::Parse`] with line and column.
    pub(crate) fn from_toml(path: &std::path::Path, text: &str, err: &toml::de::Error) -> Self {
        let (line, column) = err
            .span()
            .map(|span| line_column(text, span.start))
            .unwrap_or((0, 0));
        let mut message = err.message().trim().to_string();
        // The parser names unknown and missing keys, not the key of a value of the wrong
        // type or length: recover it from the text at the value.
        if let Some(key) = err.span().and_then(|span| key_at(text, span.start))
            && !message.contains(&format!("`{}`", key.rsplit('.').next().unwrap_or(&key)))
        {
            message = format!("`{key}`: {message}");
        }
        Self::Parse {
            path: path.to_path_buf(),
            line,
            column,
            message,
        }
    }
}

/// The dotted key whose value starts at `offset`, when the value is on the key's line:
/// the last `key =` before it on that line (inside inline tables too), prefixed with the
/// last `[table]` header above it.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let before = text.get(..offset)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let prefix = &before[line_start..];
    let eq = prefix.rfind('=')?;
    // What follows the `=` up to the value may only be whitespace and array openers.
    if !prefix[eq + 1..]
        .chars()
        .all(|c| c.is_whitespace() || c == '[')
    {
        return None;
    }
    let head = prefix[..eq].trim_end();
    let start = head
        .rfind(|c: char| c == '{' || c == ',' || c.is_whitespace())
        .map_or(0, |i| i + 1);
    let key = head[start..].trim_matches('"');
    let is_key = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !is_key {
        return None;
    }
    // Inside an inline table (`contacts = [{ normal = ... }]`): the line's first key too.
    let key = match head[..start].find('=') {
        Some(e) if head[..start].contains('{') => {
            let outer = head[..e].trim().trim_matches('"');
            format!("{outer}.{key}")
        }
        _ => key.to_string(),
    };
    let table = before[..line_start].lines().rev().find_map(|l| {
        let l = l.trim();
        l.starts_with('[').then(|| {
            l.trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string()
        })
    });
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key,
    })
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, column)
}

/// Reads a whole scene or asset file (a regular file of at most
/// [`crate::fsio::MAX_TOML_BYTES`]), mapping the error to [`ModelError::Io`].
pub(crate) fn read_file(path: &std::path::Path) -> Result<String, ModelError> {
    crate::fsio::read_text_capped(path, crate::fsio::MAX_TOML_BYTES).map_err(|cause| {
        ModelError::Io {
            path: path.to_path_buf(),
            cause,
        }
    })
}

/// Parses TOML text into `T`, reporting position and key on failure.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    text: &str,
) -> Result<T, ModelError> {
    toml::from_str(text).map_err(|e| ModelError::from_toml(path, text, &e))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_key_of_a_value_is_recovered() {
        let t = "name = \"x\"\n[object]\nposition_mm = [1, 2, 3]\n";
        let at = t.find("[1").unwrap();
        assert_eq!(super::key_at(t, at).as_deref(), Some("object.position_mm"));
        let t = "[grasp]\ncontacts = [{point_mm = [3, 3], normal = [0, 1, 2]}]\n";
        let at = t.find("[0, 1").unwrap();
        assert_eq!(
            super::key_at(t, at).as_deref(),
            Some("grasp.contacts.normal")
        );
        assert_eq!(super::key_at("a = 1\n", 0), None);
    }

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(super::line_column("ab\ncd", 0), (1, 1));
        assert_eq!(super::line_column("ab\ncd", 4), (2, 2));
    }
}

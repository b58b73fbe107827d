//! Object assets: planar polygons given as vertex lists in millimetres.
//!
//! ```toml
//! name = "box"
//! vertices_mm = [[-25, -20], [25, -20], [25, 20], [-25, 20]]
//! ```
//! Vertices may be given in either orientation; they are stored counter-clockwise.
//! The asset frame is the object's body frame.
//!
//! Or as a PNG silhouette with its scale, turned into a polygon by the same vision code
//! that reads camera frames (centred on its area centroid, image up = +y):
//! ```toml
//! name = "l_shape_from_image"
//! image = "../images/l_shape.png"   # relative to this file
//! mm_per_px = 0.25
//! ```

use std::path::{Path, PathBuf};

use nalgebra::Point2;
use serde::Deserialize;

use super::{ModelError, error};
use crate::geometry::Polygon;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectAssetFile {
    name: String,
    #[serde(default)]
    description: String,
    vertices_mm: Option<Vec<[f64; 2]>>,
    image: Option<String>,
    mm_per_px: Option<f64>,
}

/// A loaded object asset: its polygon in metres in the body frame.
#[derive(Debug, Clone)]
pub struct ObjectAsset {
    /// Short name, for reports.
    pub name: String,
    /// Free text from the asset.
    pub description: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The validated polygon, counter-clockwise, metres, body frame.
    pub polygon: Polygon,
}

impl ObjectAsset {
    /// Loads and validates an object asset file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = error::read_file(path)?;
        Self::parse(path, &text)
    }

    /// Parses an object asset from text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ModelError> {
        let file: ObjectAssetFile = error::parse_toml(path, text)?;
        let polygon = match (&file.vertices_mm, &file.image, file.mm_per_px) {
            (Some(v), None, None) => {
                let vertices = v
                    .iter()
                    .map(|v| Point2::new(v[0] * 1e-3, v[1] * 1e-3))
                    .collect();
                Polygon::new(vertices).map_err(|cause| ModelError::Polygon {
                    path: path.to_path_buf(),
                    key: "vertices_mm".into(),
                    cause,
                })?
            }
            (None, Some(image), Some(scale)) => {
                let dir = path.parent().unwrap_or(Path::new("."));
                crate::vision::polygon_from_png(dir.join(image), scale)
                    .map_err(|e| ModelError::invalid(path, "image", e.to_string()))?
            }
            (None, Some(_), None) => {
                return Err(ModelError::invalid(
                    path,
                    "mm_per_px",
                    "an image asset needs its scale in mm per pixel",
                ));
            }
            _ => {
                return Err(ModelError::invalid(
                    path,
                    "vertices_mm",
                    "give either `vertices_mm` or `image` with `mm_per_px`",
                ));
            }
        };
        Ok(Self {
            name: file.name,
            description: file.description,
            path: path.to_path_buf(),
            polygon,
        })
    }
}

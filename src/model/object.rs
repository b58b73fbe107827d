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
//! A silhouette with holes becomes its outer boundary (the filled outline): a grasp from
//! outside touches only the outer boundary, so the holes do not change where fingertips
//! can touch; the mass distribution is the filled outline's. The asset says so in
//! [`ObjectAsset::holes_ignored`] and [`ObjectAsset::notes`].
//!
//! Any outline `Polygon::new` accepts is decomposed into the convex pieces the physics
//! builds at load time ([`crate::geometry::Polygon::convex_decomposition`], kept with the
//! polygon so a world per trial does not redo it); when that changes the outline beyond
//! `f32` rounding (simplification within 1 µm, pieces too thin for `f32` dropped), a note
//! says so with the area error.

use std::path::{Path, PathBuf};

use nalgebra::Point2;
use serde::Deserialize;

use super::check::{Check, num};
use super::{ModelError, error};
use crate::geometry::Polygon;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectAssetFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default, deserialize_with = "crate::strict::option_vec_of_arrays")]
    vertices_mm: Option<Vec<[f64; 2]>>,
    image: Option<String>,
    mm_per_px: Option<f64>,
}

/// The most vertices an outline may have: the corpus's smooth outlines have up to 5000,
/// and validating and decomposing 100 000 took 21 s before every trial failed on a
/// degenerate piece.
pub const MAX_VERTICES: usize = 20_000;

/// Vertex coordinates lie within this distance of the asset origin on each axis, mm.
pub const MAX_COORDINATE_MM: f64 = 1000.0;

/// The outline's extent (the longer side of its bounding box) lies in this range, mm: below
/// it no fingertip (millimetres) and no camera pixel (0.625 mm) resolves the object, above
/// it no hand of the testbed (a 95 mm reach) spans it.
pub const EXTENT_MM: (f64, f64) = (1.0, 1000.0);

/// Accepted silhouette scales, mm per pixel.
pub const MM_PER_PX: (f64, f64) = (1e-3, 10.0);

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
    /// Holes of an image silhouette left out of the polygon (it is the outer boundary,
    /// filled); 0 for vertex assets.
    pub holes_ignored: usize,
    /// What loading changed or left out, one line each, for a person (no file names):
    /// holes ignored, and the collider decomposition's note when it changed the outline
    /// (see [`crate::geometry::ConvexDecomposition::note`]). Empty for a clean outline.
    pub notes: Vec<String>,
}

impl ObjectAsset {
    /// Loads and validates an object asset file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = error::read_file(path)?;
        Self::parse(path, &text)
    }

    /// An asset from a polygon already in hand (no holes); decomposes it and fills the
    /// notes as loading does.
    pub fn from_polygon(
        name: String,
        description: String,
        path: PathBuf,
        polygon: Polygon,
    ) -> Self {
        Self::with_notes(name, description, path, polygon, 0, 0.0)
    }

    fn with_notes(
        name: String,
        description: String,
        path: PathBuf,
        polygon: Polygon,
        holes_ignored: usize,
        holes_area_m2: f64,
    ) -> Self {
        let mut notes = Vec::new();
        if holes_ignored > 0 {
            notes.push(format!(
                "silhouette: {holes_ignored} hole(s) ignored ({:.1} mm² in all): the object is \
                 the outer boundary, filled (a grasp from outside never touches a hole; mass \
                 and centre of mass are the filled outline's)",
                holes_area_m2 * 1e6
            ));
        }
        // Decompose now (cached in the polygon), so trials only build from it.
        if let Some(note) = polygon.convex_decomposition().note() {
            notes.push(note);
        }
        Self {
            name,
            description,
            path,
            polygon,
            holes_ignored,
            notes,
        }
    }

    /// Parses an object asset from text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ModelError> {
        let file: ObjectAssetFile = error::parse_toml(path, text)?;
        let mut holes = (0, 0.0);
        let polygon = match (&file.vertices_mm, &file.image, file.mm_per_px) {
            (Some(v), None, None) => {
                let c = Check::new(path, "");
                if v.len() > MAX_VERTICES {
                    return Err(c.err(
                        "vertices_mm",
                        format!(
                            "has {} vertices, more than the {MAX_VERTICES} accepted; simplify the outline",
                            v.len()
                        ),
                    ));
                }
                for (i, p) in v.iter().enumerate() {
                    c.pair(
                        &format!("vertices_mm[{i}]"),
                        *p,
                        -MAX_COORDINATE_MM,
                        MAX_COORDINATE_MM,
                        "mm",
                    )?;
                }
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
                let c = Check::new(path, "");
                c.range("mm_per_px", scale, MM_PER_PX.0, MM_PER_PX.1, "mm/px")?;
                let dir = path.parent().unwrap_or(Path::new("."));
                let s = crate::vision::asset::silhouette_from_png(dir.join(image), scale)
                    .map_err(|e| ModelError::invalid(path, "image", e.to_string()))?;
                holes = (s.holes_ignored, s.holes_area_m2);
                s.polygon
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
        let key = if file.image.is_some() {
            "image"
        } else {
            "vertices_mm"
        };
        check_extent(path, key, &polygon)?;
        Ok(Self::with_notes(
            file.name,
            file.description,
            path.to_path_buf(),
            polygon,
            holes.0,
            holes.1,
        ))
    }
}

/// The outline's size must be one a fingertip can grasp and a camera can see (see
/// [`EXTENT_MM`]).
fn check_extent(path: &Path, key: &str, polygon: &Polygon) -> Result<(), ModelError> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in polygon.vertices() {
        lo = [lo[0].min(v.x), lo[1].min(v.y)];
        hi = [hi[0].max(v.x), hi[1].max(v.y)];
    }
    let extent_mm = (hi[0] - lo[0]).max(hi[1] - lo[1]) * 1e3;
    if (EXTENT_MM.0..=EXTENT_MM.1).contains(&extent_mm) {
        Ok(())
    } else {
        Err(ModelError::invalid(
            path,
            key,
            format!(
                "the outline is {} mm across; it must lie in [{}, {}] mm",
                num(extent_mm),
                EXTENT_MM.0,
                EXTENT_MM.1
            ),
        ))
    }
}

//! Object outlines from image silhouettes, through the same vision code as camera frames.
//!
//! # Frame of the returned polygon
//! Metres, origin at the silhouette's area centroid (so the polygon is ready to
//! be a body's local shape), `x` along image columns and `y` *up* the image
//! (rows reversed), counter-clockwise.
//!
//! # Reading the image
//! If the image has an alpha channel that is not fully opaque, alpha is the
//! silhouette (opaque = object). Otherwise the luma is thresholded with Otsu
//! and the object is the class that does not dominate the image border (so
//! dark-on-light and light-on-dark both work).
//!
//! # Holes
//! [`silhouette_from_png`] (what object assets use) takes the silhouette's *outer
//! boundary* and counts the holes inside it in [`Silhouette::holes_ignored`]: the object
//! becomes the filled outline. A grasp from outside touches only the outer boundary, so
//! holes do not change where fingertips can touch or the contact normals; they do change
//! the mass distribution, which is then that of the filled outline (mass and centre of
//! mass of the polygon; the hole area is reported so a caller can judge). The strict
//! [`polygon_from_png`] and [`polygon_from_silhouette`] still refuse holes.

use std::path::Path;

use image::{DynamicImage, GrayImage};
use nalgebra::{Point2, Vector2};
use thiserror::Error;

use super::features::{Extractor, Polarity, VisionError, VisionParams};
use super::threshold::{histogram, otsu};
use crate::camera::PixelMapping;
use crate::geometry::{Polygon, PolygonError};

/// The widest or tallest silhouette image accepted, pixels.
pub const MAX_IMAGE_SIDE_PX: u32 = 4096;

/// The most pixels a silhouette image may have (2048 x 2048): vision holds several planes
/// of the image, and a 4000 x 4000 one took 14 s and 870 MB; the corpus's silhouettes
/// are a few hundred pixels across.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 22;

/// The most bytes the decoder may allocate for one silhouette image.
const MAX_DECODE_ALLOC_BYTES: u64 = 256 * 1024 * 1024;

/// Why a silhouette image did not give a polygon.
#[derive(Debug, Error)]
pub enum AssetError {
    /// The file could not be read: missing, not a regular file, or larger than
    /// [`crate::fsio::MAX_IMAGE_FILE_BYTES`].
    #[error("cannot read image {path}: {cause}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        cause: crate::fsio::ReadError,
    },
    /// The image's header gives dimensions beyond the caps (checked before decoding).
    #[error(
        "image {path} is {width}x{height} px; at most {MAX_IMAGE_SIDE_PX} px a side and \
         {MAX_IMAGE_PIXELS} px in all are accepted"
    )]
    TooLarge {
        /// The file.
        path: String,
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
    },
    /// The file could not be read or decoded.
    #[error("cannot read image {path}: {source}")]
    Image {
        /// The file.
        path: String,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// The scale is not a positive finite number.
    #[error("mm_per_px must be positive and finite, got {0}")]
    InvalidScale(f64),
    /// Vision found no usable object.
    #[error(transparent)]
    Vision(#[from] VisionError),
    /// The silhouette touches the image border, so its outline is unknown there.
    #[error("the silhouette touches the image border: the object is cut")]
    CutByBorder,
    /// The silhouette has holes, which a simple polygon cannot represent (only from the
    /// strict [`polygon_from_png`] and [`polygon_from_silhouette`]; object assets take
    /// the outer boundary and note the holes).
    #[error("the silhouette has {count} hole(s); a simple polygon cannot represent them")]
    HasHoles {
        /// Number of holes.
        count: usize,
    },
    /// Several separate silhouettes: which one is the object is ambiguous.
    #[error("the image holds {count} separate silhouettes; expected one")]
    SeveralBlobs {
        /// Number of silhouettes (at least the minimum blob area).
        count: usize,
    },
    /// The extracted vertices are not a valid simple polygon.
    #[error("the extracted outline is not a valid polygon: {0}")]
    Polygon(#[from] PolygonError),
}

/// An object outline read from a silhouette: its outer boundary, and what was left out.
#[derive(Debug, Clone)]
pub struct Silhouette {
    /// The outer boundary (metres, centred on its own area centroid, counter-clockwise).
    pub polygon: Polygon,
    /// Holes inside the outer boundary (at least the vision's `min_hole_area_px`), left
    /// out: the polygon is the filled outline.
    pub holes_ignored: usize,
    /// Their total area (pixel count × pixel area), m².
    pub holes_area_m2: f64,
}

/// Loads a PNG (or any format the image crate reads) silhouette at `mm_per_px`.
///
/// Refuses a silhouette with holes ([`AssetError::HasHoles`]); [`silhouette_from_png`]
/// takes its outer boundary instead.
pub fn polygon_from_png(path: impl AsRef<Path>, mm_per_px: f64) -> Result<Polygon, AssetError> {
    polygon_from_silhouette(&read_grey(path.as_ref())?, mm_per_px)
}

/// Loads a silhouette image at `mm_per_px` as its outer boundary, counting the holes
/// inside it (see the module doc: a grasp from outside never touches them).
pub fn silhouette_from_png(
    path: impl AsRef<Path>,
    mm_per_px: f64,
) -> Result<Silhouette, AssetError> {
    silhouette_from_grey(&read_grey(path.as_ref())?, mm_per_px)
}

/// The same as [`silhouette_from_png`] from the file's bytes; `name` stands for the file
/// in errors. The dimensions are checked from the header before anything is decoded.
pub fn silhouette_from_png_bytes(
    bytes: &[u8],
    name: &str,
    mm_per_px: f64,
) -> Result<Silhouette, AssetError> {
    silhouette_from_grey(&decode_grey(bytes, name)?, mm_per_px)
}

fn read_grey(path: &Path) -> Result<GrayImage, AssetError> {
    let name = path.display().to_string();
    let bytes =
        crate::fsio::read_capped(path, crate::fsio::MAX_IMAGE_FILE_BYTES).map_err(|cause| {
            AssetError::Read {
                path: name.clone(),
                cause,
            }
        })?;
    decode_grey(&bytes, &name)
}

/// Decodes an image held in memory, refusing oversized ones from their header.
fn decode_grey(bytes: &[u8], name: &str) -> Result<GrayImage, AssetError> {
    let image_err = |source: image::ImageError| AssetError::Image {
        path: name.to_string(),
        source,
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| image_err(image::ImageError::IoError(e)))
    };
    // The header alone: a 96 kB PNG can claim 20000 x 20000 pixels.
    let (width, height) = reader()?.into_dimensions().map_err(image_err)?;
    if width > MAX_IMAGE_SIDE_PX
        || height > MAX_IMAGE_SIDE_PX
        || u64::from(width) * u64::from(height) > MAX_IMAGE_PIXELS
    {
        return Err(AssetError::TooLarge {
            path: name.to_string(),
            width,
            height,
        });
    }
    let mut r = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE_PX);
    limits.max_image_height = Some(MAX_IMAGE_SIDE_PX);
    limits.max_alloc = Some(MAX_DECODE_ALLOC_BYTES);
    r.limits(limits);
    let img = r.decode().map_err(image_err)?;
    Ok(silhouette_grey(&img))
}

/// The grey image vision should read: alpha if it carries the silhouette, else luma.
fn silhouette_grey(img: &DynamicImage) -> GrayImage {
    if img.color().has_alpha() {
        let la = img.to_luma_alpha8();
        if la.pixels().any(|p| p.0[1] < 255) {
            let (w, h) = la.dimensions();
            return GrayImage::from_fn(w, h, |x, y| image::Luma([la.get_pixel(x, y).0[1]]));
        }
    }
    img.to_luma8()
}

/// A polygon (metres, centred on its centroid) from a grey silhouette image; refuses
/// holes ([`AssetError::HasHoles`]).
pub fn polygon_from_silhouette(img: &GrayImage, mm_per_px: f64) -> Result<Polygon, AssetError> {
    let s = silhouette_from_grey(img, mm_per_px)?;
    if s.holes_ignored > 0 {
        return Err(AssetError::HasHoles {
            count: s.holes_ignored,
        });
    }
    Ok(s.polygon)
}

/// The outer boundary of a grey silhouette image (metres, centred on its centroid), with
/// the holes inside it counted and left out.
pub fn silhouette_from_grey(img: &GrayImage, mm_per_px: f64) -> Result<Silhouette, AssetError> {
    if !(mm_per_px.is_finite() && mm_per_px > 0.0) {
        return Err(AssetError::InvalidScale(mm_per_px));
    }
    let (w, h) = img.dimensions();
    let polarity = border_polarity(img);
    let params = VisionParams {
        polarity,
        ..VisionParams::default()
    };
    let mapping = PixelMapping::new(w, h, mm_per_px * 1e-3, Point2::origin(), 0.0);
    let v = Extractor::new().extract(img, &mapping, &params)?;
    if v.notes.partial {
        return Err(AssetError::CutByBorder);
    }
    if !v.notes.other_blobs.is_empty() {
        return Err(AssetError::SeveralBlobs {
            count: v.notes.other_blobs.len() + 1,
        });
    }
    let poly = v.polygon_world()?;
    let c = poly.centroid();
    let px_area_m2 = (mm_per_px * 1e-3) * (mm_per_px * 1e-3);
    Ok(Silhouette {
        polygon: poly.transformed(0.0, -Vector2::new(c.x, c.y)),
        holes_ignored: v.notes.holes.len(),
        holes_area_m2: v.notes.holes.iter().map(|h| h.area_px as f64).sum::<f64>() * px_area_m2,
    })
}

/// The object is the class that does not dominate the border: if the border is
/// mostly above Otsu's threshold, the object is dark.
fn border_polarity(img: &GrayImage) -> Polarity {
    let mut hist = [0u32; 256];
    histogram(img.as_raw(), &mut hist);
    let Some(s) = otsu(&hist) else {
        return Polarity::BrightObject;
    };
    let (w, h) = img.dimensions();
    let mut above = 0u64;
    let mut total = 0u64;
    for (x, y, p) in img.enumerate_pixels() {
        if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
            total += 1;
            above += u64::from(p.0[0] > s.threshold);
        }
    }
    if 2 * above > total {
        Polarity::DarkObject
    } else {
        Polarity::BrightObject
    }
}

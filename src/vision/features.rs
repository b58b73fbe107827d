//! Visual features V = {vlist, slist, llist, com} (seed eq. 4) from one grey frame.
//!
//! Pipeline: histogram → threshold (Otsu or fixed) → run-based connected
//! components → largest blob → outer crack contour → sub-pixel edge points →
//! polygonal approximation (split-and-merge or Douglas–Peucker) → least-squares
//! line per segment, vertex = intersection of adjacent lines → per-segment
//! parameters relative to the centre of mass. Every quantity is given in pixels
//! and, through a [`PixelMapping`], in world metres.
//!
//! # Odd frames
//! - no foreground (blank frame, or a histogram without two separable modes,
//!   or only specks below `min_blob_area_px`): `Err(VisionError::NoObject)`;
//! - object cut by the frame border: features of the visible part, with
//!   `notes.partial = true`, `notes.cut_sides` listing the sides, and the
//!   segments lying along the border flagged `on_frame_border`;
//! - several blobs: the largest (ties: the first in raster order) is described,
//!   the others are listed in `notes.other_blobs`;
//! - holes in the chosen blob: listed in `notes.holes` and subtracted from the
//!   area and centre of mass; the polygon is the outer boundary only.

use image::GrayImage;
use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::approx::{ApproxMode, ApproxSettings, Approximator, Line};
use super::components::{BoundingBox, Components};
use super::contour::{ContourPoint, GreyView, Tracer};
use super::threshold::{Histogram, ThresholdStats, histogram, otsu, split_stats};
use crate::camera::PixelMapping;
use crate::geometry::{Polygon, PolygonError};

/// How the frame is split into object and background.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ThresholdMode {
    /// Otsu's threshold from the frame's histogram (default).
    #[default]
    Otsu,
    /// A fixed grey level: the background class is `0..=level` for bright objects.
    Fixed(u8),
}

/// Whether the object is brighter or darker than the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Polarity {
    /// Object above the threshold (the camera's default intensities).
    #[default]
    BrightObject,
    /// Object at or below the threshold.
    DarkObject,
}

/// Vision tunables.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionParams {
    /// Segmentation threshold.
    pub threshold: ThresholdMode,
    /// Object polarity.
    pub polarity: Polarity,
    /// Otsu only: the two classes' means must differ by at least this many grey
    /// levels, or Otsu's separability must reach [`Self::min_separability`];
    /// otherwise the frame is taken to hold no object (pure noise is split by
    /// Otsu too: its class means differ by about 1.6 σ, separability 0.64).
    pub min_contrast_grey: f64,
    /// Otsu only: separability above which a split is accepted whatever the contrast.
    pub min_separability: f64,
    /// Blobs smaller than this are specks (noise), not objects.
    pub min_blob_area_px: u32,
    /// Holes smaller than this are ignored (pepper noise).
    pub min_hole_area_px: u32,
    /// Breakpoint search.
    pub approx: ApproxMode,
    /// Largest distance of a contour point from its segment's line, pixels.
    pub tolerance_px: f64,
    /// Neighbouring segments turning by less than this are merged, degrees.
    pub min_turn_deg: f64,
    /// Segments shorter than this are absorbed into a neighbour: they are the
    /// rounded zone of one corner, not an edge, pixels. Edges this short are
    /// not resolved (3 px = 1.9 mm at the default pitch).
    pub min_segment_px: f64,
    /// Contour points closer than this to a vertex are left out of the line fits, pixels.
    pub corner_trim_px: f64,
    /// Least-squares lines and vertices at their intersections (else vertices
    /// are the breakpoints themselves).
    pub refine_vertices: bool,
}

impl Default for VisionParams {
    fn default() -> Self {
        Self {
            threshold: ThresholdMode::Otsu,
            polarity: Polarity::BrightObject,
            min_contrast_grey: 40.0,
            min_separability: 0.8,
            min_blob_area_px: 20,
            min_hole_area_px: 4,
            approx: ApproxMode::SplitMerge,
            tolerance_px: 1.0,
            min_turn_deg: 10.0,
            min_segment_px: 3.0,
            corner_trim_px: 2.5,
            refine_vertices: true,
        }
    }
}

impl VisionParams {
    /// Checks the tunables; the error names the field.
    pub fn validate(&self) -> Result<(), VisionError> {
        let bad =
            |field: &'static str, reason: String| VisionError::InvalidParams { field, reason };
        let note = |field: &'static str, accepted: String| {
            crate::model::note_range(|| format!("vision.{field}"), || accepted);
        };
        let positive = |field: &'static str, v: f64, hi: f64| {
            note(field, format!("(0, {hi}] px"));
            if v.is_finite() && v > 0.0 && v <= hi {
                Ok(())
            } else {
                Err(bad(field, format!("must lie in (0, {hi}], got {v}")))
            }
        };
        positive("tolerance_px", self.tolerance_px, 50.0)?;
        positive("corner_trim_px", self.corner_trim_px, 50.0)?;
        positive("min_segment_px", self.min_segment_px, 50.0)?;
        note("min_turn_deg", "[0, 90) deg".into());
        if !(self.min_turn_deg.is_finite() && (0.0..90.0).contains(&self.min_turn_deg)) {
            return Err(bad(
                "min_turn_deg",
                format!("must lie in [0, 90), got {}", self.min_turn_deg),
            ));
        }
        note("min_contrast_grey", "[0, 255] grey levels".into());
        if !(self.min_contrast_grey.is_finite() && (0.0..=255.0).contains(&self.min_contrast_grey))
        {
            return Err(bad(
                "min_contrast_grey",
                format!("must lie in [0, 255], got {}", self.min_contrast_grey),
            ));
        }
        note("min_separability", "[0, 1]".into());
        if !(self.min_separability.is_finite() && (0.0..=1.0).contains(&self.min_separability)) {
            return Err(bad(
                "min_separability",
                format!("must lie in [0, 1], got {}", self.min_separability),
            ));
        }
        // No frame (at most 2^22 px) holds a larger blob or hole.
        const MAX_AREA_PX: u32 = 1 << 22;
        note(
            "min_blob_area_px",
            format!("integer in [3, {MAX_AREA_PX}] px"),
        );
        note(
            "min_hole_area_px",
            format!("integer in [0, {MAX_AREA_PX}] px"),
        );
        if self.min_blob_area_px < 3 {
            return Err(bad(
                "min_blob_area_px",
                format!("must be at least 3, got {}", self.min_blob_area_px),
            ));
        }
        for (field, v) in [
            ("min_blob_area_px", self.min_blob_area_px),
            ("min_hole_area_px", self.min_hole_area_px),
        ] {
            if v > MAX_AREA_PX {
                return Err(bad(
                    field,
                    format!("must be at most {MAX_AREA_PX} px, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Why no features could be extracted.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum VisionError {
    /// Nothing in the frame looks like an object.
    #[error("no object in the frame: {reason}")]
    NoObject {
        /// What was found instead.
        reason: NoObjectReason,
    },
    /// The blob is too small or thin to give a polygon of three vertices.
    #[error("the object's contour ({points} points) does not give a polygon of 3 or more vertices")]
    DegenerateContour {
        /// Sub-pixel contour points found.
        points: usize,
    },
    /// A vision parameter is out of range.
    #[error("vision.{field}: {reason}")]
    InvalidParams {
        /// The offending field.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The frame is smaller than 3x3 pixels.
    #[error("frame of {width}x{height} px is too small")]
    FrameTooSmall {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
}

/// Why a frame was judged empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoObjectReason {
    /// Every pixel has the same grey level.
    UniformFrame {
        /// That level.
        level: u8,
    },
    /// Otsu's two classes are too close and too poorly separated to be object and table.
    NoContrast {
        /// Difference of the class means, grey levels.
        contrast_grey: f64,
        /// Otsu's separability.
        separability: f64,
    },
    /// The threshold leaves no foreground pixel.
    NoForeground {
        /// The threshold used.
        threshold: u8,
    },
    /// Only blobs below `min_blob_area_px` (specks).
    OnlySpecks {
        /// How many.
        count: usize,
        /// The largest one's area, px.
        largest_area_px: u64,
    },
}

impl std::fmt::Display for NoObjectReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UniformFrame { level } => write!(f, "uniform frame (grey level {level})"),
            Self::NoContrast {
                contrast_grey,
                separability,
            } => write!(
                f,
                "no bimodal histogram (class contrast {contrast_grey:.1} grey levels, separability {separability:.2})"
            ),
            Self::NoForeground { threshold } => {
                write!(f, "no foreground pixel at threshold {threshold}")
            }
            Self::OnlySpecks {
                count,
                largest_area_px,
            } => write!(
                f,
                "{count} speck(s), the largest {largest_area_px} px, below the minimum blob area"
            ),
        }
    }
}

/// A contour vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    /// Position, pixels.
    pub px: Point2<f64>,
    /// Position, world metres (through the mapping given to the extractor).
    pub world_m: Point2<f64>,
    /// Interior angle of the polygon at this vertex, radians (> π for reflex vertices).
    pub interior_angle_rad: f64,
}

/// A contour segment, from `vlist[i]` to `vlist[i + 1]` (cyclically).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index of the start vertex in `vlist`.
    pub start: usize,
    /// Index of the end vertex in `vlist`.
    pub end: usize,
    /// RMS distance of the segment's contour points from its fitted line, pixels.
    pub fit_rms_px: f64,
    /// Contour points used in the fit.
    pub fit_points: usize,
    /// Most of the segment's contour points lie on the frame border: the
    /// segment is where the object is cut by the frame, not a real edge.
    pub on_frame_border: bool,
}

/// Parameters of one segment relative to the centre of mass (llist entry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentParams {
    /// Length, pixels.
    pub length_px: f64,
    /// Length, metres.
    pub length_m: f64,
    /// Direction angle in pixel coordinates, `atan2(dv, du)` (rows down: a
    /// positive angle turns clockwise on screen), radians.
    pub orientation_px_rad: f64,
    /// Direction angle in the world, counter-clockwise from `+x`, radians.
    pub orientation_world_rad: f64,
    /// Unit normal pointing into the object, pixel frame.
    pub inward_normal_px: Vector2<f64>,
    /// Unit normal pointing into the object, world frame.
    pub inward_normal_world: Vector2<f64>,
    /// Signed distance from the segment's line to com, pixels: positive when com
    /// lies on the inward side (always so for convex objects).
    pub com_distance_px: f64,
    /// The same in metres.
    pub com_distance_m: f64,
}

/// Centre of mass of the object's silhouette (a uniform lamina).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreOfMass {
    /// Position, pixels.
    pub px: Point2<f64>,
    /// Position, world metres.
    pub world_m: Point2<f64>,
    /// Silhouette area (holes removed), px².
    pub area_px2: f64,
    /// Silhouette area, m².
    pub area_m2: f64,
}

/// A blob other than the one described.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlobSummary {
    /// Pixel count.
    pub area_px: u64,
    /// Centroid of its pixel centres, pixels.
    pub centroid_px: Point2<f64>,
    /// Bounding box.
    pub bbox: BoundingBox,
    /// It touches the frame border.
    pub partial: bool,
}

/// A hole in the described blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoleSummary {
    /// Pixel count.
    pub area_px: u64,
    /// Centroid of its pixel centres, pixels.
    pub centroid_px: Point2<f64>,
    /// Bounding box.
    pub bbox: BoundingBox,
}

/// Sides of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameSides {
    /// Column 0.
    pub left: bool,
    /// Last column.
    pub right: bool,
    /// Row 0.
    pub top: bool,
    /// Last row.
    pub bottom: bool,
}

/// What else the frame showed, and how it was read.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameNotes {
    /// Threshold used (background class `0..=threshold` for bright objects).
    pub threshold: u8,
    /// Mean grey level of the object class.
    pub object_level: f64,
    /// Mean grey level of the background class.
    pub background_level: f64,
    /// The object touches the frame border: the features describe its visible part only.
    pub partial: bool,
    /// Which sides cut it.
    pub cut_sides: FrameSides,
    /// Other blobs at least `min_blob_area_px` large, largest first.
    pub other_blobs: Vec<BlobSummary>,
    /// Blobs below `min_blob_area_px`, ignored.
    pub specks_ignored: usize,
    /// Holes in the object at least `min_hole_area_px` large.
    pub holes: Vec<HoleSummary>,
}

/// The visual features V = {vlist, slist, llist, com} of seed eq. (4), plus the contour.
///
/// Vertices run counter-clockwise in the world (the [`Polygon`] convention).
/// The frame shows the table as seen from above, so they also run
/// counter-clockwise on screen; in pixel coordinates (rows down) their
/// shoelace area is negative.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualFeatures {
    /// Vertices, in contour order.
    pub vlist: Vec<Vertex>,
    /// Segments: `slist[i]` joins `vlist[i]` and `vlist[(i + 1) % n]`.
    pub slist: Vec<Segment>,
    /// Per-segment parameters, `llist[i]` for `slist[i]`.
    pub llist: Vec<SegmentParams>,
    /// Centre of mass.
    pub com: CentreOfMass,
    /// Sub-pixel outer contour points, pixels, in the same order.
    pub contour_px: Vec<ContourPoint>,
    /// Odd-frame flags and everything else seen.
    pub notes: FrameNotes,
}

impl VisualFeatures {
    /// The vertices as a world polygon (metres, counter-clockwise).
    ///
    /// Fails if the outline self-intersects (possible for a badly cut or very
    /// noisy blob) or is degenerate.
    pub fn polygon_world(&self) -> Result<Polygon, PolygonError> {
        Polygon::new(self.vlist.iter().map(|v| v.world_m).collect())
    }
}

/// Feature extraction with buffers reused from frame to frame.
#[derive(Debug)]
pub struct Extractor {
    hist: Box<Histogram>,
    components: Components,
    mask: Vec<u8>,
    tracer: Tracer,
    contour: Vec<ContourPoint>,
    positions: Vec<Point2<f64>>,
    approx: Approximator,
    order: Vec<usize>,
}

impl Default for Extractor {
    fn default() -> Self {
        Self::new()
    }
}

impl Extractor {
    /// An extractor with empty buffers (they grow on the first frame).
    pub fn new() -> Self {
        Self {
            hist: Box::new([0; 256]),
            components: Components::default(),
            mask: Vec::new(),
            tracer: Tracer::default(),
            contour: Vec::new(),
            positions: Vec::new(),
            approx: Approximator::default(),
            order: Vec::new(),
        }
    }

    /// Extracts V from `frame`; world coordinates through `mapping`.
    pub fn extract(
        &mut self,
        frame: &GrayImage,
        mapping: &PixelMapping,
        params: &VisionParams,
    ) -> Result<VisualFeatures, VisionError> {
        params.validate()?;
        let (w, h) = frame.dimensions();
        if w < 3 || h < 3 {
            return Err(VisionError::FrameTooSmall {
                width: w,
                height: h,
            });
        }
        let pixels = frame.as_raw().as_slice();
        histogram(pixels, &mut self.hist);
        let stats = self.split(params)?;
        let bright = params.polarity == Polarity::BrightObject;
        let (level_object, level_background) = if bright {
            (stats.mean_high, stats.mean_low)
        } else {
            (stats.mean_low, stats.mean_high)
        };
        let mut lut = [false; 256];
        for (v, fg) in lut.iter_mut().enumerate() {
            *fg = (v > stats.threshold as usize) == bright;
        }
        self.components.label(pixels, w, h, stats.threshold, bright);
        let blobs = &self.components.blobs;
        if blobs.is_empty() {
            return Err(VisionError::NoObject {
                reason: NoObjectReason::NoForeground {
                    threshold: stats.threshold,
                },
            });
        }
        // Largest blob; ties go to the first in raster order.
        let chosen = (0..blobs.len())
            .reduce(|a, b| {
                if blobs[b].area_px > blobs[a].area_px {
                    b
                } else {
                    a
                }
            })
            .unwrap_or(0);
        let min_area = u64::from(params.min_blob_area_px);
        if blobs[chosen].area_px < min_area {
            return Err(VisionError::NoObject {
                reason: NoObjectReason::OnlySpecks {
                    count: blobs.len(),
                    largest_area_px: blobs[chosen].area_px,
                },
            });
        }
        let notes = self.notes(chosen, &stats, level_object, level_background, w, h, params);

        // Outer contour and its sub-pixel points.
        self.mask.resize((w * h) as usize, 0);
        self.components.paint_blob(chosen, w, &mut self.mask);
        let start = self.components.blob_start(chosen);
        let points_err = VisionError::DegenerateContour { points: 0 };
        self.tracer
            .trace(&self.mask, w, h, start)
            .map_err(|_| points_err.clone())?;
        let grey = GreyView {
            pixels,
            mask: &self.mask,
            fg_lut: &lut,
            w: w as i32,
            h: h as i32,
            level_object,
            level_background,
        };
        self.tracer.subpixel_points(&grey, &mut self.contour);
        self.positions.clear();
        self.positions.extend(self.contour.iter().map(|c| c.px));
        let degenerate = VisionError::DegenerateContour {
            points: self.contour.len(),
        };
        let settings = ApproxSettings {
            mode: params.approx,
            tolerance_px: params.tolerance_px,
            min_turn_rad: params.min_turn_deg.to_radians(),
            min_segment_px: params.min_segment_px,
            corner_trim_px: params.corner_trim_px,
            refine: params.refine_vertices,
        };
        if !self.approx.approximate(&self.positions, &settings) {
            return Err(degenerate);
        }

        // Centre of mass: the blob's binary image moments (holes excluded), with
        // the boundary pixels re-weighted by their grey-level coverage.
        let coverage_view = GreyView {
            pixels,
            mask: &[],
            fg_lut: &lut,
            w: w as i32,
            h: h as i32,
            level_object,
            level_background,
        };
        let (da, dmx, dmy) = self
            .tracer
            .coverage_correction(&coverage_view, &mut self.mask);
        let blob = &self.components.blobs[chosen];
        let area = blob.area_px as f64 + da;
        let (mx, my) = (blob.sum_x + dmx, blob.sum_y + dmy);
        if area <= 0.0 {
            return Err(degenerate);
        }
        let com_px = Point2::new(mx / area, my / area);
        let pitch = mapping.pitch_m();
        let com = CentreOfMass {
            px: com_px,
            world_m: mapping.px_to_world(com_px),
            area_px2: area,
            area_m2: area * pitch * pitch,
        };
        Ok(self.assemble(mapping, com, notes))
    }

    fn split(&self, params: &VisionParams) -> Result<ThresholdStats, VisionError> {
        let hist = &self.hist;
        match params.threshold {
            ThresholdMode::Otsu => {
                let Some(s) = otsu(hist) else {
                    let level = hist.iter().position(|&c| c > 0).unwrap_or(0) as u8;
                    return Err(VisionError::NoObject {
                        reason: NoObjectReason::UniformFrame { level },
                    });
                };
                let contrast = s.mean_high - s.mean_low;
                if contrast < params.min_contrast_grey && s.separability < params.min_separability {
                    return Err(VisionError::NoObject {
                        reason: NoObjectReason::NoContrast {
                            contrast_grey: contrast,
                            separability: s.separability,
                        },
                    });
                }
                Ok(s)
            }
            ThresholdMode::Fixed(t) => split_stats(hist, t).ok_or(VisionError::NoObject {
                reason: NoObjectReason::NoForeground { threshold: t },
            }),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn notes(
        &mut self,
        chosen: usize,
        stats: &ThresholdStats,
        level_object: f64,
        level_background: f64,
        w: u32,
        h: u32,
        params: &VisionParams,
    ) -> FrameNotes {
        let blobs = &self.components.blobs;
        let b = &blobs[chosen].bbox;
        let cut_sides = FrameSides {
            left: b.min_col == 0,
            right: b.max_col + 1 == w,
            top: b.min_row == 0,
            bottom: b.max_row + 1 == h,
        };
        let min_area = u64::from(params.min_blob_area_px);
        self.order.clear();
        self.order
            .extend((0..blobs.len()).filter(|&k| k != chosen && blobs[k].area_px >= min_area));
        self.order
            .sort_by(|&a, &b| blobs[b].area_px.cmp(&blobs[a].area_px).then(a.cmp(&b)));
        let other_blobs = self
            .order
            .iter()
            .map(|&k| BlobSummary {
                area_px: blobs[k].area_px,
                centroid_px: blobs[k].centroid_px(),
                bbox: blobs[k].bbox,
                partial: blobs[k].touches_border,
            })
            .collect();
        let specks_ignored = blobs.iter().filter(|g| g.area_px < min_area).count();
        let holes = self
            .components
            .background
            .iter()
            .filter(|r| {
                !r.touches_border
                    && r.parent_blob == chosen
                    && r.area_px >= u64::from(params.min_hole_area_px)
            })
            .map(|r| HoleSummary {
                area_px: r.area_px,
                centroid_px: r.centroid_px(),
                bbox: r.bbox,
            })
            .collect();
        FrameNotes {
            threshold: stats.threshold,
            object_level: level_object,
            background_level: level_background,
            partial: blobs[chosen].touches_border,
            cut_sides,
            other_blobs,
            specks_ignored,
            holes,
        }
    }

    /// Builds V in world counter-clockwise order: the tracer walks the other
    /// way, so vertices, segments and contour points are reversed here.
    fn assemble(
        &self,
        mapping: &PixelMapping,
        com: CentreOfMass,
        notes: FrameNotes,
    ) -> VisualFeatures {
        let ap = &self.approx;
        let m = ap.vertices.len();
        let n = self.contour.len();
        let pitch = mapping.pitch_m();
        // Output vertex i is traced vertex (m - i) % m; output segment i (from
        // output vertex i to i + 1) is traced segment (m - i - 1) % m run backwards.
        let traced_vertex = |i: usize| (m - i) % m;
        let traced_segment = |i: usize| (m - i - 1) % m;
        let vlist: Vec<Vertex> = (0..m)
            .map(|i| {
                let k = traced_vertex(i);
                let a = ap.lines[(k + m - 1) % m].dir;
                let b = ap.lines[k].dir;
                // Rows-down frame, traced (clockwise) walk: a convex turn has a positive cross product.
                let turn = a.perp(&b).atan2(a.dot(&b));
                Vertex {
                    px: ap.vertices[k],
                    world_m: mapping.px_to_world(ap.vertices[k]),
                    interior_angle_rad: std::f64::consts::PI - turn,
                }
            })
            .collect();
        let mut slist = Vec::with_capacity(m);
        let mut llist = Vec::with_capacity(m);
        for i in 0..m {
            let k = traced_segment(i);
            let line: &Line = &ap.lines[k];
            let (s, e) = (ap.breaks[k], ap.breaks[(k + 1) % m]);
            let span = (e + n - s) % n;
            let border = (0..=span)
                .filter(|&t| self.contour[(s + t) % n].on_frame_border)
                .count();
            slist.push(Segment {
                start: i,
                end: (i + 1) % m,
                fit_rms_px: line.rms_px,
                fit_points: line.count,
                on_frame_border: 2 * border > span + 1,
            });
            let (pa, pb) = (vlist[i].px, vlist[(i + 1) % m].px);
            let d = pb - pa;
            let length_px = d.norm();
            let dir = if length_px > 1e-12 {
                d / length_px
            } else {
                -line.dir
            };
            // Counter-clockwise as seen from above, the object is on the left;
            // with rows down that is (dy, -dx) in pixel coordinates.
            let inward_px = Vector2::new(dir.y, -dir.x);
            let dir_w = mapping.px_vector_to_world(dir).normalize();
            let inward_w = mapping.px_vector_to_world(inward_px).normalize();
            let com_distance_px = inward_px.dot(&(com.px - pa));
            llist.push(SegmentParams {
                length_px,
                length_m: length_px * pitch,
                orientation_px_rad: dir.y.atan2(dir.x),
                orientation_world_rad: dir_w.y.atan2(dir_w.x),
                inward_normal_px: inward_px,
                inward_normal_world: inward_w,
                com_distance_px,
                com_distance_m: com_distance_px * pitch,
            });
        }
        VisualFeatures {
            vlist,
            slist,
            llist,
            com,
            contour_px: self.contour.iter().rev().copied().collect(),
            notes,
        }
    }
}

/// Extracts V from one frame with a fresh [`Extractor`] (allocates; reuse one in loops).
pub fn extract_features(
    frame: &GrayImage,
    mapping: &PixelMapping,
    params: &VisionParams,
) -> Result<VisualFeatures, VisionError> {
    Extractor::new().extract(frame, mapping, params)
}

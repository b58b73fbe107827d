//! The scene reference (`sim --print-scene`): a complete, commented scene file listing
//! every key with its default and the values the loader accepts.
//!
//! Nothing here restates a range or a default by hand, so the reference cannot drift from
//! the code: the defaults are the sections' own `Default`s serialised, and the accepted
//! ranges are recorded from the loader's checks while it validates the reference itself
//! (`check::recording`). Only the one-line descriptions are written here; a test checks
//! that every key printed has one and that every number printed has a recorded range.

use std::fmt::Write as _;
use std::path::Path;

use super::ModelError;
use super::check::{self, AcceptedRange};
use super::scene::{Assets, Model, default_sections};

/// The object asset the reference scene names (the box of `scenes/default.toml`).
const OBJECT_ASSET: &str = "../assets/objects/box.toml";
/// The hand asset it names.
const HAND_ASSET: &str = "../assets/hands/three_finger.toml";
/// Their texts, so the reference is generated wherever the program runs.
const GIVEN_ASSETS: &[(&str, &str)] = &[
    (OBJECT_ASSET, include_str!("../../assets/objects/box.toml")),
    (
        HAND_ASSET,
        include_str!("../../assets/hands/three_finger.toml"),
    ),
];
/// Where the reference is taken to lie (asset paths resolve as from `scenes/`).
const REFERENCE_PATH: &str = "scenes/reference.toml";

/// One line on each key, by dotted key. Units and ranges are not written here (they are
/// recorded from the loader); a key's words say what it means and, for keys that are not
/// numbers, what they accept.
const DOCS: &[(&str, &str)] = &[
    (
        "name",
        "Scene name: names the output directory and recordings (ASCII letters, digits, `_`, `-`, `.`; at most 100 characters). Absent: the file name's stem.",
    ),
    (
        "group",
        "Label batch summaries gather the scene under (e.g. a corpus family). Absent: the scene is its own group.",
    ),
    (
        "seed",
        "Base seed of the scene's random processes (any non-negative integer); `sim --seed` overrides it.",
    ),
    ("object", "The object to grasp."),
    (
        "object.asset",
        "Object asset (a `vertices_mm` outline or a PNG silhouette asset), relative to the scene file. Required.",
    ),
    (
        "object.position_mm",
        "Position of the object's frame on the table, mm.",
    ),
    (
        "object.angle_deg",
        "Turn of the object's frame, degrees counter-clockwise.",
    ),
    (
        "object.mass_kg",
        "Object mass, kg. Required unless density_kg_m2 is given (not both).",
    ),
    (
        "object.density_kg_m2",
        "Areal density instead of a mass, kg/m²: mass = density × area.",
    ),
    (
        "object.friction",
        "Object–fingertip friction coefficient μ. Absent: tan 17° ≈ 0.3057, the seed's cone.",
    ),
    ("hand", "The hand."),
    (
        "hand.asset",
        "Hand asset (finger links, joints, servos, fingertip, tactile pad), relative to the scene file. Required.",
    ),
    (
        "hand.palm_position_mm",
        "Position of the palm frame on the table, mm.",
    ),
    (
        "hand.palm_angle_deg",
        "Turn of the palm frame, degrees counter-clockwise.",
    ),
    (
        "hand.palm_placement",
        "\"grasp\": for a planned grasp ranked robustly, the palm is moved over the grasp's fingertips, or moved and turned for the grasp the object affords best whatever the reach, when the plan made there has a higher chance to hold, as an arm places a hand (the palm-frame disturbances turn with it); \"fixed\": the palm stays where palm_position_mm and palm_angle_deg put it (the seed's hand). A scene's own [grasp], and planner.robust.samples = 0, keep the scene's palm.",
    ),
    ("trial", "Physics and the grasp-and-hold protocol."),
    ("trial.dt_s", "Physics time step, s."),
    (
        "trial.solver_iterations",
        "rapier solver iterations (substeps) per step.",
    ),
    (
        "trial.pgs_iterations",
        "rapier's projected Gauss–Seidel sweeps within each solver iteration (its num_internal_pgs_iterations): fewer let a held grasp creep in the solver (one: 6 % of the corpus's verdicts wrong against a converged solver, four: 2 %, eight: 0.6 %).",
    ),
    (
        "trial.length_unit_m",
        "rapier's length unit (the typical object size), m.",
    ),
    (
        "trial.contact_frequency_hz",
        "Natural frequency of rapier's soft contacts, Hz (near-rigid by default).",
    ),
    (
        "trial.contact_damping_ratio",
        "Damping ratio of rapier's soft contacts.",
    ),
    (
        "trial.approach",
        "The guarded approach of each fingertip along its contact normal.",
    ),
    (
        "trial.approach.clearance_mm",
        "The approach starts this far behind the believed contact, mm.",
    ),
    (
        "trial.approach.overtravel_mm",
        "How far past the believed contact a finger may travel before the approach fails, mm.",
    ),
    (
        "trial.approach.speed_mm_s",
        "Fingertip approach speed, mm/s.",
    ),
    (
        "trial.approach.contact_force_n",
        "Normal force at which a fingertip counts as touching, N.",
    ),
    ("trial.squeeze", "The squeeze on the table before the lift."),
    (
        "trial.squeeze.force_n",
        "Squeeze force per finger on average, N: the fingers' forces total three times this, shared as the grasp's balance needs (unless [grasp] forces_n gives its own).",
    ),
    (
        "trial.squeeze.ramp_s",
        "Time over which the squeeze ramps up, s.",
    ),
    (
        "trial.squeeze.hold_s",
        "Time the squeeze is held on the table before the lift, s.",
    ),
    (
        "trial.support",
        "The table before the lift: Coulomb friction under g and velocity damping.",
    ),
    (
        "trial.support.linear_damping_per_s",
        "Linear velocity damping of the object on the table, 1/s.",
    ),
    (
        "trial.support.angular_damping_per_s",
        "Angular velocity damping of the object on the table, 1/s.",
    ),
    (
        "trial.support.friction",
        "Object–table friction coefficient (under g = 9.81 m/s²).",
    ),
    (
        "trial.support.settle_s",
        "Settling time after the table is removed, s.",
    ),
    (
        "trial.disturbance",
        "The hold test: in-plane forces in evenly spaced directions, then ± torque, each ramped, held and released.",
    ),
    ("trial.disturbance.force_n", "Peak disturbance force, N."),
    (
        "trial.disturbance.torque_nm",
        "Peak disturbance torque, N·m.",
    ),
    (
        "trial.disturbance.directions",
        "Number of force directions.",
    ),
    (
        "trial.disturbance.ramp_s",
        "Ramp time of each disturbance, s.",
    ),
    ("trial.disturbance.hold_s", "Hold time at the peak, s."),
    (
        "trial.disturbance.relax_s",
        "Relaxation between disturbances, s.",
    ),
    ("trial.tolerance", "What counts as held."),
    (
        "trial.tolerance.drift_mm",
        "Translation of the object relative to the palm beyond which the grasp has slipped, mm.",
    ),
    (
        "trial.tolerance.drift_deg",
        "Rotation beyond which the grasp has slipped, degrees.",
    ),
    (
        "trial.tolerance.drop_mm",
        "Translation beyond which a slipped object counts as dropped, mm (more than drift_mm).",
    ),
    (
        "trial.tolerance.max_speed_m_s",
        "Any body faster than this is a physics blow-up, m/s.",
    ),
    (
        "planner",
        "The grasp planner (seed §3). The fingertip radius comes from the hand asset; the seed's own planner (its Table 1) is contact_sampling = \"midpoint\", vertex_max_turn_deg = 0 and robust.samples = 0.",
    ),
    (
        "planner.friction_half_angle_deg",
        "Friction half-angle α of the cones, degrees. Absent: atan(object.friction), so planner and physics agree.",
    ),
    (
        "planner.contact_sampling",
        "Contacts per grasp region: \"midpoint\" (the seed's) or { points = { per_region = K } }, K spread over the part of the region a fingertip fits.",
    ),
    (
        "planner.vertex_max_turn_deg",
        "Convex vertices turning the contour by at most this (degrees) next to a segment shorter than 2·f_r are grasp regions too, one contact at the vertex on the bisector normal (a smooth outline's polygon may have no segment a fingertip fits on); with any limit > 0, a segment shorter than 2·f_r but at least f_r long between two convex vertices is a region too, one contact at its midpoint on its normal. 0: the seed's regions only.",
    ),
    (
        "planner.allow_shared_region",
        "Allow two fingers on one region when their contacts are at least 2·f_r apart (true or false).",
    ),
    (
        "planner.finger_order",
        "Finger assignments offered to the hand: \"ccw_rotations\" (the three rotations of the contacts' counter-clockwise order) or \"all_permutations\".",
    ),
    (
        "planner.focus_window_rho",
        "Half-size of the window around the centre of mass in which the focus ball is sought, in object sizes ρ.",
    ),
    (
        "planner.acceptance",
        "The seed's quality test: bounds a best grasp must meet, each a table { min = …, max = … } with either end optional.",
    ),
    (
        "planner.acceptance.focus_radius_m",
        "Bounds on the focus ball's radius R, m.",
    ),
    (
        "planner.acceptance.focus_offset_m",
        "Bounds on the focus point's distance d from the centre of mass, m.",
    ),
    (
        "planner.acceptance.epsilon",
        "Bounds on the Ferrari–Canny ε.",
    ),
    (
        "planner.ranking",
        "Weights of the seed's score w_R·R/ρ − w_d·d/ρ + w_ε·ε.",
    ),
    (
        "planner.ranking.focus_radius",
        "Weight of the focus radius R (larger is better).",
    ),
    (
        "planner.ranking.focus_offset",
        "Weight of the focus offset d (smaller is better).",
    ),
    ("planner.ranking.epsilon", "Weight of ε (larger is better)."),
    (
        "planner.best_count",
        "How many best grasps G_b the grasp map keeps.",
    ),
    (
        "planner.rejected_sample_per_reason",
        "How many rejected triples the grasp map keeps per reason (the counts are always complete).",
    ),
    (
        "planner.sample_seed",
        "Seed of that sample (any non-negative integer).",
    ),
    (
        "planner.robust",
        "Ranking under the scene's positioning error: Monte-Carlo 2-D offsets of each finger, judged by the planner's own wrench test and the hand's approach plan; grasps rank by the share of offsets that can be executed and resist the trial's load, then by the expected ε.",
    ),
    (
        "planner.robust.samples",
        "Shifts per grasp (0: the seed's score only).",
    ),
    (
        "planner.robust.sigma_m",
        "σ of the offsets (tangential and normal parts), m. Absent: [errors] finger_sigma_mm, but at least one camera pixel (camera.pixel_pitch_mm).",
    ),
    (
        "planner.robust.overtravel_m",
        "How far past the planned contact depth a shifted finger searches before it misses, m.",
    ),
    (
        "planner.robust.seed",
        "Seed of the shifts (any non-negative integer; the same shifts for every grasp).",
    ),
    (
        "planner.robust.candidates",
        "How many of the seed's best-ranked grasps are re-ranked.",
    ),
    (
        "planner.robust.hand_checked",
        "How many robust leaders are re-evaluated with the hand asked to reach every shifted grasp.",
    ),
    (
        "camera",
        "The top-down camera (default QCIF 176 × 144 at the tactel pitch).",
    ),
    ("camera.width_px", "Frame width, px."),
    ("camera.height_px", "Frame height, px."),
    (
        "camera.pixel_pitch_mm",
        "Size of one pixel on the table, mm.",
    ),
    (
        "camera.pose",
        "Nominal camera pose: what the planner believes.",
    ),
    (
        "camera.pose.centre_m",
        "World point seen at the centre of the frame, m.",
    ),
    (
        "camera.pose.rotation_deg",
        "Direction of the image +u axis, counter-clockwise from world +x, degrees.",
    ),
    (
        "camera.calibration_error",
        "A fixed pose offset of the real camera the planner does not know about. Absent: none.",
    ),
    (
        "camera.calibration_error.dx_mm",
        "Offset of the true view centre along world x, mm.",
    ),
    (
        "camera.calibration_error.dy_mm",
        "Offset of the true view centre along world y, mm.",
    ),
    (
        "camera.calibration_error.dtheta_deg",
        "Offset of the true camera rotation, degrees.",
    ),
    (
        "camera.sensor",
        "Sensor effects after the ideal anti-aliased render: lighting, blur, noise, 8-bit quantisation, dead and hot pixels (all off by default).",
    ),
    (
        "camera.sensor.noise_sigma_grey",
        "σ of additive Gaussian noise, grey levels.",
    ),
    (
        "camera.sensor.salt_pepper_fraction",
        "Fraction of pixels forced to 0 or 255.",
    ),
    (
        "camera.sensor.blur_sigma_px",
        "σ of the Gaussian point-spread function, px.",
    ),
    (
        "camera.sensor.lighting_gradient_grey",
        "Change of brightness across the frame, grey levels.",
    ),
    (
        "camera.sensor.lighting_direction_deg",
        "Direction in which the lighting brightens (0: towards +u, 90: towards +v), degrees.",
    ),
    ("camera.intensities", "Grey levels of the ideal render."),
    ("camera.intensities.background", "The table, grey level."),
    ("camera.intensities.object", "Objects, grey level."),
    (
        "camera.intensities.fingers",
        "Finger links and fingertips (drawn over objects), grey level.",
    ),
    (
        "vision",
        "Contour extraction and polygonal approximation (seed §2).",
    ),
    (
        "vision.threshold",
        "Segmentation: \"otsu\" (from the frame's histogram) or { fixed = LEVEL } with LEVEL a grey level 0–255.",
    ),
    (
        "vision.polarity",
        "\"bright_object\" or \"dark_object\" against the table.",
    ),
    (
        "vision.min_contrast_grey",
        "Otsu only: the class means must differ by at least this, or the separability reach min_separability, for the frame to hold an object, grey levels.",
    ),
    (
        "vision.min_separability",
        "Otsu only: separability above which a split is accepted whatever the contrast.",
    ),
    (
        "vision.min_blob_area_px",
        "Blobs smaller than this are specks, not objects, px.",
    ),
    (
        "vision.min_hole_area_px",
        "Holes smaller than this are ignored, px.",
    ),
    (
        "vision.approx",
        "Breakpoint search: \"split_merge\", \"split\" or \"dominant_points\".",
    ),
    (
        "vision.tolerance_px",
        "Largest distance of a contour point from its segment's line, px.",
    ),
    (
        "vision.min_turn_deg",
        "Neighbouring segments turning by less than this are merged, degrees.",
    ),
    (
        "vision.min_segment_px",
        "Segments shorter than this are absorbed into a neighbour (a rounded corner, not an edge), px.",
    ),
    (
        "vision.corner_trim_px",
        "Contour points this close to a vertex are left out of the line fits, px.",
    ),
    (
        "vision.refine_vertices",
        "Least-squares lines with vertices at their intersections (true), or the breakpoints themselves (false).",
    ),
    (
        "errors",
        "Positioning errors drawn per trial from its seed: σ per axis of zero-mean Gaussians (all 0: ideal positioning).",
    ),
    (
        "errors.finger_sigma_mm",
        "Each fingertip's calibration offset (a fixed 2-D offset per finger and trial), mm.",
    ),
    (
        "errors.object_sigma_mm",
        "The object moves after the camera frame, mm ...",
    ),
    ("errors.object_sigma_deg", "... and turns, degrees."),
    (
        "errors.camera_sigma_mm",
        "Camera calibration error drawn per trial (added to [camera.calibration_error]), mm ...",
    ),
    ("errors.camera_sigma_deg", "... and its rotation, degrees."),
    (
        "closed_loop",
        "The tactile correction (seed §5): each tactile frame is matched against the camera block at its planned contact and the finger moved to cancel the error.",
    ),
    (
        "closed_loop.enabled",
        "Run the correction (true) or the same trial without it (false); `sim --loop` overrides it.",
    ),
    (
        "closed_loop.margin_mm",
        "Tangential errors below this are left alone, mm.",
    ),
    (
        "closed_loop.max_iterations",
        "Correction moves per finger at most (K).",
    ),
    (
        "closed_loop.search_range_px",
        "MAD search range p, tactels (the block is the tactile frame, N = its side).",
    ),
    (
        "closed_loop.max_remeasures",
        "Window re-centrings per measurement when the match lies on the search border.",
    ),
    (
        "closed_loop.retract_mm",
        "How far a finger backs off before it moves along the surface, mm.",
    ),
    (
        "closed_loop.probe_attempts",
        "Touches near a vertex of the edge when the planned contact leaves the tangent undetermined (0: never probe).",
    ),
    (
        "closed_loop.probe_inset_mm",
        "Distance of the first probe from the vertex, mm.",
    ),
    (
        "closed_loop.probe_step_mm",
        "Step between probe touches (closer while the vertex is not seen, back after a touch past it) until they bracket the vertex; then each bisects, mm.",
    ),
    (
        "closed_loop.coding_quality",
        "JPEG quality of the image difference coding of each G_e.",
    ),
    (
        "grasp",
        "A grasp to execute instead of planning one: one contact per finger (f1, f2, f3), each on an edge { edge = I, at = T } (T the fraction along edge I, default 0.5) or as { point_mm = [x, y], normal = [nx, ny] } with the inward normal. Absent: the planner chooses from the camera's view.",
    ),
    ("grasp.contacts", "The three contacts, f1..f3."),
    (
        "grasp.forces_n",
        "Squeeze force per finger, N. Absent: trial.squeeze.force_n for each.",
    ),
];

/// Keys whose absence means something (printed commented out, with the example value):
/// `(key, example)`. The example must load when uncommented.
const OPTIONAL: &[(&str, &str)] = &[
    ("name", "\"reference\""),
    ("group", "\"boxes\""),
    ("object.friction", "0.3057"),
    ("planner.friction_half_angle_deg", "17.0"),
    ("planner.robust.sigma_m", "0.003"),
    (
        "grasp.contacts",
        "[{ edge = 2, at = 0.5 }, { edge = 0, at = 0.25 }, { point_mm = [15.0, -20.0], normal = [0.0, 1.0] }]",
    ),
    ("grasp.forces_n", "[4.0, 4.0, 4.0]"),
];

/// Optional sub-tables (printed commented out): `(table, [(key, example)])`.
const OPTIONAL_TABLES: &[(&str, &[(&str, &str)])] = &[(
    "camera.calibration_error",
    &[("dx_mm", "0.0"), ("dy_mm", "0.0"), ("dtheta_deg", "0.0")],
)];

/// What the reference is rendered for.
#[derive(Clone, Copy, PartialEq)]
enum Variant {
    /// As printed: optional keys commented out.
    Printed,
    /// Every optional key live (so the loader checks and records it).
    AllOptional,
    /// As `AllOptional` with the object's density instead of its mass (they exclude each
    /// other), without a grasp (a density changes nothing it needs).
    Density,
}

fn doc(key: &str) -> &'static str {
    DOCS.iter().find(|(k, _)| *k == key).map_or("", |(_, d)| d)
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The scene reference: a complete scene file, every key with a comment giving what it
/// means and the values the loader accepts, at its default (optional keys commented
/// out with an example). It loads as it is, from `scenes/`, and equals the defaults.
pub fn scene_reference() -> Result<String, ModelError> {
    let ranges = accepted_ranges()?;
    Ok(render(Variant::Printed, &ranges))
}

/// Every range the loader checks on the reference scene, all optional keys included.
fn accepted_ranges() -> Result<Vec<AcceptedRange>, ModelError> {
    let path = Path::new(REFERENCE_PATH);
    let mut all = Vec::new();
    for variant in [Variant::AllOptional, Variant::Density] {
        let text = render(variant, &[]);
        let (model, ranges) =
            check::recording(|| Model::parse_with(path, &text, Assets::Given(GIVEN_ASSETS)));
        model?;
        for r in ranges {
            // The scene's own keys: the assets' keys belong to their own files.
            let own = r.file.as_deref().is_none_or(|f| f == path);
            if own && !all.iter().any(|a: &AcceptedRange| a.key == r.key) {
                all.push(r);
            }
        }
    }
    Ok(all)
}

/// One key's comment and line.
fn entry(
    out: &mut String,
    key_path: &str,
    name: &str,
    value: &str,
    commented: bool,
    ranges: &[AcceptedRange],
) {
    let mut comment = doc(key_path).to_string();
    if let Some(r) = ranges.iter().find(|r| r.key == key_path) {
        let _ = write!(comment, " Accepted: {}.", r.accepted);
    }
    if !comment.is_empty() {
        for line in wrap(&comment, 86) {
            let _ = writeln!(out, "# {line}");
        }
    }
    let _ = writeln!(out, "{}{name} = {value}", if commented { "# " } else { "" });
}

fn render(variant: Variant, ranges: &[AcceptedRange]) -> String {
    let live = variant != Variant::Printed;
    let mut out = String::new();
    out.push_str(
        "# grasplab scene reference (`sim --print-scene`): every key, at its default, with the\n\
         # values the loader accepts. Generated from the loader; it loads as it is from\n\
         # `scenes/`. Lengths in mm unless the key says otherwise, angles in degrees, forces\n\
         # in N, times in s. Keys shown as `# key = …` are optional: absent, they mean what\n\
         # their comment says.\n\n",
    );
    let optional = |key: &str| OPTIONAL.iter().find(|(k, _)| *k == key).map(|(_, v)| *v);
    let top_optional = |out: &mut String, prefix: &str, key: &str, commented: bool| {
        let p = join(prefix, key);
        if let Some(v) = optional(&p) {
            entry(out, &p, key, v, commented, ranges);
        }
    };
    top_optional(&mut out, "", "name", !live);
    top_optional(&mut out, "", "group", !live);
    entry(&mut out, "seed", "seed", "0", false, ranges);

    out.push('\n');
    section(&mut out, "object");
    entry(
        &mut out,
        "object.asset",
        "asset",
        &format!("\"{OBJECT_ASSET}\""),
        false,
        ranges,
    );
    entry(
        &mut out,
        "object.position_mm",
        "position_mm",
        "[0.0, 0.0]",
        false,
        ranges,
    );
    entry(
        &mut out,
        "object.angle_deg",
        "angle_deg",
        "0.0",
        false,
        ranges,
    );
    let density = variant == Variant::Density;
    entry(
        &mut out,
        "object.mass_kg",
        "mass_kg",
        "0.1",
        density,
        ranges,
    );
    entry(
        &mut out,
        "object.density_kg_m2",
        "density_kg_m2",
        "50.0",
        !density,
        ranges,
    );
    top_optional(&mut out, "object", "friction", !live);

    out.push('\n');
    section(&mut out, "hand");
    entry(
        &mut out,
        "hand.asset",
        "asset",
        &format!("\"{HAND_ASSET}\""),
        false,
        ranges,
    );
    entry(
        &mut out,
        "hand.palm_position_mm",
        "palm_position_mm",
        "[0.0, 0.0]",
        false,
        ranges,
    );
    entry(
        &mut out,
        "hand.palm_angle_deg",
        "palm_angle_deg",
        "0.0",
        false,
        ranges,
    );
    entry(
        &mut out,
        "hand.palm_placement",
        "palm_placement",
        "\"grasp\"",
        false,
        ranges,
    );

    for (name, table) in default_sections() {
        out.push('\n');
        write_table(&mut out, name, &table, variant, ranges);
    }

    // A density changes nothing the grasp needs: its variant leaves the grasp out.
    let grasp_live = variant == Variant::AllOptional;
    out.push('\n');
    let _ = writeln!(out, "{}[grasp]", if grasp_live { "" } else { "# " });
    for line in wrap(doc("grasp"), 86) {
        let _ = writeln!(out, "# {line}");
    }
    top_optional(&mut out, "grasp", "contacts", !grasp_live);
    top_optional(&mut out, "grasp", "forces_n", !grasp_live);
    out
}

/// A section header and its comment.
fn section(out: &mut String, path: &str) {
    for line in wrap(doc(path), 86) {
        let _ = writeln!(out, "# {line}");
    }
    let _ = writeln!(out, "[{path}]");
}

/// A default section: its leaves (and the optional keys that belong to it), then its
/// sub-tables. A table with its own description among the keys (an enum, a bound) is
/// one leaf, written inline.
fn write_table(
    out: &mut String,
    path: &str,
    table: &toml::Table,
    variant: Variant,
    ranges: &[AcceptedRange],
) {
    let live = variant != Variant::Printed;
    section(out, path);
    let is_leaf = |key: &str, v: &toml::Value| {
        !v.is_table() || DOCS.iter().any(|(k, _)| *k == key) && !is_section(key)
    };
    for (k, v) in table {
        let p = join(path, k);
        if is_leaf(&p, v) {
            entry(out, &p, k, &v.to_string(), false, ranges);
        }
    }
    for (k, example) in OPTIONAL {
        if let Some(rest) = k.strip_prefix(path).and_then(|r| r.strip_prefix('.'))
            && !rest.contains('.')
            && !table.contains_key(rest)
        {
            entry(out, k, rest, example, !live, ranges);
        }
    }
    for (k, v) in table {
        let p = join(path, k);
        if let Some(t) = v.as_table()
            && !is_leaf(&p, v)
        {
            out.push('\n');
            write_table(out, &p, t, variant, ranges);
        }
    }
    for (t, keys) in OPTIONAL_TABLES {
        if let Some(rest) = t.strip_prefix(path).and_then(|r| r.strip_prefix('.'))
            && !rest.contains('.')
        {
            out.push('\n');
            for line in wrap(doc(t), 86) {
                let _ = writeln!(out, "# {line}");
            }
            let _ = writeln!(out, "{}[{t}]", if live { "" } else { "# " });
            for (k, example) in *keys {
                entry(out, &join(t, k), k, example, !live, ranges);
            }
        }
    }
}

/// Tables printed as sections even though they are described (the scene's sections and
/// their sub-sections).
fn is_section(key: &str) -> bool {
    matches!(
        key,
        "trial.approach"
            | "trial.squeeze"
            | "trial.support"
            | "trial.disturbance"
            | "trial.tolerance"
            | "planner.acceptance"
            | "planner.ranking"
            | "planner.robust"
            | "camera.pose"
            | "camera.sensor"
            | "camera.intensities"
    )
}

/// Greedy word wrap at `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys whose numbers take any value of their type (seeds).
    const UNBOUNDED: &[&str] = &["seed", "planner.sample_seed", "planner.robust.seed"];

    /// Every key of the printed reference, dotted, with its line (commented or not).
    fn printed_keys(text: &str) -> Vec<(String, bool, toml::Value)> {
        let mut section = String::new();
        let mut keys = Vec::new();
        for raw in text.lines() {
            let (commented, line) = match raw.strip_prefix("# ") {
                Some(l) => (true, l),
                None => (false, raw),
            };
            if let Some(h) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                if h.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
                {
                    section = h.to_string();
                }
                continue;
            }
            // A key line: an identifier, ` = ` and a TOML value (a description that
            // happens to hold ` = ` does not parse as one).
            if let Some((k, v)) = line.split_once(" = ")
                && !k.is_empty()
                && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && let Ok(t) = format!("x = {v}").parse::<toml::Table>()
            {
                keys.push((join(&section, k), commented, t["x"].clone()));
            }
        }
        keys
    }

    #[test]
    fn every_printed_key_is_described_and_every_description_printed() {
        let text = scene_reference().unwrap();
        let keys = printed_keys(&text);
        for (k, _, _) in &keys {
            assert!(!doc(k).is_empty(), "`{k}` is printed without a description");
        }
        for (k, _) in DOCS {
            let printed = keys.iter().any(|(p, _, _)| p == k) || text.contains(&format!("[{k}]"));
            assert!(printed, "`{k}` is described but not printed");
        }
    }

    #[test]
    fn every_number_printed_has_the_range_the_loader_checks() {
        let ranges = accepted_ranges().unwrap();
        let text = scene_reference().unwrap();
        for (k, _, v) in printed_keys(&text) {
            let is_number = |v: &toml::Value| v.is_integer() || v.is_float();
            let number = is_number(&v) || v.as_array().is_some_and(|a| a.iter().all(is_number));
            if number && !UNBOUNDED.contains(&k.as_str()) {
                assert!(
                    ranges.iter().any(|r| r.key == k),
                    "`{k} = {v}`: the loader records no range for it"
                );
            }
        }
    }
}

//! Writing a corpus: vertex assets, PNG silhouettes, image assets, scenes, `corpus.json`.
//!
//! ```text
//! DIR/corpus.json
//! DIR/assets/<name>.toml            vertex asset (outer boundary only)
//! DIR/assets/<name>_image.toml      image asset: ../images/<name>.png at mm_per_px
//! DIR/assets/hands/three_finger.toml  a copy of the hand asset, so DIR is self-contained
//! DIR/images/<name>.png             silhouette, black on white, holes white
//! DIR/scenes/<half>/<name>.toml       scene on the vertex asset
//! DIR/scenes/<half>/<name>_image.toml scene on the image asset
//! ```
//! Scenes follow `scenes/l_shape_image.toml`: mass 0.1 kg, the hand, `[errors]
//! finger_sigma_mm = 3.0`, seed 1, every other key at its default. Everything written is
//! a function of the outlines and options only (no time stamps, no absolute paths), so
//! the same seed gives byte-identical files.

use std::fmt::Write as _;
use std::fs;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::{GrayImage, ImageFormat};
use rayon::prelude::*;
use serde::Serialize;
use tiny_skia::{FillRule, Mask, PathBuilder, Transform};

use super::{CorpusError, Family, Half, Outline};

/// Version of `corpus.json`'s layout.
pub const MANIFEST_SCHEMA: u32 = 1;

/// How [`write`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct WriteOptions {
    /// The hand asset to copy into `DIR/assets/hands/` (the repository's
    /// `assets/hands/three_finger.toml`).
    pub hand_asset: PathBuf,
    /// Silhouette scale, mm per pixel (0.25, as the shipped silhouettes).
    pub mm_per_px: f64,
    /// White border around each silhouette, pixels.
    pub margin_px: u32,
    /// The object's mass in every scene, kg.
    pub mass_kg: f64,
    /// The scenes' per-finger positioning error σ, mm (the suite's 3 mm).
    pub finger_sigma_mm: f64,
    /// The scenes' seed.
    pub scene_seed: u64,
    /// Overwrite a directory that already holds a corpus (its `assets/`, `images/`,
    /// `scenes/` and `corpus.json` are removed first, nothing else).
    pub replace: bool,
}

impl WriteOptions {
    /// The defaults, with the hand asset to copy.
    pub fn new(hand_asset: impl Into<PathBuf>) -> Self {
        Self {
            hand_asset: hand_asset.into(),
            mm_per_px: 0.25,
            margin_px: 10,
            mass_kg: 0.1,
            finger_sigma_mm: 3.0,
            scene_seed: 1,
            replace: false,
        }
    }
}

/// The files written for one outline (paths under the corpus directory).
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenOutline {
    /// The outline's name.
    pub name: String,
    /// Its family.
    pub family: Family,
    /// Its half.
    pub half: Half,
    /// Number of holes (its image scene is refused by a loader that refuses holes).
    pub holes: usize,
    /// The vertex asset.
    pub asset: PathBuf,
    /// The image asset.
    pub image_asset: PathBuf,
    /// The silhouette PNG.
    pub image: PathBuf,
    /// The scene on the vertex asset.
    pub scene: PathBuf,
    /// The scene on the image asset.
    pub image_scene: PathBuf,
}

/// What [`write`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CorpusFiles {
    /// The corpus directory.
    pub dir: PathBuf,
    /// `corpus.json`.
    pub manifest: PathBuf,
    /// The copied hand asset.
    pub hand_asset: PathBuf,
    /// Per outline, in the order given.
    pub outlines: Vec<WrittenOutline>,
}

#[derive(Serialize)]
struct Manifest<'a> {
    schema: u32,
    /// The seed, when every outline comes from the same one.
    seed: Option<u64>,
    count: usize,
    families: Vec<FamilyCount>,
    mm_per_px: f64,
    split: &'static str,
    outlines: Vec<ManifestEntry<'a>>,
}

#[derive(Serialize)]
struct FamilyCount {
    family: Family,
    development: usize,
    report: usize,
}

#[derive(Serialize)]
struct ManifestEntry<'a> {
    name: &'a str,
    family: Family,
    index: usize,
    half: Half,
    vertices: usize,
    holes: usize,
    longest_side_mm: f64,
    /// Silhouette area (outer boundary less holes).
    area_mm2: f64,
    outer_area_mm2: f64,
    description: &'a str,
    scene: String,
    image_scene: String,
}

/// Writes `outlines` into `dir` (created if missing; refused if it holds anything but a
/// previous corpus, and a previous corpus only with `options.replace`).
pub fn write(
    dir: &Path,
    outlines: &[Outline],
    options: &WriteOptions,
) -> Result<CorpusFiles, CorpusError> {
    validate(outlines, options)?;
    prepare_dir(dir, options.replace)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CorpusError::Io { path, source }
    };
    let assets = dir.join("assets");
    let hands = assets.join("hands");
    let images = dir.join("images");
    for d in [
        &hands,
        &images,
        &dir.join("scenes").join(Half::Development.as_str()),
        &dir.join("scenes").join(Half::Report.as_str()),
    ] {
        fs::create_dir_all(d).map_err(io(d))?;
    }
    let hand_name = options
        .hand_asset
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "hand.toml".into());
    let hand_copy = hands.join(&hand_name);
    let hand_text = fs::read(&options.hand_asset).map_err(io(&options.hand_asset))?;
    fs::write(&hand_copy, hand_text).map_err(io(&hand_copy))?;

    let written: Vec<Result<WrittenOutline, CorpusError>> = outlines
        .par_iter()
        .map(|o| write_outline(dir, o, options, &hand_name))
        .collect();
    let written = written.into_iter().collect::<Result<Vec<_>, _>>()?;

    let manifest_path = dir.join("corpus.json");
    let text = manifest(outlines, &written, options)?;
    fs::write(&manifest_path, text).map_err(io(&manifest_path))?;
    Ok(CorpusFiles {
        dir: dir.to_path_buf(),
        manifest: manifest_path,
        hand_asset: hand_copy,
        outlines: written,
    })
}

fn validate(outlines: &[Outline], o: &WriteOptions) -> Result<(), CorpusError> {
    let bad = |field, reason: String| Err(CorpusError::InvalidOption { field, reason });
    if !(o.mm_per_px.is_finite() && o.mm_per_px > 0.0) {
        return bad(
            "mm_per_px",
            format!("must be positive and finite, got {}", o.mm_per_px),
        );
    }
    if !(o.mass_kg.is_finite() && o.mass_kg > 0.0) {
        return bad(
            "mass_kg",
            format!("must be positive and finite, got {}", o.mass_kg),
        );
    }
    if !(o.finger_sigma_mm.is_finite() && o.finger_sigma_mm >= 0.0) {
        return bad(
            "finger_sigma_mm",
            format!("must be non-negative and finite, got {}", o.finger_sigma_mm),
        );
    }
    if o.margin_px < 2 {
        // The image loader refuses silhouettes that touch the border.
        return bad(
            "margin_px",
            format!("must be at least 2, got {}", o.margin_px),
        );
    }
    let mut names: Vec<&str> = outlines.iter().map(|o| o.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(CorpusError::DuplicateName(w[0].to_string()));
    }
    Ok(())
}

/// Creates `dir`, or checks it is empty, or (with `replace`) clears a previous corpus.
fn prepare_dir(dir: &Path, replace: bool) -> Result<(), CorpusError> {
    let io = |path: &Path, source| CorpusError::Io {
        path: path.to_path_buf(),
        source,
    };
    if !dir.exists() {
        return fs::create_dir_all(dir).map_err(|e| io(dir, e));
    }
    let mut entries = fs::read_dir(dir).map_err(|e| io(dir, e))?;
    if entries.next().is_none() {
        return Ok(());
    }
    let is_corpus = dir.join("corpus.json").is_file();
    if !(is_corpus && replace) {
        return Err(CorpusError::NotEmpty {
            path: dir.to_path_buf(),
            corpus: is_corpus,
        });
    }
    // Only what a corpus writes, so stale outlines of a larger corpus cannot linger.
    for sub in ["assets", "images", "scenes"] {
        let p = dir.join(sub);
        if p.is_dir() {
            fs::remove_dir_all(&p).map_err(|e| io(&p, e))?;
        }
    }
    let m = dir.join("corpus.json");
    fs::remove_file(&m).map_err(|e| io(&m, e))
}

fn write_outline(
    dir: &Path,
    o: &Outline,
    options: &WriteOptions,
    hand_name: &str,
) -> Result<WrittenOutline, CorpusError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CorpusError::Io { path, source }
    };
    let half = o.half();
    let rel = |p: &str| PathBuf::from(p);
    let asset = rel(&format!("assets/{}.toml", o.name));
    let image_asset = rel(&format!("assets/{}_image.toml", o.name));
    let image = rel(&format!("images/{}.png", o.name));
    let scene = rel(&format!("scenes/{half}/{}.toml", o.name));
    let image_scene = rel(&format!("scenes/{half}/{}_image.toml", o.name));

    let png = render_png(o, options.mm_per_px, options.margin_px).map_err(|reason| {
        CorpusError::Image {
            path: dir.join(&image),
            reason,
        }
    })?;
    let files: [(&PathBuf, Vec<u8>); 5] = [
        (&asset, vertex_asset_text(o).into_bytes()),
        (
            &image_asset,
            image_asset_text(o, options.mm_per_px).into_bytes(),
        ),
        (&image, png),
        (
            &scene,
            scene_text(
                o,
                &o.name,
                &format!("{}.toml", o.name),
                false,
                options,
                hand_name,
            )
            .into_bytes(),
        ),
        (
            &image_scene,
            scene_text(
                o,
                &format!("{}_image", o.name),
                &format!("{}_image.toml", o.name),
                true,
                options,
                hand_name,
            )
            .into_bytes(),
        ),
    ];
    for (path, bytes) in files {
        let full = dir.join(path);
        fs::write(&full, bytes).map_err(io(&full))?;
    }
    Ok(WrittenOutline {
        name: o.name.clone(),
        family: o.family,
        half,
        holes: o.holes_mm.len(),
        asset: dir.join(asset),
        image_asset: dir.join(image_asset),
        image: dir.join(image),
        scene: dir.join(scene),
        image_scene: dir.join(image_scene),
    })
}

/// A TOML basic string.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A coordinate as written: at most four decimals, always a float literal.
fn num(x: f64) -> String {
    let s = format!("{:.4}", x + 0.0);
    let s = s.trim_end_matches('0');
    let s = if s.ends_with('.') {
        format!("{s}0")
    } else {
        s.to_string()
    };
    if s == "-0.0" { "0.0".into() } else { s }
}

fn vertex_asset_text(o: &Outline) -> String {
    let mut t = String::new();
    let holes = if o.holes_mm.is_empty() {
        String::new()
    } else {
        format!(
            "; outer boundary only (the silhouette ../images/{}.png has {} hole(s), which a vertex asset cannot hold)",
            o.name,
            o.holes_mm.len()
        )
    };
    let _ = writeln!(
        t,
        "# Generated by grasplab's corpus (seed {}, family {}, {} half); do not edit.",
        o.seed,
        o.family,
        o.half()
    );
    let _ = writeln!(t, "name = {}", quoted(&o.name));
    let _ = writeln!(
        t,
        "description = {}",
        quoted(&format!("{}{holes}", o.description))
    );
    t.push_str("vertices_mm = [\n");
    for chunk in o.vertices_mm.chunks(4) {
        t.push_str("   ");
        for p in chunk {
            let _ = write!(t, " [{}, {}],", num(p[0]), num(p[1]));
        }
        t.push('\n');
    }
    t.push_str("]\n");
    t
}

fn image_asset_text(o: &Outline, mm_per_px: f64) -> String {
    format!(
        "# Generated by grasplab's corpus (seed {}, family {}, {} half); do not edit.\n\
         name = {}\n\
         description = {}\n\
         image = {}\n\
         mm_per_px = {}\n",
        o.seed,
        o.family,
        o.half(),
        quoted(&format!("{}_image", o.name)),
        quoted(&format!(
            "{} given as the PNG silhouette ../images/{}.png at {mm_per_px} mm/px, read by the vision code{}",
            o.name,
            o.name,
            if o.holes_mm.is_empty() {
                String::new()
            } else {
                format!(" ({} hole(s))", o.holes_mm.len())
            }
        )),
        quoted(&format!("../images/{}.png", o.name)),
        num(mm_per_px),
    )
}

fn scene_text(
    o: &Outline,
    scene_name: &str,
    asset_file: &str,
    from_image: bool,
    options: &WriteOptions,
    hand_name: &str,
) -> String {
    format!(
        "# The {scene_name} object of the generated corpus (family {}, seed {}, {} half){}; no\n\
         # [grasp] section, so sim executes the best grasp planned from the camera view, with the\n\
         # suite's positioning error, corrected by touch (closed loop).\n\
         # Every other key takes its default (see the repository's scenes/default.toml).\n\
         name = {}\n\
         group = {}\n\
         seed = {}\n\
         \n\
         [object]\n\
         asset = {}\n\
         mass_kg = {}\n\
         \n\
         [hand]\n\
         asset = {}\n\
         \n\
         # The suite's positioning error (see scenes/default.toml for every key of [errors] and\n\
         # [closed_loop]; the closed loop is on by default, `sim --loop open` turns it off).\n\
         [errors]\n\
         finger_sigma_mm = {}\n",
        o.family,
        o.seed,
        o.half(),
        if from_image {
            ", from its silhouette"
        } else {
            ""
        },
        quoted(scene_name),
        quoted(&o.family.to_string()),
        options.scene_seed,
        quoted(&format!("../../assets/{asset_file}")),
        num(options.mass_kg),
        quoted(&format!("../../assets/hands/{hand_name}")),
        num(options.finger_sigma_mm),
    )
}

/// The silhouette: object black on white, holes white (even-odd fill), anti-aliased;
/// image rows go down, so y is flipped (the loader reads y up the image).
fn render_png(o: &Outline, mm_per_px: f64, margin: u32) -> Result<Vec<u8>, String> {
    let (lo, hi) = super::geom::bbox(&o.vertices_mm);
    let w = ((hi[0] - lo[0]) / mm_per_px).ceil() as u32 + 2 * margin;
    let h = ((hi[1] - lo[1]) / mm_per_px).ceil() as u32 + 2 * margin;
    let m = f64::from(margin);
    let to_px = |p: &[f64; 2]| {
        (
            ((p[0] - lo[0]) / mm_per_px + m) as f32,
            ((hi[1] - p[1]) / mm_per_px + m) as f32,
        )
    };
    let mut pb = PathBuilder::new();
    for ring in std::iter::once(&o.vertices_mm).chain(&o.holes_mm) {
        for (k, p) in ring.iter().enumerate() {
            let (x, y) = to_px(p);
            if k == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        pb.close();
    }
    let path = pb.finish().ok_or("the outline gives an empty path")?;
    let mut mask = Mask::new(w, h).ok_or_else(|| format!("cannot allocate a {w} x {h} image"))?;
    mask.fill_path(&path, FillRule::EvenOdd, true, Transform::identity());
    let grey: Vec<u8> = mask.data().iter().map(|&c| 255 - c).collect();
    let img = GrayImage::from_raw(w, h, grey).ok_or("image buffer size mismatch")?;
    let mut bytes = Cursor::new(Vec::new());
    img.write_to(&mut bytes, ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(bytes.into_inner())
}

fn manifest(
    outlines: &[Outline],
    written: &[WrittenOutline],
    options: &WriteOptions,
) -> Result<String, CorpusError> {
    let seed = outlines
        .first()
        .map(|o| o.seed)
        .filter(|s| outlines.iter().all(|o| o.seed == *s));
    let mut families: Vec<FamilyCount> = Vec::new();
    for f in Family::ALL {
        let of: Vec<&Outline> = outlines.iter().filter(|o| o.family == f).collect();
        if of.is_empty() {
            continue;
        }
        families.push(FamilyCount {
            family: f,
            development: of.iter().filter(|o| o.half() == Half::Development).count(),
            report: of.iter().filter(|o| o.half() == Half::Report).count(),
        });
    }
    let r4 = |x: f64| (x * 1e4).round() / 1e4;
    let rel = |p: &Path| {
        p.components()
            .rev()
            .take(3)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/")
    };
    let entries = outlines
        .iter()
        .zip(written)
        .map(|(o, w)| ManifestEntry {
            name: &o.name,
            family: o.family,
            index: o.index,
            half: o.half(),
            vertices: o.vertices_mm.len(),
            holes: o.holes_mm.len(),
            longest_side_mm: r4(o.longest_side_mm()),
            area_mm2: r4(o.area_mm2()),
            outer_area_mm2: r4(o.outer_area_mm2()),
            description: &o.description,
            scene: rel(&w.scene),
            image_scene: rel(&w.image_scene),
        })
        .collect();
    let m = Manifest {
        schema: MANIFEST_SCHEMA,
        seed,
        count: outlines.len(),
        families,
        mm_per_px: options.mm_per_px,
        split: "half = development for even index within the family, report for odd; tune on development only, report figures on report",
        outlines: entries,
    };
    let mut s = serde_json::to_string_pretty(&m)?;
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_are_float_literals() {
        assert_eq!(num(12.0), "12.0");
        assert_eq!(num(-0.0), "0.0");
        assert_eq!(num(-3.25), "-3.25");
        assert_eq!(num(1.23456), "1.2346");
        assert_eq!(num(-0.00001), "0.0");
    }
}

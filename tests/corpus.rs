//! The generated object corpus: validity, balance, determinism, and that what it writes
//! is read by the loader (vertex assets always; silhouettes without holes too).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use grasplab::corpus::{
    self, CorpusError, DEFAULT_COUNT, Family, Half, Outline, WriteOptions, generate,
    generate_families,
};
use grasplab::model::{Model, ObjectAsset};
use nalgebra::Point2;
use proptest::prelude::*;

/// A path under the system temp dir, unique per test and process, not yet created.
fn temp_dir(name: &str) -> common::Scratch {
    common::temp_path(&format!("corpus-{name}"))
}

fn hand() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/hands/three_finger.toml")
}

fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
        .sum::<f64>()
        * 0.5
}

/// Everything an outline promises, whatever its seed; the reason otherwise.
fn check_outline(o: &Outline) -> Result<(), String> {
    let poly = o.polygon().map_err(|e| format!("{}: {e}", o.name))?;
    if signed_area(&o.vertices_mm) <= 0.0 {
        return Err(format!("{}: outer boundary not counter-clockwise", o.name));
    }
    let side = o.longest_side_mm();
    if !(39.999..=70.001).contains(&side) {
        return Err(format!("{}: longest side {side} mm", o.name));
    }
    let n = o.vertices_mm.len();
    // No needle spikes or hairline slits: every interior angle within 12°-348°.
    let v = &o.vertices_mm;
    for i in 0..n {
        let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let turn = (u[0] * w[1] - u[1] * w[0]).atan2(u[0] * w[0] + u[1] * w[1]);
        if turn.abs().to_degrees() > 168.0 + 1e-6 {
            return Err(format!(
                "{}: vertex {i} turns {:.1}°",
                o.name,
                turn.to_degrees()
            ));
        }
    }
    if o.family == Family::Smooth && !(500..=5000).contains(&n) {
        return Err(format!("{}: {n} vertices", o.name));
    }
    if o.family == Family::Convex && (!(3..=12).contains(&n) || !poly.is_convex()) {
        return Err(format!("{}: not a convex 3-12-gon", o.name));
    }
    if (o.family == Family::Holed) == o.holes_mm.is_empty() {
        return Err(format!("{}: {} holes", o.name, o.holes_mm.len()));
    }
    for h in &o.holes_mm {
        let hp = grasplab::geometry::Polygon::new(
            h.iter()
                .map(|p| Point2::new(p[0] * 1e-3, p[1] * 1e-3))
                .collect(),
        )
        .map_err(|e| format!("{}: hole {e}", o.name))?;
        if signed_area(h) >= 0.0 {
            return Err(format!("{}: hole not clockwise", o.name));
        }
        if !hp.vertices().iter().all(|&p| poly.contains(p)) {
            return Err(format!(
                "{}: a hole is not inside the outer boundary",
                o.name
            ));
        }
        let wall = hp
            .vertices()
            .iter()
            .map(|&p| poly.distance_to_boundary_m(p))
            .fold(f64::INFINITY, f64::min);
        if wall < 2.999e-3 {
            return Err(format!(
                "{}: a hole is {:.2} mm from the boundary",
                o.name,
                wall * 1e3
            ));
        }
    }
    // Centred on the outer boundary's centroid (to the rounding), as the image loader
    // centres a silhouette, so both assets of an outline sit in the same place.
    let c = poly.centroid();
    if c.coords.norm() > 1e-6 {
        return Err(format!("{}: centroid at {:?} m", o.name, c));
    }
    Ok(())
}

#[test]
fn default_corpus_is_valid_and_balanced_over_families_and_halves() {
    let outlines = generate(1, DEFAULT_COUNT).unwrap();
    assert!(outlines.len() >= 300);
    assert_eq!(outlines.len(), DEFAULT_COUNT);
    let mut per: BTreeMap<Family, [usize; 2]> = BTreeMap::new();
    for o in &outlines {
        check_outline(o).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(o.name, format!("{}_{:03}", o.family, o.index));
        let k = usize::from(o.half() == Half::Report);
        per.entry(o.family).or_default()[k] += 1;
    }
    assert_eq!(per.len(), Family::ALL.len(), "{per:?}");
    for (f, [dev, rep]) in &per {
        assert_eq!(dev, rep, "{f}: {dev} development, {rep} report");
        assert_eq!(dev + rep, DEFAULT_COUNT / Family::ALL.len());
    }
    let mut names: Vec<&str> = outlines.iter().map(|o| o.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), outlines.len());
    // Short edges really are shorter than a fingertip's diameter (10 mm).
    for o in outlines.iter().filter(|o| o.family == Family::ShortEdges) {
        let v = &o.vertices_mm;
        let short = (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            })
            .filter(|l| (1.99..=8.01).contains(l))
            .count();
        assert!(short >= 3, "{}: {short} short edges", o.name);
    }
}

#[test]
fn generation_is_deterministic_and_depends_on_the_seed() {
    let a = generate(7, 60).unwrap();
    let b = generate(7, 60).unwrap();
    assert_eq!(a, b);
    let c = generate(8, 60).unwrap();
    for (x, y) in a.iter().zip(&c) {
        assert_eq!(x.name, y.name);
        assert_ne!(x.vertices_mm, y.vertices_mm, "{}", x.name);
    }
    // An outline depends on (seed, family, index) only: a subset gives the same ones.
    let holed = generate_families(7, 6, &[Family::Holed]).unwrap();
    let from_all: Vec<&Outline> = a.iter().filter(|o| o.family == Family::Holed).collect();
    assert_eq!(from_all.len(), 6);
    for (x, y) in from_all.into_iter().zip(&holed) {
        assert_eq!(x, y);
    }
}

#[test]
fn bad_family_lists_are_refused() {
    assert!(matches!(
        generate_families(1, 10, &[]),
        Err(CorpusError::NoFamilies)
    ));
    assert!(matches!(
        generate_families(1, 10, &[Family::Star, Family::Star]),
        Err(CorpusError::DuplicateFamily(Family::Star))
    ));
    let e = "blobs".parse::<Family>().unwrap_err();
    assert!(e.to_string().contains("blobs"), "{e}");
}

/// Every file under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push(p.strip_prefix(base).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

#[test]
fn the_same_seed_writes_byte_identical_files() {
    let outlines = generate(5, 40).unwrap();
    let (d1, d2, d3) = (temp_dir("same-a"), temp_dir("same-b"), temp_dir("other"));
    let options = WriteOptions::new(hand());
    corpus::write(&d1, &outlines, &options).unwrap();
    corpus::write(&d2, &generate(5, 40).unwrap(), &options).unwrap();
    let (f1, f2) = (files(&d1), files(&d2));
    // 5 files per outline, the hand, corpus.json.
    assert_eq!(f1.len(), 5 * 40 + 2);
    assert_eq!(f1, f2);
    for f in &f1 {
        let (a, b) = (
            std::fs::read(d1.join(f)).unwrap(),
            std::fs::read(d2.join(f)).unwrap(),
        );
        assert!(a == b, "{} differs", f.display());
    }
    corpus::write(&d3, &generate(6, 40).unwrap(), &options).unwrap();
    for f in [
        "corpus.json",
        "assets/star_000.toml",
        "images/holed_000.png",
    ] {
        assert_ne!(
            std::fs::read(d1.join(f)).unwrap(),
            std::fs::read(d3.join(f)).unwrap(),
            "{f} does not depend on the seed"
        );
    }
    // A non-empty directory is refused, a previous corpus replaced only when asked.
    let again = corpus::write(&d1, &outlines, &options);
    assert!(
        matches!(again, Err(CorpusError::NotEmpty { corpus: true, .. })),
        "{again:?}"
    );
    let mut replace = options.clone();
    replace.replace = true;
    corpus::write(&d1, &outlines[..10], &replace).unwrap();
    assert_eq!(
        files(&d1).len(),
        5 * 10 + 2,
        "stale files survived the replace"
    );
    for d in [d1, d2, d3] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn written_scenes_load_and_silhouettes_show_the_holes() {
    let outlines = generate(1, DEFAULT_COUNT).unwrap();
    let dir = temp_dir("load");
    let written = corpus::write(&dir, &outlines, &WriteOptions::new(hand())).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&written.manifest).unwrap()).unwrap();
    assert_eq!(json["seed"], 1);
    assert_eq!(json["count"], DEFAULT_COUNT);
    assert_eq!(json["outlines"].as_array().unwrap().len(), DEFAULT_COUNT);

    // Every 7th outline: 7 is prime to the 10 families, so the sample covers all of them.
    // GRASPLAB_CORPUS_ALL=1 loads every scene and lists what the loader refuses.
    let all = std::env::var_os("GRASPLAB_CORPUS_ALL").is_some();
    let mut sampled = BTreeMap::<Family, usize>::new();
    let mut image_refusals = Vec::new();
    for (o, w) in outlines
        .iter()
        .zip(&written.outlines)
        .step_by(if all { 1 } else { 7 })
    {
        assert_eq!(o.name, w.name);
        assert!(
            w.scene
                .starts_with(dir.join("scenes").join(o.half().as_str()))
        );
        let m = Model::load(&w.scene).unwrap_or_else(|e| panic!("{}: {e}", o.name));
        assert_eq!(m.name, o.name);
        assert_eq!(m.seed, 1);
        assert!((m.object.mass_kg - 0.1).abs() < 1e-12);
        assert!((m.errors.finger_sigma_m - 3e-3).abs() < 1e-12);
        // The written numbers are exactly the validated ones.
        let asset = ObjectAsset::load(&w.asset).unwrap();
        assert_eq!(asset.polygon, o.polygon().unwrap(), "{}", o.name);
        *sampled.entry(o.family).or_default() += 1;

        let image = image::open(&w.image).unwrap().to_luma8();
        assert_eq!(
            image.get_pixel(0, 0).0[0],
            255,
            "{}: margin not white",
            o.name
        );
        for h in &o.holes_mm {
            // The hole's centroid is inside every generated hole (rings, slots, convex
            // counters), and is white in the silhouette.
            let c = h.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
            let c = [c[0] / h.len() as f64, c[1] / h.len() as f64];
            let (lo_x, hi_y) = o
                .vertices_mm
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[0]), b.max(p[1]))
                });
            let px = ((c[0] - lo_x) / 0.25 + 10.0) as u32;
            let py = ((hi_y - c[1]) / 0.25 + 10.0) as u32;
            assert!(
                image.get_pixel(px, py).0[0] > 200,
                "{}: hole not white",
                o.name
            );
        }

        match Model::load(&w.image_scene) {
            Ok(m) => {
                // The silhouette gives back the outline: same area within a few percent.
                let a = m.object.asset.polygon.area_m2() * 1e6;
                let rel = (a - o.outer_area_mm2()).abs() / o.outer_area_mm2();
                assert!(
                    rel < 0.03,
                    "{}: image area {a:.1} vs {:.1} mm²",
                    o.name,
                    o.outer_area_mm2()
                );
            }
            // Silhouettes with holes may be refused while the loader cannot represent
            // holes; nothing is asserted about them, so a loader that learns holes passes.
            Err(e) if !o.holes_mm.is_empty() => {
                if all {
                    eprintln!("refused (holed): {}: {e}", o.name);
                }
            }
            Err(e) => image_refusals.push(format!("{}: {e}", o.name)),
        }
    }
    assert_eq!(sampled.len(), Family::ALL.len(), "{sampled:?}");
    assert!(sampled.values().sum::<usize>() >= 40);
    assert!(
        image_refusals.is_empty(),
        "image scenes refused:\n{}",
        image_refusals.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_binary_writes_a_corpus_and_refuses_bad_arguments_in_one_line() {
    let bin = env!("CARGO_BIN_EXE_corpus");
    let dir = temp_dir("cli");
    let out = Command::new(bin)
        .args([
            "--seed",
            "3",
            "--count",
            "20",
            "--family",
            "star,holed",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("star") && stdout.contains("holed"),
        "{stdout}"
    );
    assert!(
        stdout.contains("10 outlines (5 development, 5 report)"),
        "{stdout}"
    );
    assert!(dir.join("scenes/report/holed_009.toml").is_file());
    assert!(!dir.join("assets/convex_000.toml").exists());

    for bad in [
        vec!["--out", "x", "--family", "blob"],
        vec!["--out", "x", "--count", "0"],
        vec!["--count", "3"],
        vec!["--out", "x", "--seed", "-1"],
    ] {
        let out = Command::new(bin).args(&bad).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{bad:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{bad:?}: {stderr}");
    }
    // Writing over the corpus just written is refused (one line, exit 1).
    let out = Command::new(bin).arg("--out").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim().lines().count(),
        1
    );
    let _ = std::fs::remove_dir_all(&dir);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// No seed makes the generator fail, panic, or give an outline that breaks a promise.
    #[test]
    fn any_seed_gives_valid_outlines(seed in any::<u64>()) {
        let outlines = generate(seed, 40).unwrap();
        prop_assert_eq!(outlines.len(), 40);
        for o in &outlines {
            if let Err(e) = check_outline(o) {
                return Err(TestCaseError::fail(e));
            }
        }
    }
}

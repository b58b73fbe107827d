//! Hostile input (issue 15): one test per class of bad input a new user or a careless
//! script produced, so none comes back: crashes, hangs, writes outside `--out`, partial
//! files, values accepted silently, physically meaningless values, usage errors. Plus a
//! proptest suite over the scene schema with out-of-range values: always an error naming
//! the key, never a panic.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use grasplab::model::{Model, ModelError, ObjectAsset};
use proptest::prelude::*;

const HAND: &str = include_str!("../assets/hands/three_finger.toml");
const BOX: &str = "name = \"b\"\nvertices_mm = [[-25,-20],[25,-20],[25,20],[-25,20]]\n";

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

/// A directory with `box.toml` and `hand.toml`.
fn assets_dir(name: &str) -> common::Scratch {
    let dir = common::temp_dir(&format!("hostile-{name}"));
    common::write(&dir, "box.toml", BOX);
    common::write(&dir, "hand.toml", HAND);
    dir
}

fn scene_text(extra_object: &str, extra: &str) -> String {
    format!(
        "[object]\nasset = \"box.toml\"\nmass_kg = 0.1\n{extra_object}\n[hand]\nasset = \"hand.toml\"\n{extra}\n"
    )
}

fn load(dir: &Path, text: &str) -> Result<Model, ModelError> {
    Model::load(&common::write(dir, "scene.toml", text))
}

/// The key of an `Invalid` error, or the message of any other.
fn key_of(e: &ModelError) -> String {
    match e {
        ModelError::Invalid { key, .. } => key.clone(),
        other => other.to_string(),
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// One line on stderr, containing every `want`.
fn assert_one_line(o: &Output, code: i32, want: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for w in want {
        assert!(err.contains(w), "missing `{w}`: {err}");
    }
}

/// Every file under `dir`, relative.
fn files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in rd {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files_under(&p));
        } else {
            out.push(p.display().to_string());
        }
    }
    out
}

// ---- crashes (memory) --------------------------------------------------------------

#[test]
fn huge_trial_counts_are_refused_before_anything_runs() {
    let scene = common::root().join("scenes/default.toml");
    let o = sim()
        .arg(&scene)
        .args(["--trials", "18446744073709551615"])
        .output()
        .unwrap();
    assert_one_line(&o, 2, &["--trials", "1 to 10000"]);
    // Within the per-scene cap but beyond the run's: 12 σ x 2 modes x 10000.
    let o = sim()
        .arg(common::root().join("scenes/box.toml"))
        .args([
            "--sweep",
            "0,1,2,3,4,5,6,7,8,9,10,11",
            "--trials",
            "10000",
            "--no-rrd",
        ])
        .output()
        .unwrap();
    assert_one_line(&o, 1, &["240000 trials", "at most 100000"]);
}

#[test]
fn oversized_files_and_devices_are_refused_before_reading() {
    let dir = assets_dir("big");
    // A 49 MB array cost 3.4 GB while parsing: the file size is checked first.
    let big = format!(
        "{}[grasp]\ncontacts = [{{edge = 0}}, {{edge = 1}}, {{edge = 2}}]\nforces_n = [{}1]\n",
        scene_text("", ""),
        "1,".repeat(600_000)
    );
    let e = load(&dir, &big).unwrap_err().to_string();
    assert!(e.contains("bytes, more than the 1048576 bytes"), "{e}");
    #[cfg(unix)]
    {
        let text = scene_text("", "").replace("box.toml", "/dev/zero");
        let e = load(&dir, &text).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("a device"), "{e}");
        let p = common::write(
            &dir,
            "img.toml",
            "name = \"x\"\nimage = \"/dev/urandom\"\nmm_per_px = 0.25\n",
        );
        let e = ObjectAsset::load(&p).unwrap_err().to_string();
        assert!(e.contains("a device"), "{e}");
    }
}

/// A PNG whose header claims `w` x `h` (the pixel data need not be there: the header is
/// checked before decoding).
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        out.extend(&body);
        out.extend(crc32(&body).to_be_bytes());
    }
    fn crc32(b: &[u8]) -> u32 {
        let mut c = !0u32;
        for &x in b {
            c ^= u32::from(x);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([1, 0, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    // The decoder reads the header up to the first IDAT: give it one (an empty stream).
    chunk(
        &mut out,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut out, b"IEND", &[]);
    out
}

#[test]
fn a_decompression_bomb_is_refused_from_its_header() {
    let start = std::time::Instant::now();
    let e = grasplab::vision::silhouette_from_png_bytes(
        &png_header_only(20_000, 20_000),
        "bomb.png",
        0.25,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("20000x20000") && e.contains("at most 4096"),
        "{e}"
    );
    let e =
        grasplab::vision::silhouette_from_png_bytes(&png_header_only(4096, 4096), "b.png", 0.25)
            .unwrap_err()
            .to_string();
    assert!(e.contains("4194304 px in all"), "{e}");
    assert!(start.elapsed().as_secs_f64() < 1.0);
}

// ---- hangs -------------------------------------------------------------------------

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = assets_dir("fifo");
    let fifo = dir.join("scene.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("mkfifo unavailable; skipped");
        return;
    }
    let e = Model::load(&fifo).unwrap_err().to_string();
    assert!(e.contains("a FIFO"), "{e}");
}

#[test]
fn unbounded_times_and_duplicate_sweep_points_are_refused() {
    let dir = assets_dir("times");
    for (extra, key) in [
        ("[trial.squeeze]\nhold_s = 1e9", "trial.squeeze.hold_s"),
        (
            "[trial.disturbance]\nramp_s = 1e6",
            "trial.disturbance.ramp_s",
        ),
        ("[trial.support]\nsettle_s = 61", "trial.support.settle_s"),
        (
            "[trial.approach]\nspeed_mm_s = 1e-300",
            "trial.approach.speed_mm_s",
        ),
        // Each in range, together hours of simulation.
        (
            "[trial]\ndt_s = 1e-5\n[trial.disturbance]\ndirections = 64\nhold_s = 10",
            "trial.dt_s",
        ),
    ] {
        let e = load(&dir, &scene_text("", extra)).unwrap_err();
        assert_eq!(key_of(&e), key, "{extra}: {e}");
    }
    let zeros = vec!["0"; 5000].join(",");
    let o = sim()
        .arg(common::root().join("scenes/box.toml"))
        .args(["--sweep", &zeros])
        .output()
        .unwrap();
    assert_one_line(&o, 2, &["--sweep", "given twice"]);
}

// ---- writes outside --out, shared output directories ----------------------------------

#[test]
fn unsafe_scene_names_are_refused_at_load() {
    let dir = assets_dir("names");
    let long = "n".repeat(300);
    for bad in [
        "../../../x",
        "/abs/path",
        "a/b",
        ".hidden",
        "",
        "spa ce",
        long.as_str(),
        "é",
    ] {
        let text = format!("name = \"{bad}\"\n{}", scene_text("", ""));
        let e = load(&dir, &text).unwrap_err();
        assert_eq!(key_of(&e), "name", "{bad}: {e}");
    }
    let ok = format!("name = \"box_2-b.v1\"\n{}", scene_text("", ""));
    load(&dir, &ok).unwrap();
    // A file stem that cannot be a name asks for one.
    let p = common::write(&dir, "my scene.toml", &scene_text("", ""));
    let e = Model::load(&p).unwrap_err().to_string();
    assert!(e.contains("set `name`"), "{e}");
}

#[test]
fn two_scenes_of_one_name_and_an_unwritable_out_are_refused_before_a_trial() {
    let dir = assets_dir("dupname");
    let a = common::write(
        &dir,
        "a.toml",
        &format!("name = \"same\"\n{}", scene_text("", "")),
    );
    let b = common::write(
        &dir,
        "b.toml",
        &format!("name = \"same\"\n{}", scene_text("", "")),
    );
    let out = dir.join("out");
    let o = sim()
        .arg(&a)
        .arg(&b)
        .args(["--no-rrd", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_one_line(&o, 1, &["a.toml", "b.toml", "`same`"]);
    assert!(!out.exists());
    // --out naming a file: refused at once, not after the trial.
    let file = common::write(&dir, "not-a-dir", "");
    let start = std::time::Instant::now();
    let o = sim().arg(&a).arg("--out").arg(&file).output().unwrap();
    assert_one_line(&o, 1, &["not-a-dir", "not a directory"]);
    assert!(start.elapsed().as_secs_f64() < 5.0);
    // A scene named like a suite file would collide with it.
    let c = common::write(
        &dir,
        "c.toml",
        &format!("name = \"results.json\"\n{}", scene_text("", "")),
    );
    let o = sim()
        .arg(&a)
        .arg(&c)
        .args(["--no-rrd", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_one_line(&o, 1, &["results.json", "rename"]);
}

// ---- partial files -------------------------------------------------------------------

#[test]
fn a_failed_trial_leaves_no_partial_recording_or_directory() {
    let dir = assets_dir("partial");
    // Loads, then fails in the trial: the camera's noise drowns the outline.
    let scene = common::write(
        &dir,
        "noisy.toml",
        &scene_text("", "[camera.sensor]\nnoise_sigma_grey = 128\n"),
    );
    let out = dir.join("out").join("deeper");
    let o = sim().arg(&scene).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(
        !dir.join("out").exists(),
        "{:?}",
        files_under(&dir.join("out"))
    );
    assert_eq!(
        files_under(&dir)
            .iter()
            .filter(|f| f.contains(".partial") || f.ends_with(".rrd"))
            .count(),
        0
    );
}

// ---- accepted silently ---------------------------------------------------------------

#[test]
fn extra_array_elements_bad_vision_and_outward_normals_are_refused() {
    let dir = assets_dir("silent");
    let e = load(
        &dir,
        &scene_text("position_mm = [1, 2, \"junk\", {a = 1}]", ""),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("`object.position_mm`") && msg.contains("exactly 2 numbers, found 4"),
        "{msg}"
    );
    let e = load(&dir, &scene_text("position_mm = [1]", "")).unwrap_err();
    assert!(e.to_string().contains("found 1"), "{e}");
    // Every fixed-length key of the hand too.
    let hand = HAND.replacen("base_mm = [0.0, 90.0]", "base_mm = [0.0, 90.0, 7]", 1);
    common::write(&dir, "hand3.toml", &hand);
    let text = scene_text("", "").replace("hand.toml", "hand3.toml");
    let e = load(&dir, &text).unwrap_err().to_string();
    assert!(e.contains("hand3.toml") && e.contains("found 3"), "{e}");
    // Vision is validated at load even when the scene's own grasp never uses it.
    let grasp = "[grasp]\ncontacts = [{edge = 0}, {edge = 1}, {edge = 2}]\n";
    let e = load(
        &dir,
        &scene_text("", &format!("{grasp}[vision]\ntolerance_px = -1\n")),
    )
    .unwrap_err();
    assert_eq!(key_of(&e), "vision.tolerance_px", "{e}");
    // A contact normal pointing out of the object (the box's bottom edge has inward +y).
    let out =
        "[grasp]\ncontacts = [{point_mm = [0, -20], normal = [0, -1]}, {edge = 1}, {edge = 2}]\n";
    let e = load(&dir, &scene_text("", out)).unwrap_err();
    assert_eq!(key_of(&e), "grasp.contacts[0].normal", "{e}");
    assert!(e.to_string().contains("points out of the object"), "{e}");
    let inward = out.replace("normal = [0, -1]", "normal = [0, 1]");
    load(&dir, &scene_text("", &inward)).unwrap();
}

// ---- physically meaningless values ---------------------------------------------------

#[test]
fn meaningless_scene_values_are_refused_with_unit_and_range() {
    let dir = assets_dir("meaningless");
    let object = |line: &str| {
        format!("[object]\nasset = \"box.toml\"\n{line}\n[hand]\nasset = \"hand.toml\"\n")
    };
    let cases = [
        (object("mass_kg = 1e-300"), "object.mass_kg", "kg"),
        (object("mass_kg = 1e300"), "object.mass_kg", "kg"),
        (
            object("density_kg_m2 = 1e300"),
            "object.density_kg_m2",
            "kg/m²",
        ),
        (
            scene_text("", "[trial.squeeze]\nforce_n = 1e30"),
            "trial.squeeze.force_n",
            "N",
        ),
        (
            scene_text("", "[trial.disturbance]\nforce_n = 1e300"),
            "trial.disturbance.force_n",
            "N",
        ),
        (
            scene_text("position_mm = [1e300, 0]", ""),
            "object.position_mm[0]",
            "mm",
        ),
        (
            scene_text("", "").replace(
                "asset = \"hand.toml\"",
                "asset = \"hand.toml\"\npalm_position_mm = [0, 1e300]",
            ),
            "hand.palm_position_mm[1]",
            "mm",
        ),
    ];
    for (text, key, unit) in cases {
        let e = load(&dir, &text).unwrap_err();
        assert_eq!(key_of(&e), key, "{text}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("must lie in") && msg.contains(&format!(" {unit}, got")),
            "{msg}"
        );
        assert!(msg.contains("scene.toml"), "{msg}");
    }
}

#[test]
fn meaningless_hand_values_are_refused() {
    let dir = assets_dir("hand-values");
    let cases: [(&str, &str, &str); 6] = [
        (
            "fingertip_radius_mm = 5.0",
            "fingertip_radius_mm = 1e6",
            "fingertip_radius_mm",
        ),
        (
            "fingertip_mass_kg = 0.005",
            "fingertip_mass_kg = 1e30",
            "fingertip_mass_kg",
        ),
        (
            "links_mm = [40, 35, 20]",
            "links_mm = [1e9, 35, 20]",
            "fingers[0].links_mm[0]",
        ),
        (
            "links_mm = [40, 35, 20]",
            "links_mm = [1e-12, 1e-12, 1e-12]",
            "fingers[0].links_mm[0]",
        ),
        (
            "base_mm = [-77.942, -45.0]",
            "base_mm = [0.0, 90.0]",
            "fingers[1].base_mm",
        ),
        (
            "max_torque_nm = 1.0",
            "max_torque_nm = 1e300",
            "motor.max_torque_nm",
        ),
    ];
    for (from, to, key) in cases {
        assert!(HAND.contains(from), "{from}");
        common::write(&dir, "bad_hand.toml", &HAND.replacen(from, to, 1));
        let text = scene_text("", "").replace("hand.toml", "bad_hand.toml");
        let e = load(&dir, &text).unwrap_err();
        assert_eq!(key_of(&e), key, "{to}: {e}");
        assert!(e.to_string().contains("bad_hand.toml"), "{e}");
    }
}

#[test]
fn meaningless_outlines_are_refused_quickly() {
    let dir = assets_dir("outlines");
    let start = std::time::Instant::now();
    let many: Vec<String> = (0..100_000)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 100_000.0;
            format!("[{:.3},{:.3}]", 30.0 * a.cos(), 30.0 * a.sin())
        })
        .collect();
    let p = common::write(
        &dir,
        "many.toml",
        &format!("name = \"m\"\nvertices_mm = [{}]\n", many.join(",")),
    );
    let e = ObjectAsset::load(&p).unwrap_err().to_string();
    // Over the file cap already; a compact file of many vertices meets the vertex cap.
    assert!(e.contains("bytes") || e.contains("vertices"), "{e}");
    let few: Vec<String> = (0..20_001)
        .map(|i| format!("[{},{}]", i % 7, i / 7 % 5))
        .collect();
    let p = common::write(
        &dir,
        "few.toml",
        &format!("name = \"m\"\nvertices_mm = [{}]\n", few.join(",")),
    );
    let e = ObjectAsset::load(&p).unwrap_err().to_string();
    assert!(e.contains("20001 vertices, more than the 20000"), "{e}");
    assert!(start.elapsed().as_secs_f64() < 5.0);
    for (text, key) in [
        (
            "vertices_mm = [[0,0],[1e200,0],[0,1e200]]",
            "vertices_mm[1][0]",
        ),
        ("vertices_mm = [[0,0],[1e-6,0],[0,1e-6]]", "vertices_mm"),
        (
            "vertices_mm = [[0,0],[1000,0],[0,1000],[-1000,0]]",
            "vertices_mm",
        ),
        ("image = \"x.png\"\nmm_per_px = 1e300", "mm_per_px"),
    ] {
        let p = common::write(&dir, "o.toml", &format!("name = \"o\"\n{text}\n"));
        let e = ObjectAsset::load(&p).unwrap_err();
        assert_eq!(key_of(&e), key, "{text}: {e}");
    }
}

// ---- usage errors and messages ---------------------------------------------------------

#[test]
fn usage_errors_are_one_line_with_exit_2_as_help_says() {
    let scene = common::root().join("scenes/default.toml");
    let o = sim().arg(&scene).args(["--seed", "-1"]).output().unwrap();
    assert_one_line(&o, 2, &["--seed expects a non-negative integer"]);
    let o = sim().arg("--no-such-flag").arg(&scene).output().unwrap();
    assert_one_line(&o, 2, &["--no-such-flag"]);
    let o = sim().output().unwrap();
    assert_one_line(&o, 2, &["<SCENES>"]);
    let help = sim().arg("--help").output().unwrap();
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("2 on a command-line usage error"), "{text}");
}

#[test]
fn sweep_takes_one_argument_so_the_scene_after_it_is_a_scene() {
    let out = common::temp_dir("hostile-sweep");
    let o = sim()
        .args(["--sweep", "0"])
        .arg(common::root().join("scenes/box.toml"))
        .args(["--loop", "open", "--no-rrd", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
}

#[test]
fn a_scene_given_as_an_asset_says_what_it_was_read_as() {
    let dir = assets_dir("role");
    let scene = common::write(&dir, "scene.toml", &scene_text("", ""));
    let text = scene_text("", "").replace("box.toml", "scene.toml");
    let outer = common::write(&dir, "outer.toml", &text);
    let e = Model::load(&outer).unwrap_err().to_string();
    assert!(
        e.contains("while reading object asset") && e.contains(&scene.display().to_string()),
        "{e}"
    );
}

#[test]
fn a_runtime_error_is_said_once() {
    let dir = assets_dir("once");
    let scene = common::write(
        &dir,
        "noisy.toml",
        &scene_text("", "[camera.sensor]\nnoise_sigma_grey = 128\n"),
    );
    let o = sim()
        .arg(&scene)
        .arg("--no-rrd")
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // No part of the message is repeated.
    let body = err.trim().trim_start_matches("error: ");
    let parts: Vec<&str> = body.split(": ").collect();
    for (i, p) in parts.iter().enumerate() {
        assert!(
            !parts[i + 1..].contains(p) || p.len() < 3,
            "`{p}` repeats: {err}"
        );
    }
}

// ---- the scene schema, out of range ------------------------------------------------------

/// (section, key, lowest accepted, highest accepted): numeric scene keys.
const SCENE_KEYS: [(&str, &str, f64, f64); 24] = [
    ("object", "mass_kg", 1e-3, 50.0),
    ("object", "friction", 0.0, 10.0),
    ("object", "angle_deg", -360.0, 360.0),
    ("hand", "palm_angle_deg", -360.0, 360.0),
    ("trial", "dt_s", 1e-5, 0.02),
    ("trial", "length_unit_m", 1e-4, 10.0),
    ("trial", "contact_frequency_hz", 1.0, 1e5),
    ("trial", "contact_damping_ratio", 0.0, 1e3),
    ("trial.approach", "speed_mm_s", 1.0, 1000.0),
    ("trial.approach", "contact_force_n", 1e-4, 10.0),
    ("trial.squeeze", "force_n", 1e-3, 100.0),
    ("trial.squeeze", "ramp_s", 1e-3, 60.0),
    ("trial.squeeze", "hold_s", 0.0, 60.0),
    ("trial.support", "friction", 0.0, 10.0),
    ("trial.support", "settle_s", 0.0, 60.0),
    ("trial.support", "linear_damping_per_s", 0.0, 1e4),
    ("trial.disturbance", "force_n", 0.0, 100.0),
    ("trial.disturbance", "torque_nm", 0.0, 10.0),
    ("trial.disturbance", "relax_s", 0.0, 60.0),
    ("trial.tolerance", "max_speed_m_s", 0.0, 1000.0),
    ("errors", "finger_sigma_mm", 0.0, 50.0),
    ("errors", "object_sigma_deg", 0.0, 45.0),
    ("closed_loop", "retract_mm", 0.1, 50.0),
    ("closed_loop", "probe_step_mm", 0.0, 50.0),
];

/// A value outside [lo, hi]: below, above, or not finite.
fn outside(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        (1e-9f64..1e12).prop_map(move |d| lo - d.max(lo.abs() * 1e-9)),
        (1e-9f64..1e300).prop_map(move |d| hi + d.max(hi.abs() * 1e-9)),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
    ]
}

fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:e}")
    }
}

/// The scene with `key = value` in `section` (object and hand keys go into their tables).
fn scene_with(section: &str, key: &str, value: &str) -> String {
    let base = "[object]\nasset = \"box.toml\"\n";
    let mass = if key == "mass_kg" {
        ""
    } else {
        "mass_kg = 0.1\n"
    };
    match section {
        "object" => format!("{base}{mass}{key} = {value}\n[hand]\nasset = \"hand.toml\"\n"),
        "hand" => format!("{base}{mass}[hand]\nasset = \"hand.toml\"\n{key} = {value}\n"),
        s => format!("{base}{mass}[hand]\nasset = \"hand.toml\"\n[{s}]\n{key} = {value}\n"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn out_of_range_values_are_errors_naming_the_key(
        (which, v) in (0..SCENE_KEYS.len()).prop_flat_map(|w| {
            let (_, _, lo, hi) = SCENE_KEYS[w];
            (Just(w), outside(lo, hi))
        }),
    ) {
        let (section, key, _, _) = SCENE_KEYS[which];
        let dir = assets_dir("prop");
        let text = scene_with(section, key, &toml_float(v));
        let path = dir.join(format!("s{which}.toml"));
        let r = Model::parse(&path, &text);
        let dotted = format!("{section}.{key}");
        match r {
            Err(ModelError::Invalid { key: k, reason, .. }) => {
                prop_assert_eq!(&k, &dotted, "{}", reason);
                prop_assert!(reason.contains("must"), "{}", reason);
            }
            other => prop_assert!(false, "{dotted} = {v}: {other:?}"),
        }
    }

    #[test]
    fn any_values_in_any_keys_never_panic(
        picks in proptest::collection::vec((0..SCENE_KEYS.len(), any::<f64>()), 1..6),
    ) {
        let dir = assets_dir("any");
        // One table per section, the picked keys in it.
        let mut sections: std::collections::BTreeMap<&str, std::collections::BTreeMap<&str, f64>> =
            Default::default();
        for (i, v) in picks {
            let (s, k, _, _) = SCENE_KEYS[i];
            sections.entry(s).or_default().insert(k, v);
        }
        let mut text = String::from("[object]\nasset = \"box.toml\"\n");
        let obj = sections.remove("object").unwrap_or_default();
        if !obj.contains_key("mass_kg") {
            text.push_str("mass_kg = 0.1\n");
        }
        for (k, v) in obj {
            text.push_str(&format!("{k} = {}\n", toml_float(v)));
        }
        text.push_str("[hand]\nasset = \"hand.toml\"\n");
        for (k, v) in sections.remove("hand").unwrap_or_default() {
            text.push_str(&format!("{k} = {}\n", toml_float(v)));
        }
        for (s, keys) in sections {
            text.push_str(&format!("[{s}]\n"));
            for (k, v) in keys {
                text.push_str(&format!("{k} = {}\n", toml_float(v)));
            }
        }
        let _ = Model::parse(&dir.join("any.toml"), &text);
    }
}

//! Bad input gives a clear error naming the file, the key and the reason; never a panic.

mod common;

use grasplab::model::{Model, ModelError};

const HAND: &str = include_str!("../assets/hands/three_finger.toml");

fn scene_text(object_asset: &str, hand_asset: &str, extra: &str) -> String {
    format!(
        r#"
[object]
asset = "{object_asset}"
mass_kg = 0.1
[hand]
asset = "{hand_asset}"
{extra}
"#
    )
}

fn load_in(dir: &std::path::Path, scene: &str) -> Result<Model, ModelError> {
    let path = common::write(dir, "scene.toml", scene);
    Model::load(&path)
}

fn box_dir(name: &str) -> common::Scratch {
    let dir = common::temp_dir(name);
    common::write(
        &dir,
        "box.toml",
        "name = \"b\"\nvertices_mm = [[0,0],[10,0],[10,10],[0,10]]\n",
    );
    common::write(&dir, "hand.toml", HAND);
    dir
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let dir = box_dir("malformed");
    let err = load_in(&dir, "[object]\nasset = \"box.toml\"\nmass_kg = = 3\n").unwrap_err();
    let msg = err.to_string();
    match err {
        ModelError::Parse { line, column, .. } => {
            assert_eq!(line, 3, "{msg}");
            assert!(column > 1, "{msg}");
        }
        other => panic!("expected a parse error, got {other}"),
    }
    assert!(msg.contains("scene.toml:3:"), "{msg}");
}

#[test]
fn unknown_key_is_named() {
    let dir = box_dir("unknown");
    let err = load_in(
        &dir,
        &scene_text("box.toml", "hand.toml", "[trial]\ndt = 0.001\n"),
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::Parse { .. }), "{msg}");
    assert!(msg.contains("unknown field `dt`"), "{msg}");
    assert!(msg.contains("scene.toml"), "{msg}");
}

#[test]
fn wrong_type_is_named() {
    let dir = box_dir("wrongtype");
    let err = load_in(
        &dir,
        &scene_text("box.toml", "hand.toml", "[trial]\ndt_s = \"fast\"\n"),
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("scene.toml:"), "{msg}");
    assert!(msg.contains("string") || msg.contains("float"), "{msg}");
}

#[test]
fn missing_asset_names_the_path() {
    let dir = box_dir("missing");
    let err = load_in(&dir, &scene_text("nope.toml", "hand.toml", "")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::Io { .. }), "{msg}");
    assert!(msg.contains("nope.toml"), "{msg}");
}

#[test]
fn self_intersecting_polygon_is_rejected() {
    let dir = box_dir("bowtie");
    common::write(
        &dir,
        "bowtie.toml",
        "name = \"bowtie\"\nvertices_mm = [[0,0],[10,10],[10,0],[0,10]]\n",
    );
    let err = load_in(&dir, &scene_text("bowtie.toml", "hand.toml", "")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::Polygon { .. }), "{msg}");
    assert!(
        msg.contains("bowtie.toml") && msg.contains("vertices_mm"),
        "{msg}"
    );
    assert!(msg.contains("not simple"), "{msg}");
}

#[test]
fn zero_area_polygon_is_rejected() {
    let dir = box_dir("flat");
    common::write(
        &dir,
        "flat.toml",
        "name = \"flat\"\nvertices_mm = [[0,0],[10,0],[20,0],[5,0]]\n",
    );
    let err = load_in(&dir, &scene_text("flat.toml", "hand.toml", "")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("flat.toml"), "{msg}");
    assert!(
        msg.contains("zero area") || msg.contains("not simple"),
        "{msg}"
    );
}

#[test]
fn nan_and_negative_mass_are_rejected() {
    let dir = box_dir("mass");
    for (bad, why) in [
        ("nan", "finite"),
        ("-1.0", "must lie in [0.001, 50] kg, got -1"),
        ("0.0", "must lie in [0.001, 50] kg, got 0"),
    ] {
        let text = format!(
            "[object]\nasset = \"box.toml\"\nmass_kg = {bad}\n[hand]\nasset = \"hand.toml\"\n"
        );
        let err = load_in(&dir, &text).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(&err, ModelError::Invalid { key, .. } if key == "object.mass_kg"),
            "{msg}"
        );
        assert!(msg.contains(why), "{bad}: {msg}");
    }
}

#[test]
fn hand_with_a_missing_finger_is_rejected() {
    let dir = box_dir("twofinger");
    // Drop the last [[fingers]] table.
    let cut = HAND.rfind("[[fingers]]").unwrap();
    common::write(&dir, "hand2.toml", &HAND[..cut]);
    let err = load_in(&dir, &scene_text("box.toml", "hand2.toml", "")).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, ModelError::Invalid { key, .. } if key == "fingers"),
        "{msg}"
    );
    assert!(
        msg.contains("hand2.toml") && msg.contains("exactly 3"),
        "{msg}"
    );
}

#[test]
fn out_of_range_values_name_the_key() {
    let dir = box_dir("range");
    let cases = [
        ("[trial]\ndt_s = 0.0\n", "trial.dt_s"),
        (
            "[trial.disturbance]\ndirections = 0\n",
            "trial.disturbance.directions",
        ),
        (
            "[trial.tolerance]\ndrift_mm = 5\ndrop_mm = 4\n",
            "trial.tolerance.drop_mm",
        ),
        (
            "[grasp]\ncontacts = [{edge = 9}, {edge = 0}, {edge = 1}]\n",
            "grasp.contacts[0].edge",
        ),
        (
            "[grasp]\ncontacts = [{point_mm = [3, 3], normal = [0, 1]}, {edge = 0}, {edge = 1}]\n",
            "grasp.contacts[0].point_mm",
        ),
        (
            "[grasp]\ncontacts = [{edge = 0}, {edge = 1}]\n",
            "grasp.contacts",
        ),
    ];
    for (extra, key_want) in cases {
        let err = load_in(&dir, &scene_text("box.toml", "hand.toml", extra)).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(&err, ModelError::Invalid { key, .. } if key == key_want),
            "{extra}: {msg}"
        );
    }
}

#[test]
fn every_shipped_scene_and_asset_loads() {
    let root = common::root();
    let mut n = 0;
    for entry in std::fs::read_dir(root.join("scenes")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            Model::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 2);
    let mut objects = 0;
    for entry in std::fs::read_dir(root.join("assets/objects")).unwrap() {
        let p = entry.unwrap().path();
        grasplab::model::ObjectAsset::load(&p).unwrap_or_else(|e| panic!("{e}"));
        objects += 1;
    }
    assert!(objects >= 8, "ship at least 8 objects, found {objects}");
}

#[test]
fn image_assets_load_through_vision_and_bad_ones_are_named() {
    let root = common::root();
    let asset = grasplab::model::ObjectAsset::load(&root.join("assets/objects/l_shape_image.toml"))
        .unwrap();
    // 50 x 45 mm L with 18 mm arms: 50*18 + (45-18)*18 = 1386 mm².
    let area_mm2 = asset.polygon.area_m2() * 1e6;
    assert!((area_mm2 - 1386.0).abs() < 10.0, "area {area_mm2} mm²");
    assert_eq!(asset.polygon.len(), 6);

    let dir = common::temp_dir("imgasset");
    let p = common::write(&dir, "noscale.toml", "name = \"x\"\nimage = \"l.png\"\n");
    let err = grasplab::model::ObjectAsset::load(&p)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("noscale.toml") && err.contains("mm_per_px"),
        "{err}"
    );
    let p = common::write(
        &dir,
        "missing.toml",
        "name = \"x\"\nimage = \"nope.png\"\nmm_per_px = 0.25\n",
    );
    let err = grasplab::model::ObjectAsset::load(&p)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("missing.toml") && err.contains("nope.png"),
        "{err}"
    );
    let p = common::write(
        &dir,
        "both.toml",
        "name = \"x\"\nimage = \"a.png\"\nmm_per_px = 0.25\nvertices_mm = [[0,0],[1,0],[0,1]]\n",
    );
    let err = grasplab::model::ObjectAsset::load(&p)
        .unwrap_err()
        .to_string();
    assert!(err.contains("either"), "{err}");
}

#[test]
fn bad_errors_and_closed_loop_values_name_their_key() {
    let dir = box_dir("closed-loop-keys");
    for (extra, key) in [
        ("[errors]\nfinger_sigma_mm = -1.0", "errors.finger_sigma_mm"),
        (
            "[errors]\nobject_sigma_deg = nan",
            "errors.object_sigma_deg",
        ),
        (
            "[errors]\ncamera_sigma_mm = 500.0",
            "errors.camera_sigma_mm",
        ),
        (
            "[closed_loop]\ncoding_quality = 0",
            "closed_loop.coding_quality",
        ),
        (
            "[closed_loop]\nsearch_range_px = 0",
            "closed_loop.search_range_px",
        ),
        (
            "[closed_loop]\nmax_iterations = 99",
            "closed_loop.max_iterations",
        ),
        ("[closed_loop]\nmargin_mm = -0.5", "closed_loop.margin_mm"),
        ("[trial.support]\nfriction = -0.1", "trial.support.friction"),
    ] {
        let text = scene_text("box.toml", "hand.toml", extra);
        let err = load_in(&dir, &text).unwrap_err();
        assert!(
            matches!(&err, ModelError::Invalid { key: k, .. } if k == key),
            "{extra}: {err}"
        );
        assert!(err.to_string().contains("scene.toml"), "{err}");
    }
    // An unknown key in the new sections is refused too.
    let text = scene_text("box.toml", "hand.toml", "[closed_loop]\nenabeld = true");
    let msg = load_in(&dir, &text).unwrap_err().to_string();
    assert!(msg.contains("enabeld"), "{msg}");
}

#[test]
fn an_unknown_palm_placement_is_named_with_the_choices() {
    let dir = box_dir("palm_placement");
    let scene = "[object]\nasset = \"box.toml\"\nmass_kg = 0.1\n\
                 [hand]\nasset = \"hand.toml\"\npalm_placement = \"wrist\"\n";
    let msg = load_in(&dir, scene).unwrap_err().to_string();
    assert!(msg.contains("scene.toml:"), "{msg}");
    assert!(msg.contains("hand.palm_placement"), "{msg}");
    assert!(msg.contains("`fixed` or `grasp`"), "{msg}");
}

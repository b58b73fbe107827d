//! The fuzz harness shared by the cargo-fuzz targets (`fuzz_targets/*.rs`, nightly) and
//! the stable regression test (`tests/fuzz_regression.rs`), so both exercise the same
//! entry points: each takes arbitrary bytes and feeds them to one loader. A loader may
//! refuse any input with an error; it must never panic, hang or allocate without bound.
#![allow(dead_code)]

use std::path::Path;

/// A target's entry point: arbitrary bytes in, nothing out (errors are fine, panics not).
pub type Target = fn(&[u8]);

/// Every target: its name (the corpus directory) and its entry point.
pub const TARGETS: [(&str, Target); 4] = [
    ("scene_toml", scene_toml),
    ("hand_toml", hand_toml),
    ("object_toml", object_toml),
    ("png_silhouette", png_silhouette),
];

/// The repository root (this file lives in `fuzz/`).
fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/"))
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// A scene file placed in `scenes/`, so `../assets/...` names the shipped assets.
pub fn scene_toml(data: &[u8]) {
    if let Some(t) = text(data) {
        let dir = if root().join("scenes").is_dir() {
            root().join("scenes")
        } else {
            root().join("../scenes")
        };
        let _ = grasplab::model::Model::parse(&dir.join("fuzz-scene.toml"), t);
    }
}

/// A hand asset.
pub fn hand_toml(data: &[u8]) {
    if let Some(t) = text(data) {
        let _ = grasplab::model::HandModel::parse(Path::new("fuzz-hand.toml"), t);
    }
}

/// An object asset (vertex list, or a silhouette path relative to `assets/objects/`).
pub fn object_toml(data: &[u8]) {
    if let Some(t) = text(data) {
        let dir = if root().join("assets").is_dir() {
            root().join("assets/objects")
        } else {
            root().join("../assets/objects")
        };
        let _ = grasplab::model::ObjectAsset::parse(&dir.join("fuzz-object.toml"), t);
    }
}

/// A PNG (or any image) silhouette at the corpus's scale.
pub fn png_silhouette(data: &[u8]) {
    let _ = grasplab::vision::silhouette_from_png_bytes(data, "fuzz.png", 0.25);
}

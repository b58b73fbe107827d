//! `sim --print-scene`: the printed reference is a scene that loads, and it is the
//! defaults (issue 17).

use std::path::Path;

use grasplab::model::{Model, scene_reference};

/// The reference as if saved in `scenes/` (its asset paths are relative to that).
const AT: &str = "scenes/reference.toml";

#[test]
fn the_printed_reference_loads_and_equals_the_defaults() {
    let text = scene_reference().expect("the reference is generated");
    let printed = Model::parse(Path::new(AT), &text).expect("the printed reference loads");
    // Only what a scene must give: everything else at its default.
    let minimal = "[object]\nasset = \"../assets/objects/box.toml\"\nmass_kg = 0.1\n\
                   [hand]\nasset = \"../assets/hands/three_finger.toml\"\n";
    let defaults = Model::parse(Path::new(AT), minimal).expect("the minimal scene loads");
    assert_eq!(format!("{printed:?}"), format!("{defaults:?}"));
}

#[test]
fn uncommenting_every_optional_key_still_loads() {
    // What a user does with the reference: take the commented-out keys and set them.
    let text = scene_reference().unwrap();
    let mut live = String::new();
    for line in text.lines() {
        let uncommented = line.strip_prefix("# ").filter(|l| {
            l.starts_with('[') && l.ends_with(']') && !l.contains(' ')
                || l.split_once(" = ").is_some_and(|(k, v)| {
                    !k.is_empty()
                        && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                        && format!("x = {v}").parse::<toml::Table>().is_ok()
                })
        });
        // mass and density exclude each other: keep the mass.
        match uncommented {
            Some(l) if !l.starts_with("density_kg_m2") => live.push_str(l),
            _ => live.push_str(line),
        }
        live.push('\n');
    }
    assert_ne!(live, text, "the reference has optional keys");
    let m = Model::parse(Path::new(AT), &live)
        .unwrap_or_else(|e| panic!("{e}\n--- uncommented reference ---\n{live}"));
    assert!(m.grasp.is_some() && m.camera.calibration_error.is_some());
}

#[test]
fn a_bad_value_in_the_reference_is_refused_with_the_range_it_states() {
    let text = scene_reference().unwrap();
    // The reference says what dt_s accepts; the loader refuses a value outside it and
    // says the same range.
    let stated = text
        .lines()
        .take_while(|l| !l.starts_with("dt_s = "))
        .last()
        .and_then(|l| l.split("Accepted: ").nth(1))
        .expect("dt_s's comment states its range")
        .trim_end_matches('.')
        .to_string();
    let bad = text.replace("dt_s = 0.002", "dt_s = 0.5");
    let err = Model::parse(Path::new(AT), &bad).unwrap_err().to_string();
    assert!(
        err.contains("trial.dt_s") && err.contains(&stated),
        "{err} / {stated}"
    );
}

#[test]
fn the_planner_fingertip_radius_is_refused_as_a_scene_key() {
    // The planner takes f_r from the hand; a scene value was silently overwritten.
    let text = scene_reference()
        .unwrap()
        .replace("[planner]\n", "[planner]\nfingertip_radius_m = 0.004\n");
    let err = Model::parse(Path::new(AT), &text).unwrap_err().to_string();
    assert!(
        err.contains("planner.fingertip_radius_m") && err.contains("fingertip_radius_mm"),
        "{err}"
    );
}

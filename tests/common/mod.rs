//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use grasplab::model::Model;
use grasplab::trial::{BatchEntry, Job, LoopMode, RunConfig, run_jobs};

/// A scratch directory that is removed when it goes out of scope, unless the test is
/// failing (then its files stay for inspection).
pub struct Scratch(PathBuf);

impl Scratch {
    /// The directory's path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh directory under the system temp dir, unique per test name and process.
pub fn temp_dir(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("grasplab-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A scratch path under the system temp dir that does not exist yet (for a tool that
/// must create its own output directory); removed like [`temp_dir`]'s.
pub fn temp_path(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("grasplab-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    Scratch(dir)
}

/// The crate root (tests run there, but be explicit).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Parses scene text as if it were a file in `scenes/`, so `../assets/...` resolves.
pub fn scene(text: &str) -> Model {
    let path = root().join("scenes").join("inline-test.toml");
    Model::parse(&path, text).unwrap_or_else(|e| panic!("scene does not parse: {e}"))
}

/// A scene with the given object asset, mass and grasp contacts, defaults elsewhere.
pub fn scene_with(object: &str, mass_kg: f64, contacts: &str, trial_extra: &str) -> Model {
    scene(&format!(
        r#"
seed = 7
[object]
asset = "../assets/objects/{object}.toml"
mass_kg = {mass_kg}
[hand]
asset = "../assets/hands/three_finger.toml"
{trial_extra}
[grasp]
contacts = [{contacts}]
"#
    ))
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Preshape angles that put each fingertip 20 mm outside its contact of the scene's grasp.
pub fn preshape(
    model: &Model,
) -> [[f64; grasplab::model::MAX_JOINTS]; grasplab::model::FINGER_COUNT] {
    let grasp = model.grasp.as_ref().unwrap();
    let hand = &model.hand.model;
    let mut q = [[0.0; grasplab::model::MAX_JOINTS]; grasplab::model::FINGER_COUNT];
    for (i, qi) in q.iter_mut().enumerate() {
        let chain = grasplab::hand::FingerChain::new(
            &hand.fingers[i],
            &model.hand.palm_pose,
            hand.max_approach_deviation_rad,
        );
        let c = grasp.contacts[i];
        let target = c.point - c.normal * 0.02;
        *qi = chain.inverse(target, c.normal, None).unwrap().angles;
    }
    q
}

/// Runs `seeds` of every model in both loop modes and returns the entries.
/// `finger_sigma_m` replaces the scenes' per-finger σ when given.
pub fn run_both(
    models: &[Model],
    seeds: std::ops::Range<u64>,
    finger_sigma_m: Option<f64>,
) -> Vec<BatchEntry> {
    let jobs: Vec<Job> = models
        .iter()
        .flat_map(|model| {
            let run = RunConfig::of(model);
            let run = finger_sigma_m.map_or(run, |s| run.with_finger_sigma_m(s));
            [LoopMode::Open, LoopMode::Closed].map(|mode| (model, run.with_loop(mode)))
        })
        .flat_map(|(model, run)| {
            seeds.clone().map(move |s| Job {
                model,
                run: run.with_seed(s),
            })
        })
        .collect();
    run_jobs(&jobs, true, &|| {})
}

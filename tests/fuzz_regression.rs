//! The loaders against arbitrary bytes, on stable Rust (the cargo-fuzz targets in `fuzz/`
//! need nightly and a sanitizer build of every dependency, which a fresh CI machine does
//! not have):
//!
//! - every seed (`fuzz/corpus/<target>/`) and regression input (`fuzz/regressions/`,
//!   the hostile inputs and anything a fuzzer found) through its target;
//! - a smoke run of mutated seeds, a few thousand inputs per target, deterministic;
//! - `--ignored`: a long run, 10⁶ inputs by default (`GRASPLAB_FUZZ_INPUTS` sets how
//!   many), the same mutator.
//!
//! A panic fails the test and prints the input's file (written under the temp dir).

#[path = "../fuzz/harness.rs"]
mod harness;

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Runs `input` through `target`; on a panic, saves the input and says where.
fn run_one(name: &str, target: fn(&[u8]), input: &[u8]) -> Result<(), String> {
    match std::panic::catch_unwind(AssertUnwindSafe(|| target(input))) {
        Ok(()) => Ok(()),
        Err(_) => {
            let dir = std::env::temp_dir().join("grasplab-fuzz-crashes");
            let _ = std::fs::create_dir_all(&dir);
            let path = dir.join(format!("{name}-{:016x}", fnv(input)));
            let _ = std::fs::write(&path, input);
            Err(format!(
                "{name}: panic on the input saved at {}",
                path.display()
            ))
        }
    }
}

fn fnv(b: &[u8]) -> u64 {
    b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| {
        (h ^ u64::from(x)).wrapping_mul(0x100_0000_01b3)
    })
}

#[test]
fn every_seed_and_regression_input_is_handled() {
    let mut n = 0;
    for (name, target) in harness::TARGETS {
        for sub in ["corpus", "regressions"] {
            for f in files(&root().join("fuzz").join(sub).join(name)) {
                let bytes = std::fs::read(&f).unwrap();
                run_one(name, target, &bytes).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                n += 1;
            }
        }
    }
    assert!(n >= 40, "only {n} inputs");
}

/// SplitMix64: a fixed stream, so a failure reproduces.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens worth splicing into TOML: extreme numbers, structure, keys of the schema.
const TOKENS: [&str; 40] = [
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "0.0",
    "18446744073709551615",
    "-9223372036854775808",
    "4294967296",
    "[",
    "]",
    "{",
    "}",
    "\"",
    "=",
    ",",
    "\n",
    "[[fingers]]\n",
    "\n[trial]\n",
    "\n[grasp]\ncontacts = [{edge = 0}, {edge = 1}, {edge = 2}]\n",
    "[1, 2, 3]",
    "[[0,0],[1,0],[0,1]]",
    "\"../../x\"",
    "\"/dev/zero\"",
    "position_mm",
    "mass_kg",
    "hold_s",
    "force_n",
    "links_mm",
    "base_mm",
    "vertices_mm",
    "image",
    "mm_per_px",
    "normal",
    "name",
    "tolerance_px",
    "width_px",
];

/// One mutation of `seed`: flips, inserts, deletions, duplications, token splices, or a
/// splice with another seed; a few stacked.
fn mutate(rng: &mut Rng, seed: &[u8], other: &[u8], text: bool) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        let at = rng.below(len + 1);
        match rng.below(if text { 7 } else { 5 }) {
            0 if len > 0 => {
                let i = rng.below(len);
                v[i] ^= 1 << rng.below(8);
            }
            1 => v.insert(at, rng.next() as u8),
            2 if len > 0 => {
                let end = (at + 1 + rng.below(16)).min(len);
                v.drain(at.min(len)..end.max(at.min(len)));
            }
            3 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(64)).min(len);
                let chunk = v[start..end].to_vec();
                let at = rng.below(v.len() + 1);
                v.splice(at..at, chunk);
            }
            4 if !other.is_empty() => {
                let cut = rng.below(other.len());
                v.truncate(at.min(v.len()));
                v.extend_from_slice(&other[cut..]);
            }
            5 | 6 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                // Replace a number-like run or insert.
                let end = (at..v.len())
                    .find(|&i| !matches!(v[i], b'0'..=b'9' | b'.' | b'-' | b'e'))
                    .unwrap_or(v.len());
                v.splice(at..end, t.iter().copied());
            }
            _ => v.push(rng.next() as u8),
        }
    }
    v
}

/// `count` mutated inputs, spread over the targets; returns (inputs, panics).
fn mutation_run(count: usize, seed: u64) -> (usize, Vec<String>) {
    let mut rng = Rng(seed);
    let mut failures = Vec::new();
    let mut done = 0;
    let per_target = count.div_ceil(harness::TARGETS.len());
    for (name, target) in harness::TARGETS {
        let seeds: Vec<Vec<u8>> = ["corpus", "regressions"]
            .iter()
            .flat_map(|sub| files(&root().join("fuzz").join(sub).join(name)))
            .map(|f| std::fs::read(f).unwrap())
            .collect();
        assert!(!seeds.is_empty(), "{name}: no seeds");
        let text = name.ends_with("toml");
        for _ in 0..per_target {
            let s = &seeds[rng.below(seeds.len())];
            let o = &seeds[rng.below(seeds.len())];
            let input = mutate(&mut rng, s, o, text);
            if let Err(e) = run_one(name, target, &input) {
                failures.push(e);
            }
            done += 1;
        }
    }
    (done, failures)
}

#[test]
fn a_smoke_run_of_mutated_inputs_never_panics() {
    let (n, failures) = mutation_run(4_000, 15);
    assert!(failures.is_empty(), "{n} inputs: {failures:#?}");
}

#[test]
#[ignore = "long: 10^6 inputs (GRASPLAB_FUZZ_INPUTS to change), run on demand"]
fn a_million_mutated_inputs_never_panic() {
    let count = std::env::var("GRASPLAB_FUZZ_INPUTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let seed = std::env::var("GRASPLAB_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let start = std::time::Instant::now();
    let (n, failures) = mutation_run(count, seed);
    eprintln!(
        "{n} inputs in {:.1} s, {} panics",
        start.elapsed().as_secs_f64(),
        failures.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

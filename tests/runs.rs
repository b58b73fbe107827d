//! Runs past one process (issue 16): shards merged, and batches killed and resumed, write
//! the same bytes as the run done in one piece; journals of another run are refused.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use grasplab::model::Model;
use grasplab::runs::{Modes, Run, RunSpec};

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn scene(name: &str) -> PathBuf {
    common::root().join("scenes").join(name)
}

/// Every file a run wrote under `dir` but its journals, by path relative to `dir`.
fn outputs(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if !p
                .file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("journal")
            {
                files.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    files.sort();
    files
}

fn assert_same_files(a: &Path, b: &Path) {
    let (x, y) = (outputs(a), outputs(b));
    let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "{} vs {}", a.display(), b.display());
    for ((name, p), (_, q)) in x.iter().zip(&y) {
        assert!(
            p == q,
            "{} differs between {} and {}",
            name.display(),
            a.display(),
            b.display()
        );
    }
}

#[test]
fn job_numbering_matches_the_batch_and_sweep_orders() {
    let models: Vec<Model> = ["triangle.toml", "box.toml"]
        .iter()
        .map(|n| Model::load(&scene(n)).unwrap())
        .collect();
    let sigmas = [0.0, 2.5];
    let spec = RunSpec {
        trials: 3,
        seed: Some(40),
        modes: Modes::Both,
        sweep_mm: Some(sigmas.to_vec()),
    };
    let run = Run::new(&models, &spec);
    let sweep = grasplab::trial::sweep_jobs(
        &models,
        &sigmas,
        &[
            grasplab::trial::LoopMode::Open,
            grasplab::trial::LoopMode::Closed,
        ],
        Some(40),
        3,
    );
    assert_eq!(run.len(), sweep.len());
    for (i, s) in sweep.iter().enumerate() {
        let j = run.job(i);
        assert_eq!(j.model.name, s.job.model.name, "job {i}");
        assert_eq!(j.run, s.job.run, "job {i}");
    }
    // A batch: per scene, per mode, per seed from each scene's own seed.
    let batch = Run::new(
        &models,
        &RunSpec {
            trials: 2,
            seed: None,
            modes: Modes::Scene,
            sweep_mm: None,
        },
    );
    assert_eq!(batch.len(), 4);
    let seeds: Vec<(String, u64)> = (0..4)
        .map(|i| {
            let j = batch.job(i);
            (j.model.name.clone(), j.run.seed)
        })
        .collect();
    let (t, b) = (&models[0], &models[1]);
    assert_eq!(
        seeds,
        vec![
            (t.name.clone(), t.seed),
            (t.name.clone(), t.seed + 1),
            (b.name.clone(), b.seed),
            (b.name.clone(), b.seed + 1)
        ]
    );
}

#[test]
fn shards_merge_into_the_files_of_the_unsharded_batch() {
    let dir = common::temp_dir("runs-shards");
    let whole = dir.join("whole");
    let scenes = [scene("triangle.toml"), scene("box.toml")];
    let common_args = ["--trials", "3", "--loop", "both", "--seed", "5"];
    ok(&sim()
        .args(&scenes)
        .args(common_args)
        .arg("--out")
        .arg(&whole)
        .output()
        .unwrap());
    let mut shard_dirs = Vec::new();
    for k in 0..4 {
        let d = dir.join(format!("shard-{k}"));
        let out = ok(&sim()
            .args(&scenes)
            .args(common_args)
            .args(["--shard", &format!("{k}/4"), "--out"])
            .arg(&d)
            .output()
            .unwrap());
        assert!(out.contains(&format!("shard {k}/4")), "{out}");
        // A shard writes its journal only.
        assert!(!d.join("results.json").exists());
        assert!(d.join(format!("journal-{k}-of-4.jsonl")).exists());
        shard_dirs.push(d);
    }
    // Missing shard: refused, naming what is missing.
    let merged = dir.join("merged");
    let out = sim()
        .arg("merge")
        .arg(&merged)
        .args(&shard_dirs[..3])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("are in no journal") && err.contains("0/4, 1/4, 2/4"),
        "{err}"
    );
    // All of them, in any order: the unsharded run's files, byte for byte.
    shard_dirs.reverse();
    let out = ok(&sim()
        .arg("merge")
        .arg(&merged)
        .args(&shard_dirs)
        .output()
        .unwrap());
    assert!(out.contains("merged 4 journal(s)"), "{out}");
    assert!(out.contains("suite [closed loop]"), "{out}");
    assert_same_files(&whole, &merged);
    // A shard of another run (other --trials) is refused by name.
    let other = dir.join("other");
    ok(&sim()
        .args(&scenes)
        .args([
            "--trials", "2", "--loop", "both", "--seed", "5", "--shard", "0/4", "--out",
        ])
        .arg(&other)
        .output()
        .unwrap());
    let out = sim()
        .arg("merge")
        .arg(dir.join("merged2"))
        .args(&shard_dirs)
        .arg(&other)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("another run") && err.contains("--trials 2 there, 3 here"),
        "{err}"
    );
}

#[test]
fn sweep_shards_merge_into_the_sweeps_files() {
    let dir = common::temp_dir("runs-sweep");
    let whole = dir.join("whole");
    let args = ["--trials", "2", "--sweep", "0,3", "--seed", "9"];
    let s = scene("triangle.toml");
    ok(&sim()
        .arg(&s)
        .args(args)
        .arg("--out")
        .arg(&whole)
        .output()
        .unwrap());
    let mut dirs = Vec::new();
    for k in 0..3 {
        let d = dir.join(format!("s{k}"));
        ok(&sim()
            .arg(&s)
            .args(args)
            .args(["--shard", &format!("{k}/3"), "--out"])
            .arg(&d)
            .output()
            .unwrap());
        dirs.push(d);
    }
    let merged = dir.join("merged");
    ok(&sim()
        .arg("merge")
        .arg(&merged)
        .args(&dirs)
        .output()
        .unwrap());
    assert!(merged.join("sweep.png").exists());
    assert_same_files(&whole, &merged);
}

#[test]
fn a_batch_killed_mid_way_resumes_to_the_uninterrupted_files() {
    let dir = common::temp_dir("runs-kill");
    let s = scene("box.toml");
    let args = [
        "--trials",
        "8",
        "--loop",
        "both",
        "--sequential",
        "--seed",
        "3",
    ];
    let whole = dir.join("whole");
    ok(&sim()
        .arg(&s)
        .args(args)
        .arg("--out")
        .arg(&whole)
        .output()
        .unwrap());

    let killed = dir.join("killed");
    let mut child = sim()
        .arg(&s)
        .args(args)
        .arg("--out")
        .arg(&killed)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = killed.join("journal.jsonl");
    let lines = |p: &Path| {
        std::fs::read_to_string(p)
            .map(|t| t.matches('\n').count())
            .unwrap_or(0)
    };
    // Header plus at least 4 of the 16 trials, then SIGKILL (no chance to clean up).
    let start = std::time::Instant::now();
    while lines(&journal) < 5 {
        assert!(
            start.elapsed().as_secs() < 120,
            "the batch wrote no journal lines"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch ended before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = lines(&journal) - 1;
    assert!(done < 16, "the kill came after the last trial");
    assert!(!killed.join("results.json").exists());
    // A cut-short last line, as a kill mid-write leaves it: dropped and rerun.
    {
        use std::io::Write as _;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&journal)
            .unwrap();
        f.write_all(b"{\"job\":15,\"digest\":{\"sce").unwrap();
    }
    // Resuming with other flags is refused, naming the difference.
    let out = sim()
        .arg(&s)
        .args([
            "--trials",
            "9",
            "--loop",
            "both",
            "--sequential",
            "--seed",
            "3",
            "--resume",
        ])
        .arg("--out")
        .arg(&killed)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--trials 8 there, 9 here"), "{err}");
    let resume = || {
        ok(&sim()
            .arg(&s)
            .args(args)
            .arg("--resume")
            .arg("--out")
            .arg(&killed)
            .output()
            .unwrap())
    };
    let out = resume();
    assert!(
        out.contains(&format!("{done} trials already done, {} to run", 16 - done)),
        "{out}"
    );
    assert_same_files(&whole, &killed);
    // Resuming a finished run runs nothing and writes the same files again.
    let out = resume();
    assert!(out.contains("16 trials already done, 0 to run"), "{out}");
    assert_same_files(&whole, &killed);
}

#[test]
fn hostile_journals_are_refused_with_the_file_and_line() {
    let dir = common::temp_dir("runs-hostile");
    let good = dir.join("good");
    ok(&sim()
        .arg(scene("triangle.toml"))
        .args(["--trials", "2", "--shard", "0/2", "--out"])
        .arg(&good)
        .output()
        .unwrap());
    let text = std::fs::read_to_string(good.join("journal-0-of-2.jsonl")).unwrap();
    let header = text.lines().next().unwrap();
    let line = text.lines().nth(1).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        ("empty", String::new(), "line 1: empty"),
        (
            "garbage",
            "not json\n".into(),
            "line 1: not a grasplab journal header",
        ),
        (
            "huge-run",
            format!(
                "{}\n",
                header.replace("\"trials\":2", "\"trials\":100000000000")
            ),
            "line 1: not a run's shape: trials",
        ),
        (
            "zero-shards",
            format!(
                "{}\n",
                header.replace(
                    "\"shard\":{\"index\":0,\"count\":2}",
                    "\"shard\":{\"index\":0,\"count\":0}"
                )
            ),
            "line 1: shard 0/0",
        ),
        (
            "job-out-of-run",
            format!(
                "{header}\n{}\n",
                line.replacen("\"job\":0", "\"job\":99", 1)
            ),
            "line 2: job 99 of a run of 2 jobs",
        ),
        (
            "bad-line",
            format!("{header}\n{{\"job\":0}}\n"),
            "line 2: not a journal line",
        ),
    ];
    for (name, content, expected) in cases {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("journal.jsonl"), content).unwrap();
        let out = sim()
            .arg("merge")
            .arg(dir.join("out"))
            .arg(&d)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(
            err.contains("journal.jsonl") && err.contains(expected),
            "{name}: {err}"
        );
    }
}

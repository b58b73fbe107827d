//! A run's final files, made from its journals: the same bytes whether the jobs ran in
//! one process, were resumed, or ran as shards on many machines.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use serde::ser::{Error as _, SerializeSeq as _};
use serde::{Serialize, Serializer};

use super::journal::{Journal, LineReader, read_journal};
use super::{RunShape, RunsError};
use crate::report::{SceneRef, SweepFiles};
use crate::stats::{BatchSummary, SweepSummary, TrialDigest, summarise_digests, sweep_summaries};

/// What finishing a batch wrote for one scene, or for the suite of all of them.
#[derive(Debug, Clone)]
pub struct BatchReport {
    /// The scene's name, or `suite`.
    pub label: String,
    /// Its summary.
    pub summary: BatchSummary,
    /// `results.json`.
    pub json: PathBuf,
    /// `trials.csv`.
    pub csv: PathBuf,
    /// What loading the scene's object changed (none for the suite).
    pub object_notes: Vec<String>,
}

/// What finishing a sweep wrote.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// One summary per σ, in the run's order.
    pub summaries: Vec<SweepSummary>,
    /// The files.
    pub files: SweepFiles,
    /// The plots' title.
    pub title: String,
}

/// The files a run's journals were finished into.
#[derive(Debug, Clone)]
pub enum Finished {
    /// A batch: per scene, then (several scenes) the suite.
    Batch(Vec<BatchReport>),
    /// A sweep.
    Sweep(SweepReport),
}

/// Where each job's line is: (journal, offset, length).
type Place = (usize, u64, usize);

/// Every job's digest and line, gathered from journals of one run.
struct Gathered {
    shape: RunShape,
    digests: Vec<TrialDigest>,
    places: Vec<Place>,
    readers: RefCell<Vec<LineReader>>,
}

impl Gathered {
    fn read(&self, job: usize) -> Result<(String, String), RunsError> {
        let (file, offset, len) = self.places[job];
        self.readers.borrow_mut()[file].read(offset, len)
    }
}

/// The trials of `jobs` as `results.json`'s `trials` list, read from the journals one at a
/// time and transcoded into the pretty printer (the same text as serialising the entries).
struct StreamedTrials<'a> {
    from: &'a Gathered,
    jobs: std::ops::Range<usize>,
}

impl Serialize for StreamedTrials<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.jobs.len()))?;
        for job in self.jobs.clone() {
            let (entry, _) = self.from.read(job).map_err(S::Error::custom)?;
            seq.serialize_element(&Transcoded(&entry))?;
        }
        seq.end()
    }
}

struct Transcoded<'a>(&'a str);

impl Serialize for Transcoded<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut de = serde_json::Deserializer::from_str(self.0);
        serde_transcode::transcode(&mut de, s)
    }
}

fn gather(journals: &[PathBuf]) -> Result<Gathered, RunsError> {
    let Some(first_path) = journals.first() else {
        return Err(RunsError::Incomplete {
            missing: 0,
            jobs: 0,
            first: 0,
            hint: ": no journal given".into(),
        });
    };
    let read: Vec<Journal> = journals
        .iter()
        .map(|p| read_journal(p))
        .collect::<Result<_, _>>()?;
    let reference = &read[0].header;
    for j in &read[1..] {
        reference.same_run(&j.header, &j.path)?;
    }
    let shape = reference.shape.clone();
    let n = shape.len();
    let mut digests: Vec<Option<TrialDigest>> = vec![None; n];
    let mut places: Vec<Place> = vec![(0, 0, 0); n];
    for (f, j) in read.iter().enumerate() {
        for job in &j.jobs {
            if let Some(shard) = j.header.shard
                && !shard.has(job.job)
            {
                return Err(RunsError::Mismatch {
                    path: j.path.display().to_string(),
                    reason: format!("job {} is not in its shard {shard}", job.job),
                });
            }
            // Each job is deterministic: a second copy (a journal merged twice) is the same.
            if digests[job.job].is_none() {
                digests[job.job] = Some(job.digest.clone());
                places[job.job] = (f, job.offset, job.len);
            }
        }
    }
    let missing: Vec<usize> = (0..n).filter(|&i| digests[i].is_none()).collect();
    if let Some(&first) = missing.first() {
        let shards: Vec<String> = read
            .iter()
            .filter_map(|j| j.header.shard.map(|s| s.to_string()))
            .collect();
        let hint = if shards.is_empty() {
            format!(
                "; finish the run with --resume (journal {})",
                first_path.display()
            )
        } else {
            format!(
                "; shards given: {}; run the missing ones (or --resume them)",
                shards.join(", ")
            )
        };
        return Err(RunsError::Incomplete {
            missing: missing.len(),
            jobs: n,
            first,
            hint,
        });
    }
    let readers = read
        .iter()
        .map(|j| LineReader::open(&j.path))
        .collect::<Result<_, _>>()?;
    Ok(Gathered {
        shape,
        digests: digests.into_iter().flatten().collect(),
        places,
        readers: RefCell::new(readers),
    })
}

/// Writes the final files of the run whose jobs are in `journals` (one run's: a whole
/// journal, or its shards) into `root`, laid out as `sim` lays out a run with `--out
/// root`: a batch of one scene in `root`, of several in `root/<scene>/` and the suite in
/// `root`; a sweep's files in `root`. Every job must be in some journal.
pub fn finish(root: &Path, journals: &[PathBuf]) -> Result<Finished, RunsError> {
    let g = gather(journals)?;
    let shape = &g.shape;
    let group_of = shape.group_of();
    if let Some(sigmas) = &shape.sweep_mm {
        let by_sigma: Vec<Vec<TrialDigest>> = (0..sigmas.len())
            .map(|k| g.digests[shape.sigma_jobs(k)].to_vec())
            .collect();
        let summaries = sweep_summaries(sigmas, &by_sigma, &group_of);
        let names: Vec<&str> = shape.scenes.iter().map(|s| s.name.as_str()).collect();
        let what = if names.len() <= 2 {
            names.join(", ")
        } else {
            format!("{} scenes", names.len())
        };
        let title = format!(
            "{what}: {} trials per point ({} seeds each)",
            shape.trials * names.len() as u64,
            shape.trials
        );
        let rows = |k: usize, out: &mut dyn std::io::Write| -> std::io::Result<()> {
            for job in shape.sigma_jobs(k) {
                let (_, row) = g.read(job).map_err(std::io::Error::other)?;
                out.write_all(row.as_bytes())?;
            }
            Ok(())
        };
        let files = crate::report::write_sweep(root, &title, &summaries, &rows)?;
        return Ok(Finished::Sweep(SweepReport {
            summaries,
            files,
            title,
        }));
    }
    let mut reports = Vec::new();
    let mut write = |dir: &Path,
                     label: &str,
                     scenes: &[usize],
                     jobs: std::ops::Range<usize>|
     -> Result<(), RunsError> {
        let summary = summarise_digests(&g.digests[jobs.clone()], &group_of);
        let refs: Vec<SceneRef> = scenes
            .iter()
            .map(|&i| {
                let s = &shape.scenes[i];
                SceneRef {
                    name: s.name.clone(),
                    path: s.path.clone(),
                    object_notes: s.object_notes.clone(),
                }
            })
            .collect();
        let seed = shape.seed.unwrap_or(shape.scenes[scenes[0]].seed);
        let trials = StreamedTrials {
            from: &g,
            jobs: jobs.clone(),
        };
        let rows = |out: &mut dyn std::io::Write| -> std::io::Result<()> {
            for job in jobs.clone() {
                let (_, row) = g.read(job).map_err(std::io::Error::other)?;
                out.write_all(row.as_bytes())?;
            }
            Ok(())
        };
        let (json, csv) =
            crate::report::write_batch_files(dir, &refs, seed, &summary, &trials, &rows)?;
        reports.push(BatchReport {
            label: label.to_string(),
            summary,
            json,
            csv,
            object_notes: if let [i] = scenes {
                shape.scenes[*i].object_notes.clone()
            } else {
                Vec::new()
            },
        });
        Ok(())
    };
    let several = shape.scenes.len() > 1;
    for (i, s) in shape.scenes.iter().enumerate() {
        let dir = if several {
            root.join(&s.name)
        } else {
            root.to_path_buf()
        };
        write(&dir, &s.name, &[i], shape.scene_jobs(0, i))?;
    }
    if several {
        let all: Vec<usize> = (0..shape.scenes.len()).collect();
        write(root, "suite", &all, 0..shape.len())?;
    }
    Ok(Finished::Batch(reports))
}

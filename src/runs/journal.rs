//! The journal of a run: one JSON line per finished job, appended and flushed as each
//! job finishes, so a run that is killed keeps every trial it finished.
//!
//! ```text
//! {"journal":"grasplab.journal/1","crate_version":"0.1.0","shape":{...},"shard":null|{"index","count"}}
//! {"job":17,"digest":{...},"csv":"<trials.csv row>\n","entry":{<the results.json trial entry>}}
//! ...
//! ```
//! Lines are in the order jobs finished (any order); a job appears once per journal (a
//! resumed run skips what is there). A last line cut short by a kill is ignored (and
//! overwritten when the run resumes); anything else that does not read is an error.

use std::io::{BufRead as _, Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

use super::{RunShape, RunsError, Shard, io_error};
use crate::stats::TrialDigest;
use crate::trial::BatchEntry;

/// The journal format this build reads and writes.
pub const JOURNAL_FORMAT: &str = "grasplab.journal/1";

/// The first line of a journal: which run it belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JournalHeader {
    /// [`JOURNAL_FORMAT`].
    pub journal: String,
    /// The crate version that wrote it (a journal is only resumed or merged by the same
    /// version: results differ between versions).
    pub crate_version: String,
    /// The run.
    pub shape: RunShape,
    /// The slice of the run this journal holds, if any.
    pub shard: Option<Shard>,
}

impl JournalHeader {
    /// The header of `shape` (or of its slice `shard`) written by this build.
    pub fn new(shape: RunShape, shard: Option<Shard>) -> Self {
        JournalHeader {
            journal: JOURNAL_FORMAT.into(),
            crate_version: env!("CARGO_PKG_VERSION").into(),
            shape,
            shard,
        }
    }

    /// Why `other` (read from `path`) is not a journal of the same run, if it is not:
    /// the shard may differ.
    pub fn same_run(&self, other: &JournalHeader, path: &Path) -> Result<(), RunsError> {
        let differ = |what: String| RunsError::Mismatch {
            path: path.display().to_string(),
            reason: format!("a journal of another run: {what}"),
        };
        if other.crate_version != self.crate_version {
            return Err(differ(format!(
                "written by grasplab {}, this is {}",
                other.crate_version, self.crate_version
            )));
        }
        let (a, b) = (&self.shape, &other.shape);
        if a.scenes.len() != b.scenes.len() {
            return Err(differ(format!(
                "{} scene(s) there, {} here",
                b.scenes.len(),
                a.scenes.len()
            )));
        }
        for (x, y) in a.scenes.iter().zip(&b.scenes) {
            if x.name != y.name || x.path != y.path {
                return Err(differ(format!(
                    "scene `{}` ({}) there, `{}` ({}) here",
                    y.name, y.path, x.name, x.path
                )));
            }
            if x.model_digest != y.model_digest {
                return Err(differ(format!(
                    "scene `{}` ({}) has changed since the journal was written",
                    x.name, x.path
                )));
            }
            if x.modes != y.modes {
                return Err(differ(format!("scene `{}`: other loop modes", x.name)));
            }
        }
        if a.trials != b.trials {
            return Err(differ(format!(
                "--trials {} there, {} here",
                b.trials, a.trials
            )));
        }
        if a.seed != b.seed {
            return Err(differ(format!(
                "--seed {:?} there, {:?} here",
                b.seed, a.seed
            )));
        }
        if a.sweep_mm != b.sweep_mm {
            return Err(differ(format!(
                "--sweep {:?} there, {:?} here",
                b.sweep_mm, a.sweep_mm
            )));
        }
        debug_assert_eq!(a, b);
        Ok(())
    }
}

#[derive(Serialize)]
struct LineOut<'a> {
    job: usize,
    digest: TrialDigest,
    csv: String,
    entry: &'a BatchEntry,
}

/// A journal line as read: the job and its digest; the result and row stay raw.
#[derive(Deserialize)]
struct LineIn<'a> {
    job: usize,
    digest: TrialDigest,
    #[serde(borrow)]
    csv: std::borrow::Cow<'a, str>,
    #[serde(borrow)]
    entry: &'a RawValue,
}

/// The journal line of job `job` and its entry, with its newline: compact JSON holding
/// the digest, the `trials.csv` row and the entry as `results.json` writes it.
pub fn journal_line(job: usize, entry: &BatchEntry) -> String {
    let line = LineOut {
        job,
        digest: TrialDigest::of(entry),
        csv: crate::report::trials_csv_row(entry),
        entry,
    };
    // Serialising plain data to a string cannot fail; a failure would be a bug here.
    let mut s = serde_json::to_string(&line).expect("a journal line serialises");
    s.push('\n');
    s
}

/// The job of a journal line made elsewhere (e.g. by a Ray worker), checked before it is
/// appended: one line with its newline, that reads as a journal line of a job of `shape`.
pub fn check_line(line: &str, shape: &RunShape) -> Result<usize, RunsError> {
    let bad = |reason: String| RunsError::Journal {
        path: "<appended line>".into(),
        line: 0,
        reason,
    };
    let Some(text) = line.strip_suffix('\n') else {
        return Err(bad("a journal line ends with its newline".into()));
    };
    if text.contains('\n') {
        return Err(bad("more than one line".into()));
    }
    let parsed: LineIn =
        serde_json::from_str(text).map_err(|e| bad(format!("not a journal line: {e}")))?;
    if parsed.job >= shape.len() {
        return Err(bad(format!(
            "job {} of a run of {} jobs",
            parsed.job,
            shape.len()
        )));
    }
    Ok(parsed.job)
}

/// The longest journal line read (a trial's line is 5–50 KB): a line past it is not a
/// journal line, and is refused before it is held in memory.
pub const MAX_LINE_BYTES: u64 = 16 << 20;

/// One finished job of a journal: where its line is.
#[derive(Debug, Clone)]
pub struct JournalJob {
    /// The job.
    pub job: usize,
    /// Its digest.
    pub digest: TrialDigest,
    /// Byte offset of its line.
    pub offset: u64,
    /// Length of its line without the newline.
    pub len: usize,
}

/// A journal as read: the header, the finished jobs (in file order), and the length of
/// the part that reads (a cut-short last line lies past it).
#[derive(Debug, Clone)]
pub struct Journal {
    /// The file.
    pub path: PathBuf,
    /// Its first line.
    pub header: JournalHeader,
    /// The jobs it holds.
    pub jobs: Vec<JournalJob>,
    /// Bytes up to the end of the last complete line.
    pub valid_len: u64,
}

/// Reads the journal at `path`. A last line without its newline (a kill mid-write) is left
/// out; any other line that does not read, or a job outside the run, is an error.
pub fn read_journal(path: &Path) -> Result<Journal, RunsError> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, e))?;
    let mut reader = std::io::BufReader::new(file);
    let bad = |line: usize, reason: String| RunsError::Journal {
        path: path.display().to_string(),
        line,
        reason,
    };
    let mut buf = Vec::new();
    let mut offset = 0u64;
    let mut header: Option<JournalHeader> = None;
    let mut jobs = Vec::new();
    let mut n = 0usize;
    loop {
        buf.clear();
        let read = (&mut reader)
            .take(MAX_LINE_BYTES + 1)
            .read_until(b'\n', &mut buf)
            .map_err(|e| io_error(path, e))?;
        if read == 0 {
            break;
        }
        n += 1;
        if read as u64 > MAX_LINE_BYTES {
            return Err(bad(n, format!("longer than {MAX_LINE_BYTES} bytes")));
        }
        if buf.last() != Some(&b'\n') {
            // Cut short by a kill: the job reruns.
            break;
        }
        let text = &buf[..buf.len() - 1];
        match &header {
            None => {
                let h: JournalHeader = serde_json::from_slice(text)
                    .map_err(|e| bad(n, format!("not a grasplab journal header: {e}")))?;
                if h.journal != JOURNAL_FORMAT {
                    return Err(bad(
                        n,
                        format!("format `{}`, this build reads {JOURNAL_FORMAT}", h.journal),
                    ));
                }
                h.shape
                    .validate()
                    .map_err(|e| bad(n, format!("not a run's shape: {e}")))?;
                if let Some(s) = h.shard
                    && (s.count == 0 || s.index >= s.count)
                {
                    return Err(bad(n, format!("shard {}/{}", s.index, s.count)));
                }
                header = Some(h);
            }
            Some(h) => {
                let line: LineIn = serde_json::from_slice(text)
                    .map_err(|e| bad(n, format!("not a journal line: {e}")))?;
                if line.job >= h.shape.len() {
                    return Err(bad(
                        n,
                        format!("job {} of a run of {} jobs", line.job, h.shape.len()),
                    ));
                }
                jobs.push(JournalJob {
                    job: line.job,
                    digest: line.digest,
                    offset,
                    len: text.len(),
                });
            }
        }
        offset += read as u64;
    }
    let header = header.ok_or_else(|| bad(1, "empty: no header line".into()))?;
    Ok(Journal {
        path: path.to_path_buf(),
        header,
        jobs,
        valid_len: offset,
    })
}

/// Reads job lines back by their place in a journal file.
#[derive(Debug)]
pub(crate) struct LineReader {
    path: PathBuf,
    file: std::fs::File,
    buf: Vec<u8>,
}

impl LineReader {
    pub(crate) fn open(path: &Path) -> Result<Self, RunsError> {
        Ok(LineReader {
            path: path.to_path_buf(),
            file: std::fs::File::open(path).map_err(|e| io_error(path, e))?,
            buf: Vec::new(),
        })
    }

    /// The entry (raw JSON) and `trials.csv` row of the line at `offset`, `len` bytes.
    pub(crate) fn read(&mut self, offset: u64, len: usize) -> Result<(String, String), RunsError> {
        self.buf.resize(len, 0);
        self.file
            .seek(std::io::SeekFrom::Start(offset))
            .and_then(|_| self.file.read_exact(&mut self.buf))
            .map_err(|e| io_error(&self.path, e))?;
        let line: LineIn = serde_json::from_slice(&self.buf).map_err(|e| RunsError::Journal {
            path: self.path.display().to_string(),
            line: 0,
            reason: format!("the line at byte {offset} no longer reads: {e}"),
        })?;
        Ok((line.entry.get().to_string(), line.csv.into_owned()))
    }
}

/// Appends job lines to a journal, one write and flush per line, from any thread.
#[derive(Debug)]
pub struct JournalWriter {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl JournalWriter {
    /// Starts the journal at `path` afresh with `header` (replacing any).
    pub fn create(path: &Path, header: &JournalHeader) -> Result<Self, RunsError> {
        let mut file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
        let mut line = serde_json::to_string(header).map_err(|e| RunsError::Journal {
            path: path.display().to_string(),
            line: 1,
            reason: e.to_string(),
        })?;
        line.push('\n');
        file.write_all(line.as_bytes())
            .and_then(|()| file.sync_data())
            .map_err(|e| io_error(path, e))?;
        Ok(JournalWriter {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Continues `journal` (already read): a cut-short last line is cut off, and lines
    /// are appended after the complete ones.
    pub fn resume(journal: &Journal) -> Result<Self, RunsError> {
        let path = &journal.path;
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| io_error(path, e))?;
        file.set_len(journal.valid_len)
            .map_err(|e| io_error(path, e))?;
        let mut file = file;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|e| io_error(path, e))?;
        Ok(JournalWriter {
            path: path.clone(),
            file: Mutex::new(file),
        })
    }

    /// Appends one line ([`journal_line`]) and flushes it to the file.
    pub fn append(&self, line: &str) -> Result<(), RunsError> {
        debug_assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
        // A poisoned lock only means another writer panicked mid-line; the file is
        // still a file, and the reader drops a cut line.
        let mut file = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        // One write of the whole line: a kill leaves it whole or cut short, never
        // interleaved with another thread's.
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| io_error(&self.path, e))
    }

    /// The journal's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

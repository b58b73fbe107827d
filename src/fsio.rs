//! File reads that cannot be made to block or exhaust memory, and writes that never
//! leave a partial file behind.
//!
//! Every file the program reads comes from a user (scene, assets, silhouettes), and a
//! user's path may name a FIFO (opening it blocks until a writer appears), a device like
//! `/dev/zero` (reading never ends), or simply a huge file. [`read_capped`] checks the
//! file's metadata *before* opening it (a `stat` never blocks), refuses anything but a
//! regular file, refuses a file larger than the caller's cap, and reads at most cap + 1
//! bytes even if the file grows meanwhile.
//!
//! Every result file is written through [`AtomicFile`]: to a hidden temporary name in the
//! target's own directory (so the final rename stays on one file system and is atomic),
//! renamed over the target only when the whole content is written; dropped without
//! [`AtomicFile::commit`] (an error or a panic), it removes the temporary file. A run that
//! fails therefore leaves no half-written `results.json` or `recording.rrd`.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The largest scene, hand or object asset file read (bytes). The largest shipped asset
/// is a few kB and an outline of the most vertices accepted (20 000) about 450 kB; a cap
/// keeps a huge TOML array from costing gigabytes while the parser builds it (a 1 MiB
/// file of one array costs about 80 MB to parse).
pub const MAX_TOML_BYTES: u64 = 1024 * 1024;

/// The largest image file read (bytes); decoded size is capped separately, from the header.
pub const MAX_IMAGE_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// Why a file could not be read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The operating system refused (missing file, permissions, symlink loop, ...).
    #[error("cannot read file: {0}")]
    Io(#[from] std::io::Error),
    /// The path names a directory, FIFO, socket or device, not a regular file.
    #[error("not a regular file (it is {kind}); give the path of a file")]
    NotAFile {
        /// What the path names instead.
        kind: &'static str,
    },
    /// The file is larger than the cap for its kind.
    #[error("the file is {size} bytes, more than the {cap} bytes accepted for this kind of file")]
    TooLarge {
        /// Its size (or at least this much, when it grew while being read).
        size: u64,
        /// The cap.
        cap: u64,
    },
    /// The file is not UTF-8 text.
    #[error("not UTF-8 text: {0}")]
    NotText(#[from] std::str::Utf8Error),
}

/// What a non-regular file is, for the message.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    "not a regular file"
}

/// Reads a whole regular file of at most `cap` bytes (symlinks are followed; what they
/// point at must be a regular file).
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, ReadError> {
    // Metadata first: `stat` does not block on a FIFO, `open` would.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(ReadError::NotAFile {
            kind: kind_of(&meta),
        });
    }
    if meta.len() > cap {
        return Err(ReadError::TooLarge {
            size: meta.len(),
            cap,
        });
    }
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // cap + 1 bytes at most: a file that grew past the cap is still refused, and never
    // read to its end.
    file.take(cap + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge {
            size: bytes.len() as u64,
            cap,
        });
    }
    Ok(bytes)
}

/// Reads a regular UTF-8 text file of at most `cap` bytes.
pub fn read_text_capped(path: &Path, cap: u64) -> Result<String, ReadError> {
    let bytes = read_capped(path, cap)?;
    match String::from_utf8(bytes) {
        Ok(s) => Ok(s),
        Err(e) => Err(ReadError::NotText(e.utf8_error())),
    }
}

/// A file being written under a temporary name beside its target; see the module doc.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Prepares to write `target`: picks the temporary name (hidden, in the same
    /// directory, keeping the extension so encoders that choose a format by extension
    /// still do). Nothing is created yet.
    pub fn new(target: &Path) -> Self {
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let (stem, ext) = match name.rsplit_once('.') {
            Some((s, e)) if !s.is_empty() => (s.to_string(), format!(".{e}")),
            _ => (name.clone(), String::new()),
        };
        // The process id keeps two concurrent runs on one directory apart; a counter
        // keeps two writers of one process (parallel recordings) apart.
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let temp =
            target.with_file_name(format!(".{stem}.{}-{n}.partial{ext}", std::process::id()));
        Self {
            target: target.to_path_buf(),
            temp,
            committed: false,
        }
    }

    /// Where the content goes until [`Self::commit`].
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the temporary file over the target.
    pub fn commit(mut self) -> std::io::Result<()> {
        std::fs::rename(&self.temp, &self.target)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: the file may never have been created.
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `path` through an [`AtomicFile`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let f = AtomicFile::new(path);
    std::fs::write(f.temp_path(), bytes)?;
    f.commit()
}

/// Creates `dir` (and its parents) and checks that it is a directory a file can be
/// created in, by creating and removing a probe file: a run learns before its first trial
/// that its results could not be written.
pub fn ensure_writable_dir(dir: &Path) -> std::io::Result<()> {
    if let Ok(meta) = std::fs::metadata(dir)
        && !meta.is_dir()
    {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            "exists and is not a directory",
        ));
    }
    std::fs::create_dir_all(dir)?;
    let probe = AtomicFile::new(&dir.join("write-probe"));
    std::fs::write(probe.temp_path(), b"")?;
    // Dropped uncommitted: removed.
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory removed when the test passes (a failing one keeps its files),
    /// so runs do not leave one behind per process.
    struct Scratch(PathBuf);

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

    impl Drop for Scratch {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    fn temp_dir(name: &str) -> Scratch {
        let d = std::env::temp_dir().join(format!("grasplab-fsio-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }

    #[test]
    fn caps_and_kinds_are_refused_before_reading() {
        let d = temp_dir("cap");
        let p = d.join("big.toml");
        std::fs::write(&p, vec![b'a'; 100]).unwrap();
        assert!(matches!(
            read_capped(&p, 99),
            Err(ReadError::TooLarge { size: 100, cap: 99 })
        ));
        assert_eq!(read_capped(&p, 100).unwrap().len(), 100);
        assert!(matches!(
            read_capped(&d, 100),
            Err(ReadError::NotAFile {
                kind: "a directory"
            })
        ));
        #[cfg(unix)]
        assert!(matches!(
            read_capped(Path::new("/dev/zero"), 100),
            Err(ReadError::NotAFile { kind: "a device" })
        ));
    }

    #[test]
    fn an_uncommitted_file_leaves_nothing() {
        let d = temp_dir("atomic");
        let target = d.join("results.json");
        {
            let f = AtomicFile::new(&target);
            assert!(f.temp_path().to_string_lossy().ends_with(".json"));
            std::fs::write(f.temp_path(), b"half").unwrap();
        }
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
        write_atomic(&target, b"{}").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"{}");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
    }

    #[test]
    fn a_file_is_not_a_writable_directory() {
        let d = temp_dir("writable");
        ensure_writable_dir(&d.join("a/b")).unwrap();
        assert_eq!(std::fs::read_dir(d.join("a/b")).unwrap().count(), 0);
        std::fs::write(d.join("f"), b"").unwrap();
        assert!(ensure_writable_dir(&d.join("f")).is_err());
    }
}

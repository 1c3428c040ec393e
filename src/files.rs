//! Files that survive a crash: whole-file replacement by rename, and
//! appends that a resume can cut back to a known length.

use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::{Error, Result};

/// Fault injection for the kill-and-resume tests (tests/suite/faults.rs):
/// with `GPU_ALIGN_CRASH_AT_WRITE=K` in the environment, the K-th write
/// of the process (a `write_atomic` or an `AppendFile::append`, counted
/// from 1) writes the first half of its bytes, syncs them and aborts, as
/// a power cut or SIGKILL in the middle of that write would leave it.
/// With `GPU_ALIGN_STOP_AT_WRITE=K` the process instead stops itself
/// (SIGSTOP) just before its K-th write, so that a test can act on a live
/// process at a known point of its work, whatever the machine's speed
/// (then continue it, or kill it there).
fn fault_if_due(file: &mut File, bytes: &[u8]) {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::OnceLock;
    static DUE: OnceLock<(Option<u64>, Option<u64>)> = OnceLock::new();
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let (crash, stop) = *DUE.get_or_init(|| {
        let at = |name| std::env::var(name).ok()?.parse().ok();
        (
            at("GPU_ALIGN_CRASH_AT_WRITE"),
            at("GPU_ALIGN_STOP_AT_WRITE"),
        )
    });
    if crash.is_none() && stop.is_none() {
        return;
    }
    let write = WRITES.fetch_add(1, Ordering::SeqCst) + 1;
    if crash == Some(write) {
        let _ = file.write_all(&bytes[..bytes.len() / 2]);
        let _ = file.sync_all();
        std::process::abort();
    }
    #[cfg(unix)]
    if stop == Some(write) {
        // SAFETY: raise has no preconditions; SIGSTOP cannot be caught.
        unsafe { libc::raise(libc::SIGSTOP) };
    }
}

/// Replaces `path` with `bytes` so that a reader (or a crash at any moment)
/// sees the old file or the new one, never a mix: write a temporary file
/// beside it, sync it, rename it over `path`, sync the directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let temporary = temporary_path(path);
    let written = (|| {
        let mut file = File::create(&temporary)?;
        fault_if_due(&mut file, bytes);
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if let Err(error) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(Error::Io {
            path: path.to_owned(),
            error,
        });
    }
    sync_dir(path)
}

/// The name `write_atomic` writes to before the rename.
fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_owned();
    name.push(".partial");
    path.with_file_name(name)
}

/// Makes a rename or a new file in `path`'s directory durable.
fn sync_dir(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(Error::io(dir))
}

/// A file streamed to a temporary beside it and renamed over `path` by
/// `commit`, so that an interrupted write (an error, a kill) leaves any
/// earlier file at `path` as it was. Dropped uncommitted, the temporary
/// is removed.
pub struct StreamedFile {
    path: PathBuf,
    temporary: PathBuf,
    file: Option<std::io::BufWriter<File>>,
}

impl StreamedFile {
    /// Starts the file that `commit` puts at `path`.
    pub fn create(path: &Path) -> Result<StreamedFile> {
        let temporary = temporary_path(path);
        let file = File::create(&temporary).map_err(Error::io(&temporary))?;
        Ok(StreamedFile {
            path: path.to_owned(),
            temporary,
            file: Some(std::io::BufWriter::new(file)),
        })
    }

    /// Syncs the whole file and renames it over `path`.
    pub fn commit(mut self) -> Result<()> {
        let file = self.file.take().expect("committed once");
        let synced = file
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.temporary, &self.path));
        if let Err(error) = synced {
            let _ = std::fs::remove_file(&self.temporary);
            return Err(Error::Io {
                path: self.path.clone(),
                error,
            });
        }
        sync_dir(&self.path)
    }
}

impl Write for StreamedFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.file.as_mut().expect("not yet committed").write(bytes)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("not yet committed").flush()
    }
}

impl Drop for StreamedFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Bytes free to an unprivileged writer on the file system of `path`'s
/// folder, where the platform says.
pub fn free_bytes(path: &Path) -> Option<u64> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
        // SAFETY: `name` is a NUL-terminated path and `stat` a plain
        // struct that statvfs fills in.
        let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
        if unsafe { libc::statvfs(name.as_ptr(), &mut stat) } != 0 {
            return None;
        }
        Some(stat.f_bavail as u64 * stat.f_frsize as u64)
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// An error unless `bytes` (at most what `what` writes) fit in the space
/// free where `path` goes.
pub fn check_space(path: &Path, bytes: u64, what: &str) -> Result<()> {
    match free_bytes(path) {
        Some(free) if bytes > free => Err(Error::TooLarge(format!(
            "{what} would take up to {}, and the file system of {} has {} free",
            crate::memory::show(bytes),
            path.display(),
            crate::memory::show(free)
        ))),
        _ => Ok(()),
    }
}

/// A file written only by appending whole records, each synced before the
/// checkpoint that counts it. A resume cuts it back to the length that
/// checkpoint recorded, which drops a half-written record.
pub struct AppendFile {
    path: PathBuf,
    file: File,
    len: u64,
}

impl AppendFile {
    /// Creates `path` holding `header` (it must not exist).
    pub fn create(path: &Path, header: &[u8]) -> Result<AppendFile> {
        let mut file = File::create_new(path).map_err(Error::io(path))?;
        file.write_all(header)
            .and_then(|()| file.sync_all())
            .map_err(Error::io(path))?;
        sync_dir(path)?;
        Ok(AppendFile {
            path: path.to_owned(),
            file,
            len: header.len() as u64,
        })
    }

    /// Opens `path` and cuts it to `len` bytes, what a checkpoint counted.
    pub fn resume(path: &Path, len: u64) -> Result<AppendFile> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(Error::io(path))?;
        let actual = file.metadata().map_err(Error::io(path))?.len();
        if actual < len {
            return Err(Error::RunDir {
                path: path.to_owned(),
                message: format!(
                    "holds {actual} bytes but the checkpoint counted {len}: it was changed after the checkpoint"
                ),
            });
        }
        file.set_len(len)
            .and_then(|()| file.sync_all())
            .map_err(Error::io(path))?;
        let mut file = file;
        file.seek(SeekFrom::End(0)).map_err(Error::io(path))?;
        Ok(AppendFile {
            path: path.to_owned(),
            file,
            len,
        })
    }

    /// Appends one record and syncs it.
    pub fn append(&mut self, record: &[u8]) -> Result<()> {
        fault_if_due(&mut self.file, record);
        self.file
            .write_all(record)
            .and_then(|()| self.file.sync_data())
            .map_err(Error::io(&self.path))?;
        self.len += record.len() as u64;
        Ok(())
    }

    /// Bytes written so far, for the checkpoint.
    pub fn bytes(&self) -> u64 {
        self.len
    }
}

/// An exclusive lock on a directory for as long as the value lives, so two
/// processes never write one run directory at once.
pub struct DirLock {
    _file: File,
}

pub const LOCK_FILE: &str = ".gpu-align.lock";

impl DirLock {
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(Error::io(&path))?;
        match file.try_lock() {
            Ok(()) => Ok(DirLock { _file: file }),
            Err(std::fs::TryLockError::WouldBlock) => Err(Error::RunDir {
                path: dir.to_owned(),
                message: "is in use by another gpu-align process".into(),
            }),
            Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path)(e)),
        }
    }
}

/// `rows` as a CSV file with a header row, written as `write_atomic` does.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut csv = csv::Writer::from_writer(vec![]);
    for row in rows {
        csv.serialize(row).expect("a row always serialises");
    }
    write_atomic(path, &csv.into_inner().expect("writing to a Vec"))
}

/// Every row of a CSV file with a header row, or an error naming the file.
pub fn read_csv<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let bad = |e: csv::Error| Error::RunDir {
        path: path.to_owned(),
        message: e.to_string(),
    };
    csv::Reader::from_path(path)
        .map_err(bad)?
        .deserialize()
        .collect::<std::result::Result<Vec<T>, _>>()
        .map_err(bad)
}

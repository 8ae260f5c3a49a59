//! Every file traco writes is written whole or not at all: into a hidden temporary beside it,
//! renamed over it once complete. A signal that ends traco (SIGINT, SIGTERM, SIGHUP: a farm's
//! time limit, a Ctrl-C) removes the temporaries still open before it exits.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporaries being written now.
static OPEN: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn open() -> MutexGuard<'static, Vec<PathBuf>> {
    OPEN.lock().unwrap_or_else(|e| e.into_inner())
}

/// Writes `path` through `write`, whole: nothing is left at `path` or beside it on failure, and
/// an earlier file at `path` is replaced only by a complete one.
pub fn write_whole(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let tmp = temporary_path(path);
    open().push(tmp.clone());
    let result = (|| -> Result<()> {
        let file =
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        Ok(())
    })();
    // Under the lock, so that a signal meanwhile finds the temporary either open or renamed.
    let mut open = open();
    let result = result.and_then(|()| Ok(std::fs::rename(&tmp, path)?));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    open.retain(|p| *p != tmp);
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// A hidden name beside `path` of bounded length (an output's own name may be as long as the
/// file system allows), unique to this process and this write.
fn temporary_path(path: &Path) -> PathBuf {
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    path.with_file_name(format!(".traco-{}-{n}.tmp", std::process::id()))
}

/// From now on, a signal that ends traco first removes the temporaries being written, then
/// exits with 128 + the signal's number, as the shell reports a process the signal ended.
pub fn remove_temporaries_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                for p in open().iter() {
                    let _ = std::fs::remove_file(p);
                }
                std::process::exit(128 + signal);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing_and_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("traco-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.txt");
        write_whole(&path, |w| Ok(w.write_all(b"old")?)).unwrap();
        let failed = write_whole(&path, |w| {
            w.write_all(b"half")?;
            anyhow::bail!("the writer failed")
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        // Negative control: a write that succeeds replaces the file; neither leaves a temporary.
        write_whole(&path, |w| Ok(w.write_all(b"new")?)).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert!(open().is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

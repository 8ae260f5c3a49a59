//! Every file traco writes is written whole or not at all: into a hidden temporary beside it,
//! renamed over it once complete (through a symbolic link, beside and over its target; a device
//! or FIFO is written in place). A signal that ends traco (SIGINT, SIGTERM, SIGHUP: a farm's
//! time limit, a Ctrl-C, a closed terminal) removes the temporaries still open first.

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

/// A listed temporary: removed and unlisted when dropped, however the write ended (a panic
/// included); after the rename there is no file of its name left to remove.
struct Temporary(PathBuf);

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut open = open();
        let _ = std::fs::remove_file(&self.0);
        open.retain(|p| *p != self.0);
    }
}

/// Where a write to an output goes.
#[derive(Debug)]
pub enum Destination {
    /// A file, written whole: the file a symbolic link names, so that the link is kept.
    File(PathBuf),
    /// A device, a FIFO or a socket (`--out /dev/null`): written in place, since a temporary
    /// renamed over it would put a file where the node was.
    Stream(PathBuf),
    /// Nowhere: symbolic links that loop, or more of them in a chain than the kernel follows.
    Nowhere,
}

/// Why `Destination::Nowhere` is nowhere, as `open` would say (ELOOP).
pub fn links_loop() -> String {
    format!("its symbolic links loop (or chain more than {MAX_LINKS} deep): it leads to no file")
}

/// The symbolic links that `destination` follows at most, as the kernel's own limit.
const MAX_LINKS: usize = 40;

/// Where writing `path` goes (`Destination`).
pub fn destination(path: &Path) -> Destination {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {
            Destination::File(std::fs::canonicalize(path).unwrap_or_else(|_| path.into()))
        }
        Ok(m) if m.is_dir() => Destination::File(path.into()),
        Ok(_) => Destination::Stream(path.into()),
        // Links that loop in a folder of the path: nowhere to write.
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => Destination::Nowhere,
        // Nothing there, or a link to nothing yet: the file the last link names.
        Err(_) => {
            let mut at = path.to_path_buf();
            for _ in 0..MAX_LINKS {
                let link = std::fs::symlink_metadata(&at).is_ok_and(|m| m.is_symlink());
                let Some(to) = link.then(|| std::fs::read_link(&at).ok()).flatten() else {
                    break;
                };
                at = at.parent().map_or(to.clone(), |dir| dir.join(&to));
            }
            // Replacing the last link read with a file would end the loop the user made.
            match std::fs::symlink_metadata(&at).is_ok_and(|m| m.is_symlink()) {
                true => Destination::Nowhere,
                false => Destination::File(at),
            }
        }
    }
}

/// Writes `path` through `write`, whole: nothing is left at `path` or beside it on failure, and
/// an earlier file at `path` is replaced only by a complete one. A device or FIFO is written in
/// place (`Destination::Stream`).
pub fn write_whole(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let target = match destination(path) {
        Destination::File(target) => target,
        Destination::Stream(stream) => {
            let written = std::fs::OpenOptions::new()
                .write(true)
                .open(&stream)
                .map_err(Into::into)
                .and_then(|file| write_into(file, write));
            return written.with_context(|| format!("cannot write {}", path.display()));
        }
        Destination::Nowhere => anyhow::bail!("cannot write {}: {}", path.display(), links_loop()),
    };
    let path = target.as_path();
    let name = temporary_path(path);
    // Made and listed under the lock, so that a signal finds it either not made or listed.
    let (file, temporary) = {
        let mut open = open();
        let file = File::create(&name)
            .with_context(|| format!("cannot create {}", name.display()))
            .with_context(|| format!("cannot write {}", path.display()))?;
        open.push(name.clone());
        (file, Temporary(name))
    };
    let mut result = write_into(file, write);
    if result.is_ok() {
        // Under the lock, so that a signal meanwhile finds the temporary listed or renamed.
        let _open = open();
        result = std::fs::rename(&temporary.0, path).map_err(Into::into);
    }
    drop(temporary);
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// `write` through a buffer into `file`, flushed.
fn write_into(file: File, write: impl FnOnce(&mut BufWriter<File>) -> Result<()>) -> Result<()> {
    let mut out = BufWriter::new(file);
    write(&mut out)?;
    out.flush()?;
    Ok(())
}

/// Whether a file can be made at `path` (`files::writable`'s probe): made and removed under
/// the lock, so that a signal meanwhile waits and then finds nothing to leave behind.
pub fn can_create(path: &Path) -> std::io::Result<()> {
    let _open = open();
    File::create(path)?;
    std::fs::remove_file(path)
}

/// A hidden name beside `path` of bounded length (an output's own name may be as long as the
/// file system allows), unique to this process and this write.
fn temporary_path(path: &Path) -> PathBuf {
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    path.with_file_name(format!(".traco-{}-{n}.tmp", std::process::id()))
}

/// What is said when a signal ends traco, once its temporaries are removed: the command line's
/// last log line, so that a JSON log ends with an object that says why.
type Saying = Box<dyn Fn(&str) + Send>;
static ON_SIGNAL: Mutex<Option<Saying>> = Mutex::new(None);

/// `say` is told the name of a signal that ends traco (`SIGTERM`).
pub fn say_on_signal(say: impl Fn(&str) + Send + 'static) {
    if let Ok(mut on) = ON_SIGNAL.lock() {
        *on = Some(Box::new(say));
    }
}

/// From now on, a signal that ends traco first removes the temporaries being written, then ends
/// it as the signal would have (a shell's loop stops at a Ctrl-C). A signal that traco's parent
/// ignores (`nohup`, a script's background job) stays ignored.
pub fn remove_temporaries_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let taken: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
            .into_iter()
            .filter(|&s| !ignored(s))
            .collect();
        let Ok(mut signals) = signal_hook::iterator::Signals::new(&taken) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                // Held to the end, so that no write starts after the removal.
                let open = open();
                for p in open.iter() {
                    let _ = std::fs::remove_file(p);
                }
                // Said from a thread of its own, waited for briefly: a log that cannot be
                // written now (a full pipe) must not keep traco from ending.
                let (said, heard) = std::sync::mpsc::channel();
                std::thread::spawn(move || {
                    if let Ok(on) = ON_SIGNAL.lock() {
                        let name = signal_hook::low_level::signal_name(signal);
                        if let (Some(say), Some(name)) = (on.as_ref(), name) {
                            say(name);
                        }
                    }
                    let _ = said.send(());
                });
                let _ = heard.recv_timeout(std::time::Duration::from_millis(500));
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    }
}

/// Whether the process ignores `signal` now (as it inherited it).
#[cfg(unix)]
fn ignored(signal: i32) -> bool {
    // SAFETY: a query of the current action only: the new action is null.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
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
        // A writer that panics leaves nothing either.
        let panicked = std::panic::catch_unwind(|| {
            write_whole(&path, |w| {
                w.write_all(b"half")?;
                panic!("the writer panicked")
            })
        });
        assert!(panicked.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        // Negative control: a write that succeeds replaces the file; none leaves a temporary.
        write_whole(&path, |w| Ok(w.write_all(b"new")?)).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // Other tests of this binary write meanwhile: only this directory's are asked after.
        assert!(!open().iter().any(|p| p.starts_with(&dir)));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

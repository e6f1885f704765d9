//! Interrupted commands leave nothing behind: on SIGINT, SIGTERM or SIGHUP the temporary files
//! and folders of the outputs being written ([`super::files`]) are removed, then the process
//! dies by the same signal (its default action), so that the shell sees the conventional status
//! (130, 143, 129) and a script's `trap` or a job scheduler sees the signal.
//!
//! How: [`install`] starts a thread that waits for the signals (signal-hook's self-pipe: the
//! handler itself only writes a byte, the cleanup runs as ordinary code in that thread). Every
//! temporary path is registered ([`register`]) before it is created and forgotten
//! ([`forget`]) once renamed into place or removed. The thread takes the registry's lock, removes
//! what is registered and re-raises the signal while holding it: a rename into place runs under
//! the same lock ([`commit`]), so an output is either renamed whole before the cleanup or never.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// A temporary output: a file, or a folder removed with its contents.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Temp {
    File(PathBuf),
    Dir(PathBuf),
}

impl Temp {
    fn remove(&self) {
        let _ = match self {
            Self::File(p) => std::fs::remove_file(p),
            Self::Dir(p) => std::fs::remove_dir_all(p),
        };
    }
}

/// Temporaries by id.
struct Registry {
    temps: Mutex<Vec<(u64, Temp)>>,
    next: Mutex<u64>,
}

impl Registry {
    const fn new() -> Self {
        Self {
            temps: Mutex::new(Vec::new()),
            next: Mutex::new(0),
        }
    }

    fn temps(&self) -> MutexGuard<'_, Vec<(u64, Temp)>> {
        self.temps.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn register(&self, temp: Temp) -> u64 {
        let id = {
            let mut next = self.next.lock().unwrap_or_else(|e| e.into_inner());
            *next += 1;
            *next
        };
        self.temps().push((id, temp));
        id
    }

    fn commit<T>(&self, id: u64, step: impl FnOnce() -> T) -> T {
        let mut t = self.temps();
        let out = step();
        t.retain(|(i, _)| *i != id);
        out
    }

    /// Remove every registered temporary (the interrupt's cleanup), keeping the lock: nothing
    /// can be renamed into place or registered after it.
    fn clean(&self) -> MutexGuard<'_, Vec<(u64, Temp)>> {
        let mut t = self.temps();
        for (_, temp) in t.drain(..) {
            temp.remove();
        }
        t
    }
}

/// The run's temporaries.
static REGISTRY: Registry = Registry::new();

/// Catch SIGINT, SIGTERM and SIGHUP for the rest of the run. Without a thread or the handler
/// (an error of the system), the signals keep their default action: the command still dies by
/// them, only the temporary files stay.
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("advisor-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let _held = REGISTRY.clean();
                // Dies by the signal; `exit` with 128 + signal if it cannot re-raise.
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
}

/// Register `temp` before it is created; the id forgets it.
pub fn register(temp: Temp) -> u64 {
    REGISTRY.register(temp)
}

/// Forget temporary `id` (removed, or never created).
pub fn forget(id: u64) {
    REGISTRY.commit(id, || ());
}

/// Run `step` (a rename into place) so that the cleanup of an interrupt happens wholly before or
/// wholly after it, then forget `id`.
pub fn commit<T>(id: u64, step: impl FnOnce() -> T) -> T {
    REGISTRY.commit(id, step)
}

/// The path of a temporary next to `path`: `.NAME.PID-N.tmp` in its folder.
pub fn sibling(path: &Path, n: u32) -> Option<PathBuf> {
    let name = path.file_name()?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut temp = std::ffi::OsString::from(".");
    temp.push(name);
    temp.push(format!(".{}-{n}.tmp", std::process::id()));
    Some(dir.join(temp))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cleanup_removes_what_is_registered_and_not_what_was_committed() {
        let r = Registry::new();
        let dir = std::env::temp_dir().join(format!("advisor-interrupt-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/a.svg"), "x").unwrap();
        let (file, kept) = (dir.join("f.tmp"), dir.join("kept.tmp"));
        std::fs::write(&file, "x").unwrap();
        std::fs::write(&kept, "x").unwrap();
        r.register(Temp::File(file.clone()));
        r.register(Temp::Dir(dir.join("sub")));
        let c = r.register(Temp::File(kept.clone()));
        r.commit(c, || ());
        drop(r.clean());
        assert!(!file.exists() && !dir.join("sub").exists() && kept.exists());
        assert!(r.temps().is_empty());
        assert_eq!(
            sibling(Path::new("out/x.csv"), 3),
            Some(PathBuf::from(format!(
                "out/.x.csv.{}-3.tmp",
                std::process::id()
            )))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

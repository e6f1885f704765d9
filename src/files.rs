//! The files that leave the program, written one way for every door (the command line, the
//! Python package's `report(out=...)` and `calibrate(out=...)`, the FMU export), so that no
//! output can replace what is not its own:
//!
//! * **What the path is** decides how it is written (`destination`). A symbolic link is
//!   followed to its target (a chain of links too), and the target is written: the link stays
//!   a link. A regular file, or a path that does not exist yet, is written into a temporary
//!   file in the same folder and renamed over the destination only when complete and synced
//!   ([`AtomicFile`]): an interrupted or failed run leaves the previous file (or none), never a
//!   truncated one. A device or a named pipe (FIFO) is written into directly, with no temporary
//!   file and no rename: a rename would put a regular file in the node's place (as root,
//!   `--out /dev/full` would replace the machine's `/dev/full`). A pipe with no reader is
//!   refused (the write would wait for one without end), as are a socket and a folder: exit 2,
//!   saying why.
//! * **Several outputs of one run** are written all or none ([`write_all`]): every regular file
//!   to its temporary first, the streams (devices, pipes) only once those are complete, then the
//!   renames. A folder (a report) is written beside the old one and swapped in whole; it may
//!   hold only the files its command writes ([`check_dir`]: not `.`, not a folder of foreign
//!   files).
//! * **Outputs are not inputs**: a door that reads files notes them ([`note_input`]), and an
//!   output that is the same file as one (same path after links, or the same inode) is refused
//!   before anything is written ([`check_output`]).
//! * **Interrupts**: every temporary is created and registered under the registry's lock, and
//!   forgotten once renamed into place or removed; a door that catches signals removes what is
//!   registered with [`remove_temporaries`] and holds that lock until the process dies, so a
//!   temporary is either made before that cleanup (and removed by it) or never, and a rename
//!   into place, which runs under the same lock, happens whole before the cleanup or never.
//!
//! Errors ([`FileError`]) name the setting (a flag, a keyword argument) the door gave with the
//! path; all are bad input (exit 2).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Why an output was not written. The `setting` is the door's name for it (`--out`, `out`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FileError {
    /// A setting whose value cannot be used (an output equal to an input, two outputs that are
    /// one file).
    #[error("{setting}: {message}")]
    Setting {
        /// The setting that named the file (a flag or a key).
        setting: String,
        /// What is wrong.
        message: String,
    },
    /// A path that cannot be written as asked (a socket, a pipe with no reader, a folder that
    /// holds foreign files).
    #[error("{setting} {path}: {message}")]
    Path {
        /// The setting that named the path (a flag or a key).
        setting: String,
        /// The path as given.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// The system refused the write (the path in full, and the system's message).
    #[error("{path}: {message}")]
    Io {
        /// The file's path.
        path: String,
        /// The system's message.
        message: String,
    },
}

impl FileError {
    fn setting(setting: &str, message: impl Into<String>) -> Self {
        Self::Setting {
            setting: setting.into(),
            message: message.into(),
        }
    }

    fn path(setting: &str, path: &Path, message: impl Into<String>) -> Self {
        Self::Path {
            setting: setting.into(),
            path: path.display().to_string(),
            message: message.into(),
        }
    }

    fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// The setting the error is about, if it names one.
    pub fn setting_name(&self) -> Option<&str> {
        match self {
            Self::Setting { setting, .. } | Self::Path { setting, .. } => Some(setting),
            Self::Io { .. } => None,
        }
    }
}

/// Most links followed from an output path to what it names (the system's own limit, ELOOP).
const MAX_LINKS: usize = 40;

/// What an output path names, its links followed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Destination {
    /// A regular file, or nothing yet: written atomically at this path (the link's target).
    File(PathBuf),
    /// A device or a named pipe: written into directly.
    Stream { path: PathBuf, pipe: bool },
}

/// What the output `path` (given by `setting`) names: its chain of links followed, a regular
/// file or nothing (written atomically), a device or a pipe (written directly); a folder, a
/// socket or a loop of links is refused.
pub(crate) fn destination(setting: &str, path: &Path) -> Result<Destination, FileError> {
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Destination::File(p)),
            Err(e) => return Err(FileError::io(&p, e)),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let target = std::fs::read_link(&p).map_err(|e| FileError::io(&p, e))?;
            p = match p.parent() {
                Some(dir) if target.is_relative() => dir.join(target),
                _ => target,
            };
            continue;
        }
        if kind.is_file() {
            return Ok(Destination::File(p));
        }
        if kind.is_dir() {
            return Err(FileError::path(
                setting,
                path,
                "is a folder: give the name of a file",
            ));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if kind.is_char_device() || kind.is_block_device() {
                return Ok(Destination::Stream {
                    path: p,
                    pipe: false,
                });
            }
            if kind.is_fifo() {
                return Ok(Destination::Stream {
                    path: p,
                    pipe: true,
                });
            }
            if kind.is_socket() {
                return Err(FileError::path(
                    setting,
                    path,
                    "is a socket, which is not written as a file: give a file, a device or a named pipe",
                ));
            }
        }
        return Err(FileError::path(
            setting,
            path,
            "is neither a file, a device nor a named pipe",
        ));
    }
    Err(FileError::path(
        setting,
        path,
        format!("more than {MAX_LINKS} links, or a loop of links"),
    ))
}

/// Open the stream `path` (a device or a pipe) for writing. A pipe is opened without waiting:
/// with no reader that fails at once (refused, saying so) instead of blocking until one comes;
/// then the writes block as usual, at the reader's pace.
fn open_stream(setting: &str, given: &Path, path: &Path, pipe: bool) -> Result<File, FileError> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true);
    #[cfg(unix)]
    if pipe {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = match options.open(path) {
        Ok(f) => f,
        #[cfg(unix)]
        Err(e) if pipe && e.raw_os_error() == Some(libc::ENXIO) => return Err(FileError::path(
            setting,
            given,
            "is a named pipe with no reader: start the program that reads it first, or give a file",
        )),
        Err(e) => return Err(FileError::io(given, e)),
    };
    #[cfg(unix)]
    if pipe {
        use std::os::fd::AsRawFd;
        let fd = file.as_raw_fd();
        // SAFETY: `fd` is the open descriptor of `file`, alive for both calls; the flags are
        // only read and written back without O_NONBLOCK.
        let cleared = unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) == 0
        };
        if !cleared {
            return Err(FileError::io(given, std::io::Error::last_os_error()));
        }
    }
    Ok(file)
}

/// The inputs a door read in this run: (setting, path as given).
static INPUTS: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());

/// Remember `path` (given by `setting`) as an input of this run, so that no output replaces it.
/// A door that runs one command per process (the command line) notes every file it reads.
pub fn note_input(setting: &str, path: &Path) {
    if let Ok(mut inputs) = INPUTS.lock() {
        inputs.push((setting.into(), path.to_path_buf()));
    }
}

/// Whether `a` and `b` name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if ma.dev() == mb.dev() && ma.ino() == mb.ino() {
            return true;
        }
    }
    let _ = (ma, mb);
    matches!(
        (std::fs::canonicalize(a), std::fs::canonicalize(b)),
        (Ok(x), Ok(y)) if x == y
    )
}

/// Refuse to write `path` (given by `setting`) if it is one of this run's inputs (noted, or
/// named in `inputs`: given but not yet read), naming both settings, or if it names what no
/// output may be written to (`destination`). To be called before any work.
pub fn check_output(setting: &str, path: &Path, inputs: &[(&str, &Path)]) -> Result<(), FileError> {
    let read: Vec<(String, PathBuf)> = INPUTS.lock().map(|v| v.clone()).unwrap_or_default();
    let named = inputs
        .iter()
        .map(|&(f, p)| (f.to_string(), p.to_path_buf()));
    for (in_setting, in_path) in read.into_iter().chain(named) {
        if same_file(path, &in_path) {
            return Err(FileError::setting(
                setting,
                format!(
                    "{} is the same file as {in_setting} {}: refusing to overwrite an input \
                     (write to another file)",
                    path.display(),
                    in_path.display()
                ),
            ));
        }
    }
    destination(setting, path).map(|_| ())
}

/// An output file: for a regular file, written under a temporary name in its folder and renamed
/// over the destination by [`AtomicFile::commit`] (dropped without a commit, e.g. on an error,
/// it removes the temporary file and leaves the destination as it was); for a device or a pipe,
/// the node itself, written as the bytes come (`destination`).
pub struct AtomicFile {
    /// The path as given (for messages).
    given: PathBuf,
    target: Target,
    out: Option<BufWriter<File>>,
}

/// Where an [`AtomicFile`]'s bytes go.
enum Target {
    /// The temporary file `temp` (its entry `id` in the interrupt cleanup), renamed to `path`.
    Renamed {
        path: PathBuf,
        temp: PathBuf,
        id: u64,
    },
    /// The device or pipe itself.
    Stream,
}

impl AtomicFile {
    /// Start writing `path` (given by `setting`), after [`check_output`].
    pub fn create(setting: &str, path: &Path) -> Result<Self, FileError> {
        check_output(setting, path, &[])?;
        let (target, file) = match destination(setting, path)? {
            Destination::Stream { path: node, pipe } => {
                (Target::Stream, open_stream(setting, path, &node, pipe)?)
            }
            Destination::File(real) => {
                let (temp, id, file) = temp_file(setting, path, &real)?;
                let target = Target::Renamed {
                    path: real,
                    temp,
                    id,
                };
                (target, file)
            }
        };
        Ok(Self {
            given: path.to_path_buf(),
            target,
            out: Some(BufWriter::new(file)),
        })
    }

    /// Whether the bytes go straight into a device or a pipe (no rename).
    pub(crate) fn is_stream(&self) -> bool {
        matches!(self.target, Target::Stream)
    }

    /// Flush, sync and rename over the destination: the file appears whole or not at all (a
    /// stream is flushed).
    pub fn commit(mut self) -> Result<(), FileError> {
        let io = |e: std::io::Error| FileError::io(&self.given, e);
        let out = self
            .out
            .take()
            .ok_or_else(|| io(std::io::Error::other("closed")))?;
        let file = out.into_inner().map_err(|e| io(e.into_error()))?;
        let Target::Renamed { path, temp, id } = &self.target else {
            return Ok(());
        };
        let synced = file.sync_all();
        drop(file);
        let renamed = synced.and_then(|()| commit(*id, || std::fs::rename(temp, path)));
        if renamed.is_err() {
            let _ = std::fs::remove_file(temp);
            forget(*id);
        }
        renamed.map_err(io)
    }
}

/// A new temporary file beside `real` (the destination, its links followed), registered for the
/// interrupt cleanup: its path, id and the open file.
fn temp_file(setting: &str, given: &Path, real: &Path) -> Result<(PathBuf, u64, File), FileError> {
    if real.file_name().is_none() {
        return Err(FileError::path(setting, given, "not a file name"));
    }
    fresh(real, Temp::File, |temp| {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(temp)
    })
    .map_err(|e| FileError::io(given, e))
}

/// A new temporary beside `near` made by `create` (which fails with `AlreadyExists` on a name in
/// use: the next is tried), registered for the interrupt cleanup before it exists (`kind` says
/// how it is removed): its path, id and what `create` gave.
fn fresh<T>(
    near: &Path,
    kind: fn(PathBuf) -> Temp,
    create: impl Fn(&Path) -> std::io::Result<T>,
) -> std::io::Result<(PathBuf, u64, T)> {
    for n in 0..=100u32 {
        let Some(temp) = sibling(near, n) else {
            break;
        };
        // A name in use is someone else's file: not registered, so never removed.
        match REGISTRY.create(kind(temp.clone()), || create(&temp)) {
            Ok((id, made)) => return Ok((temp, id, made)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other(
        "no free name for a temporary beside it",
    ))
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.out {
            Some(out) => out.write(buf),
            None => Err(std::io::Error::other("closed")),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            if let Target::Renamed { temp, id, .. } = &self.target {
                let _ = std::fs::remove_file(temp);
                forget(*id);
            }
        }
    }
}

/// Write `bytes` to `path` (given by `setting`) as [`AtomicFile`] does.
pub fn write_file(setting: &str, path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), FileError> {
    let mut f = AtomicFile::create(setting, path)?;
    f.write_all(bytes.as_ref())
        .map_err(|e| FileError::io(path, e))?;
    f.commit()
}

/// The name of `file` when it lies directly in the folder `dir` (the same folder made
/// absolute, or the same existing folder).
pub fn name_inside(dir: &Path, file: &Path) -> Option<String> {
    let parent = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let abs = |p: &Path| std::path::absolute(p).ok();
    let same = abs(parent).is_some_and(|a| Some(a) == abs(dir)) || same_file(parent, dir);
    same.then(|| file.file_name().map(|n| n.to_string_lossy().into_owned()))
        .flatten()
}

/// Check that the folder `dir` (given by `setting`) may be replaced whole by [`write_all`]: it
/// is named (not `.`, `..` or empty), and does not exist or is a folder holding only files
/// `owned` says the command writes (and none of them an input of the run). To be called before
/// any work, and again by [`write_all`].
pub fn check_dir(setting: &str, dir: &Path, owned: &dyn Fn(&str) -> bool) -> Result<(), FileError> {
    let refuse = |what: String| {
        FileError::path(
            setting,
            dir,
            format!(
                "{what}; the folder is replaced whole (its old contents removed), so move that \
                 away or give another folder"
            ),
        )
    };
    if dir.file_name().is_none() {
        return Err(FileError::path(setting, dir, "give the folder by its name"));
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(_) if dir.exists() && !dir.is_dir() => return Err(refuse("not a folder".into())),
        Err(e) => return Err(FileError::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| FileError::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !is_file || !owned(&name) {
            return Err(refuse(format!(
                "it holds {name}, which this command does not write"
            )));
        }
        check_output(setting, &entry.path(), &[])?;
    }
    Ok(())
}

/// Whether two outputs would be the same file: the same path made absolute, or the same
/// existing file.
fn same_output(a: &Path, b: &Path) -> bool {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    abs(a) == abs(b) || same_file(a, b)
}

/// Refuse two outputs of one run that name the same file (naming both settings): to be called
/// before any work is done.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<(), FileError> {
    for (i, (fa, a)) in outputs.iter().enumerate() {
        for (fb, b) in &outputs[..i] {
            if same_output(a, b) {
                return Err(FileError::setting(
                    fa,
                    format!(
                        "{} is the same file as {fb} {}: give each output its own file",
                        a.display(),
                        b.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Write several outputs of one run (setting, path, bytes), all or none ([`write_all`]).
pub fn write_files(outputs: Vec<(String, PathBuf, Vec<u8>)>) -> Result<(), FileError> {
    write_all(outputs, None)
}

/// A folder an output replaces whole ([`write_all`]): `dir` given by `setting`, the `files`
/// (name, bytes) it will hold, and which names an old folder may hold ([`check_dir`]).
pub struct Folder<'a> {
    /// The setting that named the folder (a flag or a key).
    pub setting: &'a str,
    /// The folder.
    pub dir: &'a Path,
    /// Whether a file name is one this output writes (an old folder may hold only those).
    pub owned: &'a dyn Fn(&str) -> bool,
    /// The files it will hold: name and bytes.
    pub files: Vec<(String, Vec<u8>)>,
}

/// Write several outputs of one run and optionally a folder, all or none. The outputs that lie
/// in the folder go into it; the folder is written beside the old one ([`check_dir`] first).
/// Every regular file is written to its temporary first; only when all of them and the folder
/// are complete are the streams (devices, pipes) written, the files renamed into place and the
/// folder swapped with the old one in one rename (Linux `renameat2(RENAME_EXCHANGE)`; elsewhere,
/// or on a filesystem without it, two renames under the interrupt lock), the old one then
/// removed. A failure or an interrupt before that leaves every destination as it was.
pub fn write_all(
    outputs: Vec<(String, PathBuf, Vec<u8>)>,
    folder: Option<Folder>,
) -> Result<(), FileError> {
    let named: Vec<(&str, &Path)> = outputs
        .iter()
        .map(|(f, p, _)| (f.as_str(), p.as_path()))
        .collect();
    check_distinct(&named)?;
    let mut folder = folder;
    let mut open = Vec::with_capacity(outputs.len());
    for (setting, path, bytes) in outputs {
        if let Some(f) = folder.as_mut() {
            if let Some(name) = name_inside(f.dir, &path) {
                f.files.push((name, bytes));
                continue;
            }
        }
        let mut file = AtomicFile::create(&setting, &path)?;
        // A stream gets its bytes once every file is complete: a failure before that leaves
        // nothing half-written anywhere.
        let later = if file.is_stream() {
            Some((path, bytes))
        } else {
            file.write_all(&bytes)
                .and_then(|()| file.flush())
                .map_err(|e| FileError::io(&path, e))?;
            None
        };
        open.push((file, later));
    }
    let folder = folder.map(|f| NewFolder::write(&f)).transpose()?;
    for (mut f, later) in open {
        if let Some((path, bytes)) = later {
            f.write_all(&bytes).map_err(|e| FileError::io(&path, e))?;
        }
        f.commit()?;
    }
    folder.map_or(Ok(()), NewFolder::commit)
}

/// A folder written beside the one it replaces, until [`NewFolder::commit`] swaps it in; dropped
/// without it, removed.
struct NewFolder {
    dir: PathBuf,
    temp: PathBuf,
    id: u64,
    committed: bool,
}

impl NewFolder {
    fn write(f: &Folder) -> Result<Self, FileError> {
        let names: Vec<&str> = f.files.iter().map(|(n, _)| n.as_str()).collect();
        let owned = |name: &str| (f.owned)(name) || names.contains(&name);
        check_dir(f.setting, f.dir, &owned)?;
        // A link to a folder: the folder it points to is replaced, the link kept.
        let dir = match std::fs::symlink_metadata(f.dir) {
            Ok(m) if m.file_type().is_symlink() => {
                std::fs::canonicalize(f.dir).map_err(|e| FileError::io(f.dir, e))?
            }
            _ => f.dir.to_path_buf(),
        };
        let (temp, id) = temp_dir(&dir)?;
        let new = Self {
            dir,
            temp,
            id,
            committed: false,
        };
        let written = (|| {
            for (name, bytes) in &f.files {
                let mut file = File::create(new.temp.join(name))?;
                file.write_all(bytes)?;
                file.sync_all()?;
            }
            File::open(&new.temp)?.sync_all()
        })();
        written.map_err(|e| FileError::io(&new.dir, e))?;
        Ok(new)
    }

    fn commit(mut self) -> Result<(), FileError> {
        self.committed = true;
        let (dir, temp) = (&self.dir, &self.temp);
        let swapped = commit(self.id, || -> std::io::Result<()> {
            if !dir.exists() {
                return std::fs::rename(temp, dir);
            }
            match exchange(temp, dir) {
                // `temp` now holds the old folder.
                Ok(()) => std::fs::remove_dir_all(temp),
                Err(_) => {
                    // Two renames: the old folder aside, the new one in; back if the second
                    // fails.
                    let old = sibling(dir, u32::MAX).unwrap_or_else(|| temp.with_extension("old"));
                    std::fs::rename(dir, &old)?;
                    if let Err(e) = std::fs::rename(temp, dir) {
                        let _ = std::fs::rename(&old, dir);
                        return Err(e);
                    }
                    std::fs::remove_dir_all(&old)
                }
            }
        });
        if swapped.is_err() && temp.exists() {
            let _ = std::fs::remove_dir_all(temp);
        }
        swapped.map_err(|e| FileError::io(dir, e))
    }
}

impl Drop for NewFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.temp);
            forget(self.id);
        }
    }
}

/// A new empty folder beside `dir` (registered for the interrupt cleanup) and its id.
fn temp_dir(dir: &Path) -> Result<(PathBuf, u64), FileError> {
    fresh(dir, Temp::Dir, |temp| std::fs::create_dir(temp))
        .map(|(temp, id, ())| (temp, id))
        .map_err(|e| FileError::io(dir, e))
}

/// Swap the paths `a` and `b` in one step (both exist).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c =
        |p: &Path| std::ffi::CString::new(p.as_os_str().as_bytes()).map_err(std::io::Error::other);
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: two NUL-terminated paths valid for the call; no memory is handed over.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// A temporary output: a file, or a folder removed with its contents.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Temp {
    File(PathBuf),
    Dir(PathBuf),
}

impl Temp {
    fn remove(&self) {
        match self {
            Self::File(p) => {
                let _ = std::fs::remove_file(p);
            }
            // The writer may still be putting files into the folder (only renames wait for the
            // cleanup's lock), so one pass can find it not empty at its last step: again until
            // it is gone.
            Self::Dir(p) => {
                for _ in 0..REMOVE_DIR_TRIES {
                    match std::fs::remove_dir_all(p) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => continue,
                        _ => break,
                    }
                }
            }
        }
    }
}

/// How many passes the cleanup makes over a temporary folder that is still being written.
const REMOVE_DIR_TRIES: usize = 1000;

/// Temporaries by id.
struct Registry {
    temps: Mutex<Vec<(u64, Temp)>>,
    next: AtomicU64,
}

impl Registry {
    const fn new() -> Self {
        Self {
            temps: Mutex::new(Vec::new()),
            next: AtomicU64::new(1),
        }
    }

    fn temps(&self) -> MutexGuard<'_, Vec<(u64, Temp)>> {
        self.temps.lock().unwrap_or_else(|e| e.into_inner())
    }

    #[cfg(test)]
    fn register(&self, temp: Temp) -> u64 {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        self.temps().push((id, temp));
        id
    }

    /// Make a temporary with `make` and register it, under the lock: a cleanup that holds the
    /// lock has either seen it or runs before it exists, and then it is never made (the lock is
    /// kept until the process ends).
    fn create<T>(
        &self,
        temp: Temp,
        make: impl FnOnce() -> std::io::Result<T>,
    ) -> std::io::Result<(u64, T)> {
        let mut t = self.temps();
        let made = make()?;
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        t.push((id, temp));
        Ok((id, made))
    }

    fn commit<T>(&self, id: u64, step: impl FnOnce() -> T) -> T {
        let mut t = self.temps();
        let out = step();
        t.retain(|(i, _)| *i != id);
        out
    }

    fn clean(&self) -> MutexGuard<'_, Vec<(u64, Temp)>> {
        let mut t = self.temps();
        for (_, temp) in t.drain(..) {
            temp.remove();
        }
        t
    }
}

/// The process's temporaries.
static REGISTRY: Registry = Registry::new();

fn forget(id: u64) {
    REGISTRY.commit(id, || ());
}

fn commit<T>(id: u64, step: impl FnOnce() -> T) -> T {
    REGISTRY.commit(id, step)
}

/// Remove every temporary file and folder of the outputs being written (a door's cleanup when a
/// signal ends the process), and keep the returned lock until the process ends: nothing can be
/// renamed into place or registered after it.
pub fn remove_temporaries() -> MutexGuard<'static, impl Sized> {
    REGISTRY.clean()
}

/// The path of a temporary next to `path`: `.NAME.PID-N.tmp` in its folder.
fn sibling(path: &Path, n: u32) -> Option<PathBuf> {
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

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("advisor-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = scratch("failed");
        let path = dir.join("out.txt");
        std::fs::write(&path, "old").unwrap();
        {
            let mut f = AtomicFile::create("--out", &path).unwrap();
            f.write_all(b"new, but never committed").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        write_file("--out", &path, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "{left:?}");
        let e = check_output("--out", &path, &[("--data", &path)]).unwrap_err();
        assert!(e.to_string().contains("--data"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_cleanup_removes_what_is_registered_and_not_what_was_committed() {
        let r = Registry::new();
        let dir = scratch("cleanup");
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

    #[cfg(unix)]
    #[test]
    fn a_link_is_followed_and_stays_a_link_a_loop_a_folder_and_a_socket_are_refused() {
        let dir = scratch("links");
        let target = dir.join("target.txt");
        std::fs::write(&target, "old").unwrap();
        // A chain of two links, the second relative.
        std::os::unix::fs::symlink("target.txt", dir.join("b")).unwrap();
        std::os::unix::fs::symlink(dir.join("b"), dir.join("a")).unwrap();
        assert_eq!(
            destination("--out", &dir.join("a")).unwrap(),
            Destination::File(dir.join("target.txt"))
        );
        write_file("--out", &dir.join("a"), "new").unwrap();
        assert!(std::fs::symlink_metadata(dir.join("a"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        // A dangling link: its target is created, the link kept.
        std::os::unix::fs::symlink("made.txt", dir.join("dangling")).unwrap();
        write_file("--out", &dir.join("dangling"), "made").unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("made.txt")).unwrap(),
            "made"
        );
        // Only the target and the links: no temporary left beside them.
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a", "b", "dangling", "made.txt", "target.txt"]);
        std::os::unix::fs::symlink("loop", dir.join("loop")).unwrap();
        let e = write_file("--out", &dir.join("loop"), "x").unwrap_err();
        assert!(e.to_string().contains("loop of links"), "{e}");
        let e = write_file("--out", &dir, "x").unwrap_err();
        assert!(
            e.to_string()
                .ends_with("is a folder: give the name of a file"),
            "{e}"
        );
        let sock = dir.join("sock");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        let e = check_output("--out", &sock, &[]).unwrap_err();
        assert!(e.to_string().contains("is a socket"), "{e}");
        assert_eq!(e.setting_name(), Some("--out"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_pipe_is_written_into_and_stays_a_pipe_and_one_without_a_reader_is_refused() {
        use std::os::unix::fs::FileTypeExt;
        let dir = scratch("fifo");
        let fifo = dir.join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a NUL-terminated path valid for the call.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = write_file("--out", &fifo, "x").unwrap_err();
        assert!(e.to_string().contains("named pipe with no reader"), "{e}");
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        // The reader opens the pipe when it gets to run: try until it is there.
        let start = std::time::Instant::now();
        loop {
            match write_file("--out", &fifo, "through the pipe\n") {
                Ok(()) => break,
                Err(e) if start.elapsed().as_secs() < 10 => {
                    assert!(e.to_string().contains("no reader"), "{e}");
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(reader.join().unwrap(), "through the pipe\n");
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

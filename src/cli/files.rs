//! Every file the command line reads or writes, made safe:
//!
//! * **Inputs** (`--problem`, `--measured`, `--data`, `--model`, …) are read through
//!   [`read_input`], within the bounds of [`advisor::limits`] (at most
//!   [`advisor::limits::MAX_INPUT_BYTES`]); a larger file (or `/dev/zero`) is an input error
//!   naming the flag and the file, exit 2. Every input read is remembered for the next point.
//! * **Outputs** are written through [`AtomicFile`] (or [`write_file`]): into a temporary file in
//!   the same folder, renamed over the destination only when complete and synced. An interrupted
//!   or failed run leaves the previous file (or none), never a truncated one; on an error the
//!   temporary file is removed.
//! * An output that is the same file as an input of the run (same path after resolving links,
//!   or the same inode) is refused with exit 2 naming both flags, before anything is written.
//!
//! Writing to stdout is checked by the binary (`main.rs`): a failed write is an error too.

use super::error::CliError;
use super::interrupt::{self, Temp};
use advisor::limits;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The inputs read in this run: (flag, path as given).
static INPUTS: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());

/// Read the input file `path` given by `flag` as UTF-8 text, within the library's bounds
/// ([`advisor::limits::read_input`], the same for every door), and remember it as an input.
pub fn read_input(flag: &str, path: &Path) -> Result<String, CliError> {
    let text = limits::read_input(flag, path)?;
    note_input(flag, path);
    Ok(text)
}

/// Remember `path` as an input given by `flag` without reading it here (e.g. the part files of
/// `advisor merge`, streamed by the library), so that no output replaces it.
pub fn note_input(flag: &str, path: &Path) {
    if let Ok(mut inputs) = INPUTS.lock() {
        inputs.push((flag.into(), path.to_path_buf()));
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

/// Refuse to write `path` (given by `flag`) if it is one of this run's inputs: exit 2 naming
/// both flags. Also for inputs named but not yet read (`inputs`), checked before any work.
pub fn check_output(flag: &str, path: &Path, inputs: &[(&str, &Path)]) -> Result<(), CliError> {
    let read: Vec<(String, PathBuf)> = INPUTS.lock().map(|v| v.clone()).unwrap_or_default();
    let named = inputs
        .iter()
        .map(|&(f, p)| (f.to_string(), p.to_path_buf()));
    for (in_flag, in_path) in read.into_iter().chain(named) {
        if same_file(path, &in_path) {
            return Err(CliError::flag(
                flag,
                format!(
                    "{} is the same file as {in_flag} {}: refusing to overwrite an input \
                     (write to another file)",
                    path.display(),
                    in_path.display()
                ),
            ));
        }
    }
    Ok(())
}

/// An output file written under a temporary name in its folder and renamed over `path` by
/// [`AtomicFile::commit`]. Dropped without a commit (an error, a panic), it removes the temporary
/// file and leaves `path` as it was; on SIGINT, SIGTERM or SIGHUP [`interrupt`] removes it.
pub struct AtomicFile {
    path: PathBuf,
    temp: PathBuf,
    /// The temporary's entry in the interrupt cleanup.
    id: u64,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `path` (given by `flag`), after [`check_output`].
    pub fn create(flag: &str, path: &Path) -> Result<Self, CliError> {
        check_output(flag, path, &[])?;
        let io = |e: std::io::Error| CliError::io(path, e);
        let mut n = 0u32;
        loop {
            let temp = interrupt::sibling(path, n)
                .ok_or_else(|| CliError::path(flag, path, "not a file name"))?;
            // Registered before it exists: an interrupt from here on removes it.
            let id = interrupt::register(Temp::File(temp.clone()));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(file) => {
                    return Ok(Self {
                        path: path.to_path_buf(),
                        temp,
                        id,
                        out: Some(BufWriter::new(file)),
                    })
                }
                Err(e) => {
                    // Not ours: someone else's file of that name is not removed.
                    interrupt::forget(id);
                    if e.kind() == std::io::ErrorKind::AlreadyExists && n < 100 {
                        n += 1;
                    } else {
                        return Err(io(e));
                    }
                }
            }
        }
    }

    /// Flush, sync and rename over the destination: the file appears whole or not at all.
    pub fn commit(mut self) -> Result<(), CliError> {
        let io = |e: std::io::Error| CliError::io(&self.path, e);
        let out = self
            .out
            .take()
            .ok_or_else(|| io(std::io::Error::other("closed")))?;
        let file = out.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        drop(file);
        let renamed = interrupt::commit(self.id, || std::fs::rename(&self.temp, &self.path));
        if renamed.is_err() {
            let _ = std::fs::remove_file(&self.temp);
        }
        renamed.map_err(io)
    }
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
            let _ = std::fs::remove_file(&self.temp);
            interrupt::forget(self.id);
        }
    }
}

/// Write a command's output to stdout and flush it. A closed pipe (`advisor … | head`) is not an
/// error; any other failure (`> /dev/full`) is, naming stdout.
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::io(Path::new("stdout"), e))
        }
        _ => Ok(()),
    }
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

/// Check that the folder `dir` (given by `flag`) may be replaced whole by [`write_all`]: it does
/// not exist, or is a folder holding only files `owned` says the command writes (and none of
/// them an input of the run). To be called before any work, and again by [`write_all`].
pub fn check_dir(flag: &str, dir: &Path, owned: &dyn Fn(&str) -> bool) -> Result<(), CliError> {
    let refuse = |what: String| {
        CliError::path(
            flag,
            dir,
            format!(
                "{what}; the folder is replaced whole (its old contents removed), so move that \
                 away or give another folder"
            ),
        )
    };
    if dir.file_name().is_none() {
        return Err(CliError::path(flag, dir, "give the folder by its name"));
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(_) if dir.exists() && !dir.is_dir() => return Err(refuse("not a folder".into())),
        Err(e) => return Err(CliError::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| CliError::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !is_file || !owned(&name) {
            return Err(refuse(format!(
                "it holds {name}, which this command does not write"
            )));
        }
        check_output(flag, &entry.path(), &[])?;
    }
    Ok(())
}

/// Whether two outputs would be the same file: the same path made absolute, or the same
/// existing file.
fn same_output(a: &Path, b: &Path) -> bool {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    abs(a) == abs(b) || same_file(a, b)
}

/// Refuse two outputs of one run that name the same file (exit 2, naming both flags): to be
/// called before any work is done.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<(), CliError> {
    for (i, (fa, a)) in outputs.iter().enumerate() {
        for (fb, b) in &outputs[..i] {
            if same_output(a, b) {
                return Err(CliError::flag(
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

/// Write several outputs of one run, all or none: each is written to its temporary file first,
/// and only when every one is complete are they renamed over their destinations. A file that
/// cannot be created or written leaves every destination as it was.
pub fn write_files(outputs: Vec<(String, PathBuf, Vec<u8>)>) -> Result<(), CliError> {
    write_all(outputs, None)
}

/// A folder an output replaces whole ([`write_all`]): `dir` given by `flag`, the `files` (name,
/// bytes) it will hold, and which names an old folder may hold ([`check_dir`]).
pub struct Folder<'a> {
    pub flag: &'a str,
    pub dir: &'a Path,
    pub owned: &'a dyn Fn(&str) -> bool,
    pub files: Vec<(String, Vec<u8>)>,
}

/// [`write_files`] with a folder written whole: the outputs that lie in it go into it, the
/// folder is written beside the old one ([`check_dir`] first), and only when every file and the
/// folder are complete are the files renamed into place and the folder swapped with the old one
/// in one rename (Linux `renameat2(RENAME_EXCHANGE)`; elsewhere, or on a filesystem without it,
/// two renames under the interrupt lock), the old one then removed. A failure or an interrupt
/// leaves the old folder as it was, never a mix of two.
pub fn write_all(
    outputs: Vec<(String, PathBuf, Vec<u8>)>,
    folder: Option<Folder>,
) -> Result<(), CliError> {
    let named: Vec<(&str, &Path)> = outputs
        .iter()
        .map(|(f, p, _)| (f.as_str(), p.as_path()))
        .collect();
    check_distinct(&named)?;
    let mut folder = folder;
    let mut open = Vec::with_capacity(outputs.len());
    for (flag, path, bytes) in outputs {
        if let Some(f) = folder.as_mut() {
            if let Some(name) = name_inside(f.dir, &path) {
                f.files.push((name, bytes));
                continue;
            }
        }
        let mut file = AtomicFile::create(&flag, &path)?;
        file.write_all(&bytes).map_err(|e| CliError::io(&path, e))?;
        file.flush().map_err(|e| CliError::io(&path, e))?;
        open.push(file);
    }
    let folder = folder.map(|f| NewFolder::write(&f)).transpose()?;
    for f in open {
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
    fn write(f: &Folder) -> Result<Self, CliError> {
        let names: Vec<&str> = f.files.iter().map(|(n, _)| n.as_str()).collect();
        let owned = |name: &str| (f.owned)(name) || names.contains(&name);
        check_dir(f.flag, f.dir, &owned)?;
        // A link to a folder: the folder it points to is replaced, the link kept.
        let dir = match std::fs::symlink_metadata(f.dir) {
            Ok(m) if m.file_type().is_symlink() => {
                std::fs::canonicalize(f.dir).map_err(|e| CliError::io(f.dir, e))?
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
        written.map_err(|e| CliError::io(&new.dir, e))?;
        Ok(new)
    }

    fn commit(mut self) -> Result<(), CliError> {
        self.committed = true;
        let (dir, temp) = (&self.dir, &self.temp);
        let swapped = interrupt::commit(self.id, || -> std::io::Result<()> {
            if !dir.exists() {
                return std::fs::rename(temp, dir);
            }
            match exchange(temp, dir) {
                // `temp` now holds the old folder.
                Ok(()) => std::fs::remove_dir_all(temp),
                Err(_) => {
                    // Two renames: the old folder aside, the new one in; back if the second
                    // fails.
                    let old = interrupt::sibling(dir, u32::MAX)
                        .unwrap_or_else(|| temp.with_extension("old"));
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
        swapped.map_err(|e| CliError::io(dir, e))
    }
}

impl Drop for NewFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.temp);
            interrupt::forget(self.id);
        }
    }
}

/// A new empty folder beside `dir` (registered for the interrupt cleanup) and its id.
fn temp_dir(dir: &Path) -> Result<(PathBuf, u64), CliError> {
    for n in 0..100 {
        let Some(temp) = interrupt::sibling(dir, n) else {
            break;
        };
        let id = interrupt::register(Temp::Dir(temp.clone()));
        match std::fs::create_dir(&temp) {
            Ok(()) => return Ok((temp, id)),
            Err(e) => {
                interrupt::forget(id);
                if e.kind() != std::io::ErrorKind::AlreadyExists {
                    return Err(CliError::io(dir, e));
                }
            }
        }
    }
    Err(CliError::io(
        dir,
        "no free name for a temporary folder beside it",
    ))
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

/// Write `bytes` to `path` (given by `flag`) atomically.
pub fn write_file(flag: &str, path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), CliError> {
    let mut f = AtomicFile::create(flag, path)?;
    f.write_all(bytes.as_ref())
        .map_err(|e| CliError::io(path, e))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("advisor-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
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
}

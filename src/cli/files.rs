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
            return Err(CliError::Usage(format!(
                "{flag} {} is the same file as {in_flag} {}: refusing to overwrite an input \
                 (write to another file)",
                path.display(),
                in_path.display()
            )));
        }
    }
    Ok(())
}

/// An output file written under a temporary name in its folder and renamed over `path` by
/// [`AtomicFile::commit`]. Dropped without a commit (an error, a panic), it removes the temporary
/// file and leaves `path` as it was.
pub struct AtomicFile {
    path: PathBuf,
    temp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `path` (given by `flag`), after [`check_output`].
    pub fn create(flag: &str, path: &Path) -> Result<Self, CliError> {
        check_output(flag, path, &[])?;
        let io = |e: std::io::Error| CliError::io(path, e);
        let name = path.file_name().ok_or_else(|| {
            CliError::Usage(format!("{flag} {}: not a file name", path.display()))
        })?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut n = 0u32;
        loop {
            let mut temp_name = std::ffi::OsString::from(".");
            temp_name.push(name);
            temp_name.push(format!(".{}-{n}.tmp", std::process::id()));
            let temp = dir.join(temp_name);
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(file) => {
                    return Ok(Self {
                        path: path.to_path_buf(),
                        temp,
                        out: Some(BufWriter::new(file)),
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 100 => n += 1,
                Err(e) => return Err(io(e)),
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
        std::fs::rename(&self.temp, &self.path).map_err(io)?;
        Ok(())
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

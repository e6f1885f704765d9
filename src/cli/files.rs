//! Every file the command line reads or writes, made safe:
//!
//! * **Inputs** (`--problem`, `--measured`, `--data`, `--model`, …) are read through
//!   [`read_input`], within the bounds of [`advisor::limits`] (at most
//!   [`advisor::limits::MAX_INPUT_BYTES`]); a larger file (or `/dev/zero`) is an input error
//!   naming the flag and the file, exit 2. Every input read is noted ([`note_input`]), so that no
//!   output replaces it.
//! * **Outputs** are written by the library's one writer, [`advisor::files`], which every door
//!   shares: a regular file atomically (a temporary file renamed over it when complete), a link
//!   followed to its target, a device or a named pipe written into directly, a socket or a pipe
//!   with no reader refused; a report folder swapped in whole; an output equal to an input
//!   refused before anything is written (exit 2 naming both flags).
//!
//! Writing to stdout is checked by the binary (`main.rs`): a failed write is an error too.

use super::error::CliError;
pub use advisor::files::{
    check_dir, check_distinct, check_output, name_inside, note_input, write_all, write_file,
    write_files, AtomicFile, Folder,
};
use advisor::limits;
use std::io::Write;
use std::path::Path;

/// Read the input file `path` given by `flag` as UTF-8 text, within the library's bounds
/// ([`advisor::limits::read_input`], the same for every door), and note it as an input.
pub fn read_input(flag: &str, path: &Path) -> Result<String, CliError> {
    let text = limits::read_input(flag, path)?;
    note_input(flag, path);
    Ok(text)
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

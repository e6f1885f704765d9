//! The input contract every door applies (the command line, the Python package, the FMU): how
//! much of a file is read, and where the bounds on counts and sampling steps are, so that no
//! input can abort the process or make it allocate without bound. One piece of code for each
//! bound; the doors call it and word its typed errors in their own terms (a flag, a keyword
//! argument, a resource file).
//!
//! * **Files** are read by [`read_input`] / [`read_input_bytes`]: at most [`MAX_INPUT_BYTES`]
//!   (the read stops one byte past the limit, so `/dev/zero` or a named pipe that never ends
//!   costs 64 MiB, not the machine). Everything parsed from a file is then bounded by its size:
//!   a CSV line, a JSON or TOML value. Nesting depth is bounded by the parsers themselves
//!   (serde_json refuses more than 128 levels, toml_edit more than 80), with an error, not a
//!   stack overflow.
//! * **Traces** hold at most [`MAX_TRACE_SAMPLES`] samples: `Simulation::trace` refuses a finer
//!   step with the smallest step this run allows (`simulate::trace`).
//! * **Counts**: a sweep grid at most `study::MAX_POINTS` points, a `START..END:COUNT` list at
//!   most `units::MAX_COUNT` values, an unsharded Monte Carlo check `optimize::montecarlo::
//!   MAX_SAMPLES` samples; each is refused where it is parsed, naming the setting.
//!
//! Nothing here prints; errors carry the setting that named the file and the path as fields.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest input file read, bytes (64 MiB: a measured record of a million samples with seven
/// columns is ~100 bytes a row, i.e. ~100 MB would be absurd for a CSV the tool interpolates).
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Most samples of one trace (a time series sampled every trace step): 10⁷ rows are ~1.1 GB of
/// CSV and 560 MB in memory; a step that fine is far below the solver's own steps (a braking run
/// takes a few thousand), so a finer one adds no information, only size.
pub const MAX_TRACE_SAMPLES: usize = 10_000_000;

/// Why an input file was not read. Every variant names the setting that gave the file (a flag
/// such as `--problem`, a keyword argument such as `problem`) and its path.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read (the system's message).
    #[error("{setting} {}: {error}", path.display())]
    Io {
        setting: String,
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    /// The file holds more than [`MAX_INPUT_BYTES`].
    #[error("{setting} {}: larger than {} MiB, the limit of an input file", path.display(), limit_bytes >> 20)]
    TooLarge {
        setting: String,
        path: PathBuf,
        limit_bytes: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{setting} {}: not UTF-8 text (invalid byte at offset {offset})", path.display())]
    NotText {
        setting: String,
        path: PathBuf,
        offset: usize,
    },
}

impl ReadError {
    /// The setting that named the file.
    pub fn setting(&self) -> &str {
        match self {
            Self::Io { setting, .. }
            | Self::TooLarge { setting, .. }
            | Self::NotText { setting, .. } => setting,
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::TooLarge { path, .. } | Self::NotText { path, .. } => {
                path
            }
        }
    }
}

/// Read the input file `path` given by `setting`, at most [`MAX_INPUT_BYTES`], as UTF-8 text.
pub fn read_input(setting: &str, path: &Path) -> Result<String, ReadError> {
    let bytes = read_input_bytes(setting, path)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        setting: setting.into(),
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// [`read_input`] without the UTF-8 check.
pub fn read_input_bytes(setting: &str, path: &Path) -> Result<Vec<u8>, ReadError> {
    let io = |error: std::io::Error| ReadError::Io {
        setting: setting.into(),
        path: path.to_path_buf(),
        error,
    };
    let file = File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(ReadError::TooLarge {
            setting: setting.into(),
            path: path.to_path_buf(),
            limit_bytes: MAX_INPUT_BYTES,
        });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_endless_file_is_refused_at_the_limit_naming_the_setting_and_the_path() {
        let e = read_input("problem", Path::new("/dev/zero")).unwrap_err();
        assert!(
            matches!(e, ReadError::TooLarge { limit_bytes, .. } if limit_bytes == MAX_INPUT_BYTES)
        );
        assert_eq!(e.setting(), "problem");
        assert_eq!(e.path(), Path::new("/dev/zero"));
        assert_eq!(
            e.to_string(),
            "problem /dev/zero: larger than 64 MiB, the limit of an input file"
        );
    }

    #[test]
    fn missing_and_binary_files_are_named() {
        let e = read_input("--data", Path::new("/nonexistent/x.csv")).unwrap_err();
        assert!(
            matches!(&e, ReadError::Io { error, .. } if error.kind() == std::io::ErrorKind::NotFound)
        );
        assert!(
            e.to_string().starts_with("--data /nonexistent/x.csv: "),
            "{e}"
        );
        let dir = std::env::temp_dir().join(format!("advisor-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bin");
        std::fs::write(&path, b"ok\xff").unwrap();
        let e = read_input("--model", &path).unwrap_err();
        assert!(matches!(e, ReadError::NotText { offset: 2, .. }), "{e}");
        assert_eq!(read_input_bytes("--model", &path).unwrap(), b"ok\xff");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! The input contract every door applies (the command line, the Python package, the FMU): how
//! much of a file is read, and where the bounds on counts and sampling steps are, so that no
//! input can abort the process or make it allocate without bound. One piece of code for each
//! bound; the doors call it and word its typed errors in their own terms (a flag, a keyword
//! argument, a resource file).
//!
//! * **Files** are read by [`read_input`] / `read_input_bytes`: at most `MAX_INPUT_BYTES`
//!   (the read stops one byte past the limit, so `/dev/zero` or a named pipe that never ends
//!   costs 64 MiB, not the machine). Everything parsed from a file is then bounded by its size:
//!   a CSV line, a JSON or TOML value. Nesting depth is bounded by the parsers themselves
//!   (serde_json refuses more than 128 levels, toml_edit more than 80), with an error, not a
//!   stack overflow.
//! * **Traces** hold at most [`MAX_TRACE_SAMPLES`] samples: `Simulation::trace` refuses a finer
//!   step with the smallest step this run allows (`simulate::trace`).
//! * **JSON** (request bodies, rule, calibration and model files) is parsed by [`json`]: an
//!   object that has a key twice is refused naming the key and its line (serde_json's own
//!   reading keeps the last one silently, so the first would be lost without a word).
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
pub(crate) const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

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
        /// The setting that named the file (a flag or a problem-file key).
        setting: String,
        /// The file's path.
        path: PathBuf,
        /// The system's error.
        #[source]
        error: std::io::Error,
    },
    /// The file holds more than `MAX_INPUT_BYTES`.
    #[error("{setting} {}: larger than {} MiB, the limit of an input file", path.display(), limit_bytes >> 20)]
    TooLarge {
        /// The setting that named the file (a flag or a problem-file key).
        setting: String,
        /// The file's path.
        path: PathBuf,
        /// The size limit of an input file, bytes.
        limit_bytes: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{setting} {}: not UTF-8 text (invalid byte at offset {offset})", path.display())]
    NotText {
        /// The setting that named the file (a flag or a problem-file key).
        setting: String,
        /// The file's path.
        path: PathBuf,
        /// Byte offset of the first invalid UTF-8 byte.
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

/// Read the input file `path` given by `setting`, at most `MAX_INPUT_BYTES`, as UTF-8 text.
pub fn read_input(setting: &str, path: &Path) -> Result<String, ReadError> {
    let bytes = read_input_bytes(setting, path)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        setting: setting.into(),
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// [`read_input`] without the UTF-8 check.
pub(crate) fn read_input_bytes(setting: &str, path: &Path) -> Result<Vec<u8>, ReadError> {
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

/// Parse JSON `text` as [`serde_json`] does, refusing an object that has a key twice: `{"mass":
/// 1, "mass": 2}` is `duplicate key "mass" at line 1 column 18` (where the second one ends). Nesting is bounded as in
/// serde_json (128 levels).
pub fn json(text: &str) -> Result<serde_json::Value, serde_json::Error> {
    serde_json::from_str::<Strict>(text).map(|s| s.0)
}

/// [`json`] of bytes (an HTTP body).
pub fn json_slice(bytes: &[u8]) -> Result<serde_json::Value, serde_json::Error> {
    serde_json::from_slice::<Strict>(bytes).map(|s| s.0)
}

/// JSON `text` as a `T` (a file format's struct), after [`json`]'s check for doubled keys:
/// serde's own errors (a missing field, a wrong type) keep their positions in the text.
pub fn json_as<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, serde_json::Error> {
    json(text)?;
    serde_json::from_str(text)
}

/// A JSON value read with every object's keys checked for doubles.
struct Strict(serde_json::Value);

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into))
    }
    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_none<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        serde::Deserialize::deserialize(d).map(|s: Strict| s.0)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(serde_json::Value::Array(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut object = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if object.contains_key(&key) {
                return Err(serde::de::Error::custom(format_args!(
                    "duplicate key {key:?}"
                )));
            }
            let Strict(v) = map.next_value()?;
            object.insert(key, v);
        }
        Ok(serde_json::Value::Object(object))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_with_a_doubled_key_is_refused_naming_it_and_its_place() {
        let e = json("{\"mass\": 1,\n \"opening\": {\"a\": 1, \"a\": 2}}").unwrap_err();
        assert_eq!(e.to_string(), "duplicate key \"a\" at line 2 column 24");
        let e = json_slice(b"{\"mass\": 1, \"mass\": 2}").unwrap_err();
        assert!(e.to_string().starts_with("duplicate key \"mass\""), "{e}");
        // Everything else reads as serde_json reads it.
        let text =
            r#"{"a": [1, -2, 3.5, 1e300, "x", null, true, {"b": {}}], "c": 18446744073709551615}"#;
        assert_eq!(
            json(text).unwrap(),
            serde_json::from_str::<serde_json::Value>(text).unwrap()
        );
        let deep = format!("{}{}", "[".repeat(200), "]".repeat(200));
        assert!(json(&deep)
            .unwrap_err()
            .to_string()
            .contains("recursion limit"));
        #[derive(serde::Deserialize, Debug)]
        struct F {
            #[allow(dead_code)]
            x: std::collections::BTreeMap<String, f64>,
        }
        let e = json_as::<F>(r#"{"x": {"k": 1, "k": 2}}"#).unwrap_err();
        assert!(e.to_string().starts_with("duplicate key \"k\""), "{e}");
        assert!(json_as::<F>(r#"{"x": {"k": 1}}"#).is_ok());
    }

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

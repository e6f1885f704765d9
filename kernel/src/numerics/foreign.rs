//! A failure of a library we call (argmin's executor, the zip writer), kept as the error it
//! was: [`ForeignError`] names what we were doing and holds the foreign error as its
//! [`source`](std::error::Error::source), so a caller can walk the chain instead of reading
//! flattened text. It is `Clone` and `PartialEq` (on the rendered text) so that the error
//! enums that carry it keep those derives.

use std::error::Error;
use std::fmt;
use std::sync::Arc;

/// A foreign library's error with the context it happened in.
#[derive(Debug, Clone)]
pub struct ForeignError {
    /// What we were doing, e.g. "the local search" (lower case, no trailing period).
    pub context: &'static str,
    source: Arc<dyn Error + Send + Sync + 'static>,
}

impl ForeignError {
    /// Keep `source` (any error, or argmin's `anyhow`-style error) under `context`.
    pub fn new(context: &'static str, source: impl Into<Box<dyn Error + Send + Sync>>) -> Self {
        Self {
            context,
            source: Arc::from(source.into()),
        }
    }
}

impl fmt::Display for ForeignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.context, self.source)
    }
}

impl Error for ForeignError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        Some(&*self.source)
    }
}

impl PartialEq for ForeignError {
    fn eq(&self, other: &Self) -> bool {
        self.context == other.context && self.source.to_string() == other.source.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_foreign_error_as_its_source() {
        let io = std::io::Error::other("disk full");
        let e = ForeignError::new("writing the archive", io);
        assert_eq!(e.to_string(), "writing the archive: disk full");
        assert_eq!(e.source().unwrap().to_string(), "disk full");
        let again = e.clone();
        assert_eq!(e, again);
        assert_ne!(e, ForeignError::new("other", "disk full"));
    }
}

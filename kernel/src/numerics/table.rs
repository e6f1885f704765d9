//! Tables of rows held as text cells: the CSV a sweep writes, read back for plots and fits.
//!
//! A column's name carries its SI unit as a suffix (`mass_kg`, `opening_m`, `peak_pressure_pa`,
//! the convention of [`crate::params::ParamSpec::column`]); [`column_dim`] reads the dimension
//! back from it, so that a quantity given for a column (a contour level, a filter value) can be
//! parsed with its unit.

use crate::units::Dim;

/// Why a table could not be read or a column not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The text is not CSV with a header (the CSV reader's message).
    #[error("{message}")]
    Csv {
        /// The CSV reader's message.
        message: String,
    },
    /// A column name that the table does not have.
    #[error("no column '{column}' (columns: {available})")]
    UnknownColumn {
        /// The column asked for.
        column: String,
        /// The table's columns, listed.
        available: String,
    },
    /// A header names a column twice: which one a name means would be a guess.
    #[error("column '{column}' appears twice in the header (columns {first} and {second})")]
    DuplicateColumn {
        /// The repeated column name.
        column: String,
        /// Index of its first occurrence.
        first: usize,
        /// Index of its second occurrence.
        second: usize,
    },
}

impl TableError {
    fn csv(e: csv::Error) -> Self {
        Self::Csv {
            message: e.to_string(),
        }
    }
}

/// A table of rows held as text cells, e.g. a sweep CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The header's column names.
    pub columns: Vec<String>,
    /// The rows, one string per column.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Parse CSV text with a header.
    pub fn from_csv(text: &str) -> Result<Self, TableError> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let columns: Vec<String> = r
            .headers()
            .map_err(TableError::csv)?
            .iter()
            .map(str::to_string)
            .collect();
        for (j, c) in columns.iter().enumerate() {
            if let Some(i) = columns[..j].iter().position(|o| o == c) {
                return Err(TableError::DuplicateColumn {
                    column: c.clone(),
                    first: i + 1,
                    second: j + 1,
                });
            }
        }
        let rows = r
            .records()
            .map(|rec| {
                rec.map(|r| r.iter().map(str::to_string).collect())
                    .map_err(TableError::csv)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { columns, rows })
    }

    /// Index of column `name`, or an error listing the columns.
    pub fn column(&self, name: &str) -> Result<usize, TableError> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| TableError::UnknownColumn {
                column: name.into(),
                available: self.columns.join(", "),
            })
    }

    /// Numeric value of cell (`row`, `col`); NaN when empty or not a number (failed points).
    pub fn value(&self, row: usize, col: usize) -> f64 {
        self.rows[row]
            .get(col)
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(f64::NAN)
    }
}

/// Column-name suffixes and the dimension of the SI values they mark, tried in this order
/// (`_m_s` before `_m` and `_s`).
pub(crate) const COLUMN_SUFFIXES: [(&str, Dim); 6] = [
    ("_pa", Dim::Pressure),
    ("_m2", Dim::Area),
    ("_m_s", Dim::Velocity),
    ("_m", Dim::Length),
    ("_s", Dim::Time),
    ("_kg", Dim::Mass),
];

/// The unit suffix of a column and its dimension (`peak_pressure_pa` → `("_pa", Pressure)`).
pub fn column_suffix(column: &str) -> Option<(&'static str, Dim)> {
    COLUMN_SUFFIXES
        .iter()
        .find(|(s, _)| column.ends_with(s))
        .copied()
}

/// The dimension of a column's SI values, from its suffix (for quantities given for a column,
/// e.g. a contour level); dimensionless without a known suffix.
pub fn column_dim(column: &str) -> Dim {
    column_suffix(column).map_or(Dim::Dimensionless, |(_, d)| d)
}

//! The data a surrogate is fitted to: input columns and one response column of a sweep table,
//! failed rows skipped, filtered rows dropped, units from the column names.

use super::SurrogateError;
use crate::numerics::table::{column_dim, Table};

/// Data to fit: rows of inputs and one response.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The input columns.
    pub inputs: Vec<String>,
    /// The response column.
    pub response: String,
    /// The inputs' values, one row per data point.
    pub x: Vec<Vec<f64>>,
    /// The response's values, one per data point.
    pub y: Vec<f64>,
    /// Data rows (1-based) left out because the sweep marked them failed (`error` column).
    pub skipped: Vec<usize>,
}

impl Dataset {
    /// Columns `inputs` and `response` of a sweep table. Rows with a non-empty `error` cell
    /// (failed sweep points) are skipped; rows not matching every `filter` (column = value,
    /// relative 1e-9) are dropped; any other non-finite cell is an error naming row and column.
    pub fn from_table(
        t: &Table,
        inputs: &[String],
        response: &str,
        filters: &[(String, f64)],
    ) -> Result<Self, SurrogateError> {
        let col = |name: &str| {
            t.column(name).map_err(|_| SurrogateError::UnknownColumn {
                column: name.into(),
                available: t.columns.join(", "),
            })
        };
        if inputs.is_empty() {
            return Err(SurrogateError::NoInputs);
        }
        for (i, a) in inputs.iter().enumerate() {
            if inputs[..i].contains(a) || a == response {
                return Err(SurrogateError::RepeatedInput { column: a.clone() });
            }
        }
        let ix: Vec<usize> = inputs.iter().map(|c| col(c)).collect::<Result<_, _>>()?;
        let iy = col(response)?;
        let ie = t.columns.iter().position(|c| c == "error");
        let filt: Vec<(usize, f64, &str)> = filters
            .iter()
            .map(|(c, v)| Ok((col(c)?, *v, c.as_str())))
            .collect::<Result<_, SurrogateError>>()?;
        let (mut x, mut y, mut skipped) = (vec![], vec![], vec![]);
        for r in 0..t.rows.len() {
            if ie.is_some_and(|e| t.rows[r].get(e).is_some_and(|s| !s.trim().is_empty())) {
                skipped.push(r + 1);
                continue;
            }
            let keep = filt.iter().all(|&(c, v, _)| {
                let a = t.value(r, c);
                (a - v).abs() <= 1e-9 * v.abs().max(a.abs()).max(1e-300)
            });
            if !keep {
                continue;
            }
            let get = |c: usize, name: &str| {
                let v = t.value(r, c);
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(SurrogateError::BadValue {
                        row: r + 1,
                        line: r + 2,
                        column: name.into(),
                        text: t.rows[r].get(c).cloned().unwrap_or_default(),
                    })
                }
            };
            let row: Vec<f64> = ix
                .iter()
                .zip(inputs)
                .map(|(&c, n)| get(c, n))
                .collect::<Result<_, _>>()?;
            y.push(get(iy, response)?);
            x.push(row);
        }
        if let Some(&(_, _, name)) = filt.first() {
            if x.is_empty() {
                return Err(SurrogateError::NoRowMatches {
                    column: name.into(),
                });
            }
        }
        Ok(Self {
            inputs: inputs.to_vec(),
            response: response.into(),
            x,
            y,
            skipped,
        })
    }
}

/// SI unit of a column from its suffix (`_kg` → kg, `_m_s` → m/s, `_pa` → Pa), "" if none.
pub fn column_unit(column: &str) -> String {
    column_dim(column).si_unit().to_string()
}

//! The columns that say whose results a row is: first in every Parquet file a cell writes,
//! so that `pl.scan_parquet("runs/<experiment>/**/curve.parquet")` (polars, DuckDB, pyarrow)
//! recovers every key without parsing a path.
//!
//! The keys live in the files rather than only in Hive-style folder names
//! (`task=hopper/...`): pyarrow's and pandas' directory readers infer Hive partitions as
//! dictionary columns and refuse to merge them with the same columns stored in the files
//! ("Unable to merge: Field task has incompatible types"), while keys in the files alone are
//! read the same way by every client, with or without Hive discovery.

use polars::prelude::*;

use crate::experiment::{Cell, Experiment};

/// The key columns, in the order every file holds them.
pub const KEY_COLUMNS: [&str; 6] = ["experiment", "profile", "task", "method", "variant", "seed"];

/// The keys of one cell.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CellKeys {
    /// The experiment's `name`.
    pub experiment: String,
    /// The profile the cell ran under (`paper` when none was given).
    pub profile: String,
    pub task: String,
    /// The algorithm (`td3`, `c2hrl`, ...).
    pub method: String,
    /// The configuration of the method: the method's own name for a plain method, else the
    /// variant's (`td3-repo2019`, `c2hrl[mu=0.1]`).
    pub variant: String,
    pub seed: u64,
}

impl CellKeys {
    /// The keys of `cell` in `experiment`.
    #[must_use]
    pub fn of(experiment: &Experiment, cell: &Cell) -> Self {
        Self {
            experiment: experiment.name.clone(),
            profile: experiment.profile.clone(),
            task: cell.task.name().to_owned(),
            method: cell.method.to_string(),
            variant: cell.variant.to_string(),
            seed: cell.seed,
        }
    }

    /// `frame` with the key columns in front, one value per row.
    pub fn prepend(&self, mut frame: DataFrame) -> PolarsResult<DataFrame> {
        let rows = vec![self.clone(); frame.height()];
        for (i, key) in Self::columns(&rows).into_iter().enumerate() {
            frame.insert_column(i, key)?;
        }
        Ok(frame)
    }

    /// The key columns of `rows`, one row each.
    #[must_use]
    pub fn columns(rows: &[Self]) -> Vec<Column> {
        let text = |name: &str, f: fn(&Self) -> &str| {
            Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
        };
        vec![
            text("experiment", |k| &k.experiment),
            text("profile", |k| &k.profile),
            text("task", |k| &k.task),
            text("method", |k| &k.method),
            text("variant", |k| &k.variant),
            Column::new("seed".into(), rows.iter().map(|k| k.seed).collect::<Vec<_>>()),
        ]
    }

    /// `frame` (read from this cell's folder) with its key columns checked against these
    /// keys; a file of an older c2hrl, written without them, gets them. The error names the
    /// first key that differs: a folder copied or moved from another cell.
    pub fn check_or_add(&self, frame: DataFrame) -> Result<DataFrame, KeyError> {
        if frame.column("experiment").is_err() {
            return Ok(self.prepend(frame)?);
        }
        let expected = self.prepend(DataFrame::empty_with_height(1))?;
        for name in KEY_COLUMNS {
            let stored = frame.column(name)?;
            let want = expected.column(name)?;
            let want_value = want.get(0).unwrap_or(AnyValue::Null);
            if let Some(found) = stored.as_materialized_series().iter().find(|v| *v != want_value) {
                return Err(KeyError::OtherCell {
                    key: name,
                    found: found.to_string(),
                    expected: want_value.to_string(),
                });
            }
        }
        Ok(frame)
    }
}

/// Why a result file's key columns are not its cell's.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    #[error("holds the results of {key} {found}, not {expected} (a folder copied from another cell?)")]
    OtherCell { key: &'static str, found: String, expected: String },
    #[error(transparent)]
    Frame(#[from] PolarsError),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(experiment: &str) -> CellKeys {
        CellKeys {
            experiment: experiment.into(),
            profile: "quick".into(),
            task: "hopper".into(),
            method: "td3".into(),
            variant: "td3".into(),
            seed: 3,
        }
    }

    #[test]
    fn files_carry_their_keys_and_another_cell_s_file_is_named() {
        let frame = DataFrame::new_infer_height(vec![Column::new("x".into(), vec![1.0, 2.0])]).unwrap();
        let keyed = keys("table2").prepend(frame.clone()).unwrap();
        let names: Vec<&str> = keyed.get_column_names().iter().map(|n| n.as_str()).collect();
        assert_eq!(names[..6], KEY_COLUMNS);
        assert_eq!(keys("table2").check_or_add(keyed.clone()).unwrap(), keyed);
        // A file of an older c2hrl, without keys, gets them.
        assert_eq!(keys("table2").check_or_add(frame).unwrap(), keyed);
        let error = keys("table4").check_or_add(keyed).unwrap_err();
        assert!(
            error.to_string().contains("experiment")
                && error.to_string().contains("table2")
                && error.to_string().contains("table4"),
            "{error}"
        );
    }
}

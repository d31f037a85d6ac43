//! Reading a conformance folder: `manifest.json` and the `NAME.init.csv` / `NAME.steps.csv`
//! pairs (format: the folder's README).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::ConformanceError;

/// `manifest.json`: provenance and one entry per variant.
#[derive(Debug, Deserialize)]
pub struct Manifest {
    pub gymnasium: String,
    pub mujoco_bindings: String,
    pub variants: Vec<Variant>,
}

/// One variant: a task with its make kwargs and recorded episodes.
#[derive(Debug, Deserialize)]
pub struct Variant {
    pub name: String,
    pub env_id: String,
    pub make_kwargs: MakeKwargs,
    pub xml_sha256: String,
    pub obs_dim: usize,
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub max_episode_steps: usize,
    pub info_keys: Vec<String>,
    pub episodes: Vec<EpisodeRecord>,
}

/// The Gymnasium constructor kwargs the vectors use.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MakeKwargs {
    pub terminate_when_unhealthy: Option<bool>,
    pub use_contact_forces: Option<bool>,
}

/// An episode's recorded length and ending.
#[derive(Debug, Deserialize)]
pub struct EpisodeRecord {
    pub episode: usize,
    pub steps: usize,
    pub end: String,
}

impl Manifest {
    pub fn read(dir: &Path) -> Result<Self, ConformanceError> {
        let path = dir.join("manifest.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| ConformanceError::Io { path: path.clone(), source })?;
        serde_json::from_str(&text).map_err(|e| ConformanceError::Format { path, message: e.to_string() })
    }
}

/// A numeric CSV table with named columns.
#[derive(Debug)]
pub struct Table {
    pub path: PathBuf,
    columns: BTreeMap<String, usize>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: PathBuf) -> Result<Self, ConformanceError> {
        let format = |message: String| ConformanceError::Format { path: path.clone(), message };
        let mut reader = csv::Reader::from_path(&path).map_err(|e| format(e.to_string()))?;
        let columns = reader
            .headers()
            .map_err(|e| format(e.to_string()))?
            .iter()
            .enumerate()
            .map(|(i, h)| (h.to_owned(), i))
            .collect();
        let mut rows = Vec::new();
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format(e.to_string()))?;
            // Shortest round-trip decimals: Rust's parser recovers the exact doubles.
            let row = record
                .iter()
                .map(|field| {
                    field
                        .parse::<f64>()
                        .map_err(|_| format(format!("line {}: {field:?} is not a number", line + 2)))
                })
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(row);
        }
        Ok(Self { path, columns, rows })
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Result<usize, ConformanceError> {
        self.columns.get(name).copied().ok_or_else(|| ConformanceError::Format {
            path: self.path.clone(),
            message: format!("missing column {name:?}"),
        })
    }

    /// The indices of `prefix0 … prefix{n-1}`.
    pub fn vector_columns(&self, prefix: &str, n: usize) -> Result<Vec<usize>, ConformanceError> {
        (0..n).map(|i| self.column(&format!("{prefix}{i}"))).collect()
    }
}

//! Saved policies: a finished cell's deterministic policy as a `safetensors` file, readable
//! without c2hrl (`safetensors.numpy.load_file` in Python, the `safetensors` crate in Rust).
//!
//! Tensors: `net{n}.layer{k}.weight` (shape `[outputs, inputs]`, row-major, so that a
//! layer computes `W @ x + b` as in PyTorch), `.bias` (`[outputs]`), and for layers with
//! a layer norm `.norm_gain` and `.norm_shift`, all f32. The header's metadata key `c2hrl`
//! holds a JSON [`PolicyHeader`]: whose policy it is, every layer's sizes, norm and
//! activation, how the last output becomes an action, and the evaluation it reproduces.
//! SCHEMA.md documents it for readers outside c2hrl.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use algorithms::evaluation::EvalPoint;
use algorithms::nn::{LayerSpec, Mlp, ShapeError, Tensor, TensorKind};
use algorithms::policy::{ActionMap, DeterministicPolicy};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use super::keys::CellKeys;
use crate::experiment::{EnvOptions, ResolvedCell};
use crate::files::write_atomically;
use crate::run::method_state::FinalPolicy;
use crate::run::session::TrainResult;

/// The format this module writes and reads.
pub const FORMAT: &str = "c2hrl-policy/1";

/// The file of a cell's reported policy.
pub const POLICY_FILE: &str = "policy.safetensors";

/// The file of C2HRL's pool member `index` (every member is saved, the reported one also as
/// [`POLICY_FILE`]).
#[must_use]
pub fn pool_file(index: usize, agent: &str) -> String {
    format!("policy-pool{index}-{agent}.safetensors")
}

/// What a policy file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyHeader {
    /// [`FORMAT`].
    pub format: String,
    pub experiment: String,
    pub profile: String,
    pub task: String,
    pub method: String,
    pub variant: String,
    pub seed: u64,
    /// The agent (`td3`, `sac`, `ea`) and, in a C2HRL pool, its index.
    pub agent: String,
    pub pool_index: Option<usize>,
    /// Training environment steps when it was saved (the end of the run).
    pub env_steps: usize,
    /// The observation it reads: the task's Gymnasium v4 observation, unnormalised.
    pub observation_dim: usize,
    pub action_dim: usize,
    /// Every network's layers, in the order they are applied.
    pub networks: Vec<Vec<LayerSpec>>,
    /// How the last network's output becomes an action.
    pub action_map: ActionMap,
    /// The evaluation protocol of the cell: episodes, and whether every evaluation restarts
    /// the start-state stream of seed + 100 (only then is an evaluation reproducible alone).
    pub eval_episodes: usize,
    pub reseed_each_eval: bool,
    /// The task options it was trained and evaluated with (contact forces, a v2-era
    /// observation, the impact cost); absent when they are Gymnasium v4's defaults.
    #[serde(default, skip_serializing_if = "EnvOptions::is_default")]
    pub env: EnvOptions,
    /// The evaluation this policy gave in the cell, when it is the one the curve reports last.
    pub recorded: Option<EvalPoint>,
}

/// Saves every final policy of `result` into the cell folder `dir`; returns the file names.
pub fn save_all(
    dir: &Path,
    keys: &CellKeys,
    cell: &ResolvedCell,
    result: &TrainResult,
) -> std::io::Result<Vec<String>> {
    let mut files = Vec::new();
    let last = result.curve.last();
    for saved in &result.policies {
        let recorded = if saved.reported { last } else { None };
        let steps = last.map_or(cell.total_steps, |p| p.env_steps);
        let header = header(keys, cell, saved, steps, recorded);
        let mut names = Vec::new();
        if let Some(index) = saved.pool_index {
            names.push(pool_file(index, &saved.policy.agent));
        }
        if saved.reported {
            names.push(POLICY_FILE.to_owned());
        }
        for name in names {
            save(&dir.join(&name), &saved.policy, &header)?;
            files.push(name);
        }
    }
    files.extend(evaluated_files(dir)?);
    Ok(files)
}

/// The folder of the policies saved at each evaluation (`policies.every_evaluation`).
pub const EVALUATED_DIR: &str = "policies";

/// Saves the reported one of `policies` as the policy of the evaluation `point`, into
/// `dir`'s [`EVALUATED_DIR`].
pub fn save_evaluated(
    dir: &Path,
    keys: &CellKeys,
    cell: &ResolvedCell,
    policies: &[FinalPolicy],
    point: &EvalPoint,
) -> std::io::Result<()> {
    let Some(saved) = policies.iter().find(|p| p.reported) else { return Ok(()) };
    let folder = dir.join(EVALUATED_DIR);
    std::fs::create_dir_all(&folder)?;
    let path = folder.join(format!("step-{:09}.safetensors", point.env_steps));
    save(&path, &saved.policy, &header(keys, cell, saved, point.env_steps, Some(point)))
}

/// The policies saved at each evaluation so far, as paths relative to `dir`, in step order.
pub fn evaluated_files(dir: &Path) -> std::io::Result<Vec<String>> {
    let folder = dir.join(EVALUATED_DIR);
    if !folder.exists() {
        return Ok(Vec::new());
    }
    let mut files: Vec<String> = std::fs::read_dir(&folder)?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".safetensors") && !crate::files::is_partial(name))
        .map(|name| format!("{EVALUATED_DIR}/{name}"))
        .collect();
    files.sort();
    Ok(files)
}

/// The header of `saved`, a policy of the cell `keys` after `env_steps` training steps.
fn header(
    keys: &CellKeys,
    cell: &ResolvedCell,
    saved: &FinalPolicy,
    env_steps: usize,
    recorded: Option<&EvalPoint>,
) -> PolicyHeader {
    let policy = &saved.policy;
    PolicyHeader {
        format: FORMAT.into(),
        experiment: keys.experiment.clone(),
        profile: keys.profile.clone(),
        task: keys.task.clone(),
        method: keys.method.clone(),
        variant: keys.variant.clone(),
        seed: keys.seed,
        agent: policy.agent.clone(),
        pool_index: saved.pool_index,
        env_steps,
        observation_dim: policy.observation_dim(),
        action_dim: policy.action_dim(),
        networks: policy.networks.iter().map(Mlp::layer_specs).collect(),
        action_map: policy.map.clone(),
        eval_episodes: cell.eval_episodes(),
        reseed_each_eval: cell.eval.reseed_each_eval,
        env: cell.env,
        recorded: recorded.cloned(),
    }
}

/// Writes `policy` with its header to `path`, atomically.
pub fn save(path: &Path, policy: &DeterministicPolicy, header: &PolicyHeader) -> std::io::Result<()> {
    let mut tensors = Vec::new();
    for (n, network) in policy.networks.iter().enumerate() {
        let params = network.params();
        for (name, tensor) in named_tensors(n, network) {
            // Stored column-major; written row by row.
            let mut bytes = Vec::with_capacity(tensor.len() * 4);
            for row in 0..tensor.rows {
                for col in 0..tensor.cols {
                    bytes.extend_from_slice(&params[tensor.index(row, col)].to_le_bytes());
                }
            }
            tensors.push((name, shape(&tensor), bytes));
        }
    }
    let views = tensors
        .iter()
        .map(|(name, shape, bytes)| {
            TensorView::new(Dtype::F32, shape.clone(), bytes).map(|v| (name.clone(), v))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    let text = serde_json::to_string(header).map_err(std::io::Error::other)?;
    let metadata = HashMap::from([("c2hrl".to_owned(), text)]);
    let bytes = safetensors::tensor::serialize(views, &Some(metadata))
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    write_atomically(path, &bytes)
}

/// Network `n`'s parameter tensors with their names in the file.
fn named_tensors(n: usize, network: &Mlp<f32>) -> Vec<(String, Tensor)> {
    let mut layer = 0;
    let mut named = Vec::new();
    for (i, tensor) in network.tensors().into_iter().enumerate() {
        let suffix = match tensor.kind {
            TensorKind::Weight => {
                // Each layer's tensors start with its weight.
                layer += usize::from(i > 0);
                "weight"
            }
            TensorKind::Bias => "bias",
            TensorKind::NormGain => "norm_gain",
            TensorKind::NormShift => "norm_shift",
        };
        named.push((format!("net{n}.layer{layer}.{suffix}"), tensor));
    }
    named
}

/// A tensor's shape in the file: `[outputs, inputs]` for a weight, `[outputs]` otherwise.
fn shape(tensor: &Tensor) -> Vec<usize> {
    if tensor.kind == TensorKind::Weight { vec![tensor.rows, tensor.cols] } else { vec![tensor.rows] }
}

/// Why a file is not a policy this build can load. Each message names the file.
#[derive(Debug, thiserror::Error)]
pub enum PolicyFileError {
    #[error("{}: cannot read it: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error(
        "{}: not a safetensors file ({source}); c2hrl saves policies as policy*.safetensors in a cell folder",
        path.display()
    )]
    NotSafetensors { path: PathBuf, source: safetensors::SafeTensorError },
    #[error("{}: a safetensors file, but not a c2hrl policy (no `c2hrl` header)", path.display())]
    NoHeader { path: PathBuf },
    #[error("{}: its c2hrl header does not parse: {source}", path.display())]
    Header { path: PathBuf, source: serde_json::Error },
    #[error("{}: format {found} (this c2hrl reads {FORMAT})", path.display())]
    Format { path: PathBuf, found: String },
    #[error("{}: its tensors do not read: {source}", path.display())]
    Tensors { path: PathBuf, source: safetensors::SafeTensorError },
    #[error("{}: network {network}: {source}", path.display())]
    Layers { path: PathBuf, network: usize, source: ShapeError },
    #[error("{}: tensor {name}: {source}", path.display())]
    Tensor { path: PathBuf, name: String, source: safetensors::SafeTensorError },
    #[error("{}: tensor {name} is {found}, the header's layers make it F32 {expected:?}", path.display())]
    TensorShape { path: PathBuf, name: String, found: String, expected: Vec<usize> },
    #[error("{}: its first layer does not read {observation_dim} observations", path.display())]
    ObservationDim { path: PathBuf, observation_dim: usize },
}

/// Reads a policy file: the policy and its header.
///
/// # Errors
/// If the file cannot be read, or is not a c2hrl policy of this format whose tensors match
/// its header's layers.
pub fn load(path: &Path) -> Result<(DeterministicPolicy, PolicyHeader), PolicyFileError> {
    let path_buf = || path.to_owned();
    let bytes = std::fs::read(path).map_err(|source| PolicyFileError::Read { path: path_buf(), source })?;
    let (_, metadata) = SafeTensors::read_metadata(&bytes)
        .map_err(|source| PolicyFileError::NotSafetensors { path: path_buf(), source })?;
    let text = metadata
        .metadata()
        .as_ref()
        .and_then(|m| m.get("c2hrl"))
        .ok_or_else(|| PolicyFileError::NoHeader { path: path_buf() })?;
    let header: PolicyHeader =
        serde_json::from_str(text).map_err(|source| PolicyFileError::Header { path: path_buf(), source })?;
    if header.format != FORMAT {
        return Err(PolicyFileError::Format { path: path_buf(), found: header.format.clone() });
    }
    let tensors = SafeTensors::deserialize(&bytes)
        .map_err(|source| PolicyFileError::Tensors { path: path_buf(), source })?;
    let mut networks = Vec::with_capacity(header.networks.len());
    for (n, specs) in header.networks.iter().enumerate() {
        let mut network = Mlp::<f32>::zeros(specs).map_err(|source| PolicyFileError::Layers {
            path: path_buf(),
            network: n,
            source,
        })?;
        for (name, tensor) in named_tensors(n, &network) {
            let view = tensors.tensor(&name).map_err(|source| PolicyFileError::Tensor {
                path: path_buf(),
                name: name.clone(),
                source,
            })?;
            if view.dtype() != Dtype::F32 || view.shape() != shape(&tensor).as_slice() {
                return Err(PolicyFileError::TensorShape {
                    path: path_buf(),
                    name,
                    found: format!("{:?} {:?}", view.dtype(), view.shape()),
                    expected: shape(&tensor),
                });
            }
            let values = view.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            let params = network.params_mut();
            for (k, value) in values.enumerate() {
                params[tensor.index(k / tensor.cols, k % tensor.cols)] = value;
            }
        }
        networks.push(network);
    }
    if networks.first().map(Mlp::input_dim) != Some(header.observation_dim) {
        return Err(PolicyFileError::ObservationDim {
            path: path_buf(),
            observation_dim: header.observation_dim,
        });
    }
    let policy =
        DeterministicPolicy { agent: header.agent.clone(), networks, map: header.action_map.clone() };
    Ok((policy, header))
}

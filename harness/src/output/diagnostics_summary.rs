//! `c2hrl diagnostics`: a compact look inside complete cells, per agent: its training
//! episodes (how many, the last ten's mean return and length), its last window of updates
//! (losses, mean Q and target, SAC's entropy and α), its last EA generation, and the cell's
//! throughput. What to read first when a run goes wrong: an exploding Q, a Hopper that stands
//! still (returns near 1,000 with 1,000-step episodes), a population that does not improve.

use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::*;

use crate::experiment::{Cell, Experiment};
use crate::output::error::OutputError;
use crate::output::gather::{ResultFileError, read_keyed};
use crate::run::results::keys::CellKeys;
use crate::run::results::parquet::{EA_GENERATIONS_FILE, EPISODES_FILE, UPDATES_FILE};
use crate::run::results::{CellState, cell_dir, cell_state, read_meta};

/// Training episodes averaged for the "last" figures.
pub const LAST_EPISODES: usize = 10;

/// One agent of one cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AgentDiagnostics {
    pub agent: String,
    pub episodes: usize,
    /// Mean return and length of its last [`LAST_EPISODES`] training episodes.
    pub last_return: Option<f64>,
    pub last_length: Option<f64>,
    /// Its last window of updates (learners only).
    pub last_update: Option<UpdateWindow>,
    /// Its last EA generation: (generation, best, mean, worst).
    pub last_generation: Option<(u64, f64, f64, f64)>,
}

/// A learner's last window of updates (window means; `None` where it does not apply).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UpdateWindow {
    pub env_steps: u64,
    pub critic_loss: Option<f64>,
    pub q_mean: Option<f64>,
    pub target_mean: Option<f64>,
    pub actor_loss: Option<f64>,
    pub entropy: Option<f64>,
    pub alpha: Option<f64>,
}

/// One complete cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellDiagnostics {
    pub cell: Cell,
    pub env_steps_per_second: Option<f64>,
    pub updates_per_second: Option<f64>,
    pub agents: Vec<AgentDiagnostics>,
}

impl CellDiagnostics {
    /// A line for the cell (with its throughput), then one per agent.
    #[must_use]
    pub fn render(&self) -> String {
        let number = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{v:.3}"));
        let rate = |v: Option<f64>, what: &str| v.map_or_else(String::new, |v| format!(", {v:.0} {what}/s"));
        let mut text = format!(
            "{}{}{}\n",
            self.cell,
            rate(self.env_steps_per_second, "env steps"),
            rate(self.updates_per_second, "updates")
        );
        for a in &self.agents {
            let _ = write!(
                text,
                "  {:<10} {:>6} episodes, last {LAST_EPISODES}: return {}, length {}",
                a.agent,
                a.episodes,
                number(a.last_return),
                number(a.last_length)
            );
            if let Some(u) = &a.last_update {
                let _ = write!(
                    text,
                    " | at {}: critic loss {}, Q {}, target {}, actor loss {}",
                    u.env_steps,
                    number(u.critic_loss),
                    number(u.q_mean),
                    number(u.target_mean),
                    number(u.actor_loss)
                );
                if u.entropy.is_some() {
                    let _ = write!(text, ", entropy {}, α {}", number(u.entropy), number(u.alpha));
                }
            }
            if let Some((generation, best, mean, worst)) = a.last_generation {
                let _ = write!(
                    text,
                    " | generation {generation}: best {best:.1}, mean {mean:.1}, worst {worst:.1}"
                );
            }
            text.push('\n');
        }
        text
    }
}

/// The diagnostics of `experiment`'s complete cells in `out` (cells not complete are left
/// out: they have none yet).
pub fn summarise(experiment: &Experiment, out: &Path) -> Result<Vec<CellDiagnostics>, OutputError> {
    let mut cells = Vec::new();
    for cell in &experiment.cells {
        let dir = cell_dir(out, &experiment.results_name, cell);
        // Verifying a cell hashes every file it holds: once.
        let state = cell_state(&dir);
        if !state.complete_for(experiment.resolved(cell)) {
            if let CellState::Damaged { file, reason } = state {
                return Err(OutputError::Damaged { cell: cell.to_string(), file, reason });
            }
            continue;
        }
        let keys = CellKeys::of(experiment, cell);
        let read = |name: &str| -> Result<Option<DataFrame>, OutputError> {
            if !dir.join(name).exists() {
                return Ok(None);
            }
            read_keyed(&dir, name, &keys)
                .map(Some)
                .map_err(|source| OutputError::ResultFile { cell: cell.to_string(), source })
        };
        let mut summaries: Vec<(String, Summary)> = Vec::new();
        let files: [(&str, Reader); 3] =
            [(EPISODES_FILE, episodes), (UPDATES_FILE, updates), (EA_GENERATIONS_FILE, generations)];
        for (name, summarise_file) in files {
            if let Some(frame) = read(name)? {
                let source = |source| ResultFileError::Columns { file: name.to_owned(), source };
                summaries.extend(
                    summarise_file(&frame)
                        .map_err(|e| OutputError::ResultFile { cell: cell.to_string(), source: source(e) })?,
                );
            }
        }
        let mut agents: Vec<AgentDiagnostics> = Vec::new();
        for (name, summary) in summaries {
            let index = agents.iter().position(|a| a.agent == name).unwrap_or_else(|| {
                agents.push(AgentDiagnostics { agent: name.clone(), ..AgentDiagnostics::default() });
                agents.len() - 1
            });
            let a = &mut agents[index];
            match summary {
                Summary::Episodes { count, last_return, last_length } => {
                    (a.episodes, a.last_return, a.last_length) = (count, last_return, last_length);
                }
                Summary::Update(window) => a.last_update = Some(window),
                Summary::Generation(g) => a.last_generation = Some(g),
            }
        }
        let meta = read_meta(&dir);
        cells.push(CellDiagnostics {
            cell: cell.clone(),
            env_steps_per_second: meta.as_ref().and_then(|m| m.env_steps_per_second),
            updates_per_second: meta.as_ref().and_then(|m| m.updates_per_second),
            agents,
        });
    }
    Ok(cells)
}

/// What one file says, agent by agent.
type Reader = fn(&DataFrame) -> PolarsResult<Vec<(String, Summary)>>;

/// What one file says about one agent.
enum Summary {
    Episodes { count: usize, last_return: Option<f64>, last_length: Option<f64> },
    Update(UpdateWindow),
    Generation((u64, f64, f64, f64)),
}

/// The rows of `frame` by agent, in order of first appearance.
fn by_agent(frame: &DataFrame) -> PolarsResult<Vec<(String, Vec<usize>)>> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (row, agent) in frame.column("agent")?.str()?.iter().enumerate() {
        let agent = agent.unwrap_or_default();
        match groups.iter_mut().find(|(a, _)| a == agent) {
            Some((_, rows)) => rows.push(row),
            None => groups.push((agent.to_owned(), vec![row])),
        }
    }
    Ok(groups)
}

fn episodes(frame: &DataFrame) -> PolarsResult<Vec<(String, Summary)>> {
    let (returns, lengths) = (frame.column("return")?.f64()?, frame.column("length")?.u64()?);
    let mean =
        |values: Vec<f64>| (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
    Ok(by_agent(frame)?
        .into_iter()
        .map(|(agent, rows)| {
            let last = &rows[rows.len().saturating_sub(LAST_EPISODES)..];
            let summary = Summary::Episodes {
                count: rows.len(),
                last_return: mean(last.iter().filter_map(|&r| returns.get(r)).collect()),
                last_length: mean(last.iter().filter_map(|&r| lengths.get(r)).map(|l| l as f64).collect()),
            };
            (agent, summary)
        })
        .collect())
}

fn updates(frame: &DataFrame) -> PolarsResult<Vec<(String, Summary)>> {
    let column = |name: &str| frame.column(name).and_then(|c| c.f64().cloned());
    let (loss, q, target, actor, entropy, alpha) = (
        column("critic_loss")?,
        column("q_mean")?,
        column("target_mean")?,
        column("actor_loss")?,
        column("entropy")?,
        column("alpha")?,
    );
    let steps = frame.column("env_steps")?.u64()?;
    Ok(by_agent(frame)?
        .into_iter()
        .filter_map(|(agent, rows)| {
            let r = *rows.last()?;
            let window = UpdateWindow {
                env_steps: steps.get(r).unwrap_or_default(),
                critic_loss: loss.get(r),
                q_mean: q.get(r),
                target_mean: target.get(r),
                actor_loss: actor.get(r),
                entropy: entropy.get(r),
                alpha: alpha.get(r),
            };
            Some((agent, Summary::Update(window)))
        })
        .collect())
}

fn generations(frame: &DataFrame) -> PolarsResult<Vec<(String, Summary)>> {
    let generation = frame.column("generation")?.u64()?;
    let column = |name: &str| frame.column(name).and_then(|c| c.f64().cloned());
    let (best, mean, worst) = (column("best")?, column("mean")?, column("worst")?);
    Ok(by_agent(frame)?
        .into_iter()
        .filter_map(|(agent, rows)| {
            let r = *rows.last()?;
            let last = (generation.get(r)?, best.get(r)?, mean.get(r)?, worst.get(r)?);
            Some((agent, Summary::Generation(last)))
        })
        .collect())
}

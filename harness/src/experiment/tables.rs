//! The paper's tables as an experiment's `report.tables` names them, and which of them an
//! experiment has the methods and tasks for (ALGORITHM.md §9: Table 1 is the agents
//! alone, Table 2 the main comparison, Table 3 C2HRL's resource distribution, Table 4 the
//! ablations on Walker2d and Hopper).

use std::str::FromStr;

use algorithms::methods::MethodName;
use algorithms::named::UnknownName;

use crate::world::tasks::TaskId;

/// A table of the paper (ALGORITHM.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TableId {
    Table1,
    Table2,
    Table3,
    Table4,
    /// Not the paper's: TD3's and SAC's presets against published curves cut at the
    /// experiment's budget (100k or 300k steps), with a verdict per preset × task.
    Fidelity,
    /// Not the paper's: its claims C1–C6, each decided by the test the experiment file's
    /// protocol fixed (`experiments/claims.toml`), under both readings of C2HRL's curve.
    Claims,
}

impl TableId {
    pub const ALL: [Self; 6] =
        [Self::Table1, Self::Table2, Self::Table3, Self::Table4, Self::Fidelity, Self::Claims];

    /// Whether an experiment running `methods` on `tasks` has what this table needs (§9).
    pub(super) fn applies_to(self, methods: &[MethodName], tasks: &[TaskId]) -> bool {
        use MethodName::{C2hrl, C2hrlGc, C2hrlHm, Cerl, Ea, Sac, Td3};
        use TaskId::{Hopper, Humanoid, Swimmer, Walker2d};
        match self {
            Self::Table1 => {
                methods.contains(&Ea) && tasks.iter().any(|t| [Swimmer, Humanoid, Walker2d].contains(t))
            }
            Self::Table2 => methods.iter().any(|m| [C2hrl, Cerl, Sac, Td3].contains(m)),
            Self::Table3 => methods.contains(&C2hrl),
            Self::Table4 => {
                methods.iter().any(|m| [C2hrlHm, C2hrlGc].contains(m))
                    && tasks.iter().any(|t| [Walker2d, Hopper].contains(t))
            }
            // Only where asked for: its references exist at two budgets only, and the claims'
            // tests are an experiment's own protocol.
            Self::Fidelity | Self::Claims => false,
        }
    }
}

impl TableId {
    /// "Table 2", as headings say it.
    #[must_use]
    pub fn title(self) -> String {
        match self {
            Self::Fidelity => "Fidelity".to_owned(),
            Self::Claims => "The paper's claims".to_owned(),
            table => format!("Table {}", table as usize + 1),
        }
    }
}

impl std::fmt::Display for TableId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Fidelity => f.write_str("fidelity"),
            Self::Claims => f.write_str("claims"),
            table => write!(f, "table{}", *table as usize + 1),
        }
    }
}

impl FromStr for TableId {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL.into_iter().find(|t| t.to_string() == s.trim().to_ascii_lowercase()).ok_or_else(|| {
            UnknownName {
                kind: "table",
                name: s.to_owned(),
                known: Self::ALL.iter().map(ToString::to_string).collect(),
            }
        })
    }
}

/// `report.normalise_to`: what a normalised score of 1 is in the aggregates over tasks (0 is
/// a uniform random policy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormaliseTo {
    /// The best of CERL, SAC and TD3 in the paper's Table 2, per task (`best-baseline`).
    #[default]
    BestBaseline,
    /// C2HRL's own Table 2 value, per task (`paper-c2hrl`).
    PaperC2hrl,
}

impl NormaliseTo {
    pub const ALL: [Self; 2] = [Self::BestBaseline, Self::PaperC2hrl];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::BestBaseline => "best-baseline",
            Self::PaperC2hrl => "paper-c2hrl",
        }
    }

    /// For captions: "the best of CERL, SAC and TD3".
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::BestBaseline => "the best of CERL, SAC and TD3",
            Self::PaperC2hrl => "C2HRL",
        }
    }
}

impl FromStr for NormaliseTo {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL.into_iter().find(|n| n.name() == s.trim()).ok_or_else(|| UnknownName {
            kind: "report.normalise_to",
            name: s.to_owned(),
            known: vec![
                "best-baseline (the best of CERL, SAC and TD3 in the paper's Table 2, per task)".to_owned(),
                "paper-c2hrl (C2HRL's value there)".to_owned(),
            ],
        })
    }
}

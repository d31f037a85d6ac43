//! What is wrong with one key of an experiment file (or of the command line that selects its
//! cells): the cause under a [`super::ConfigError::Invalid`], which adds the file and the key.

use std::path::Path;

use algorithms::check::ParamError;
use algorithms::named::UnknownName;

use super::ConfigError;
use super::overrides::OverrideError;
use super::resolve::ResolveError;
use super::variants::BadVariantName;
use crate::world::tasks::TaskError;

/// Why a key's value cannot be used. The larger causes are boxed, so that every `Result`
/// of the experiment room stays small.
#[derive(Debug, thiserror::Error)]
pub enum Problem {
    #[error(transparent)]
    Resolve(Box<ResolveError>),
    #[error(transparent)]
    Override(Box<OverrideError>),
    /// A method, preset, table or report value that is none of the known names.
    #[error(transparent)]
    Name(Box<UnknownName>),
    #[error(transparent)]
    VariantName(#[from] BadVariantName),
    #[error(transparent)]
    Task(Box<TaskError>),
    #[error(transparent)]
    Threads(#[from] super::ThreadCountError),
    /// A number outside its range (the key is the [`ConfigError::Invalid`]'s).
    #[error("{}", .0.problem)]
    OutOfRange(Box<ParamError>),
    /// One of the file's own rules (a seed listed twice, a profile that does not exist, ...),
    /// in words.
    #[error("{0}")]
    Rule(String),
}

/// `From` for the boxed causes.
macro_rules! boxed_from {
    ($($variant:ident($cause:ty)),* $(,)?) => {$(
        impl From<$cause> for Problem {
            fn from(cause: $cause) -> Self {
                Self::$variant(Box::new(cause))
            }
        }
    )*};
}

boxed_from!(Resolve(ResolveError), Override(OverrideError), Name(UnknownName), Task(TaskError));

impl From<String> for Problem {
    fn from(rule: String) -> Self {
        Self::Rule(rule)
    }
}

impl From<&str> for Problem {
    fn from(rule: &str) -> Self {
        Self::Rule(rule.to_owned())
    }
}

/// Builds the errors of one file: each names the file, the key and the problem.
#[derive(Debug, Clone, Copy)]
pub struct Invalid<'a> {
    pub path: &'a Path,
}

impl Invalid<'_> {
    #[must_use]
    pub fn at(&self, key: &str, problem: impl Into<Problem>) -> ConfigError {
        ConfigError::Invalid { path: self.path.to_owned(), key: key.to_owned(), problem: problem.into() }
    }

    /// A number out of range, at its own key.
    #[must_use]
    pub fn out_of_range(&self, error: ParamError) -> ConfigError {
        let key = error.key.clone();
        self.at(&key, Problem::OutOfRange(Box::new(error)))
    }
}

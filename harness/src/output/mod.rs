//! What comes out of runs: cell folders gathered into polars frames ([`gather`]), the
//! progress of an experiment ([`status`]), tidy frames for analysis elsewhere ([`export`]), a look inside cells ([`diagnostics_summary`]), the paper's tables and figures ([`report`]), the
//! regression golden file ([`regression`]), and the summary of learning curves ([`curves_summary`]).
//! Imports every other room; nothing imports it.

pub mod curves_summary;
pub mod diagnostics_summary;
pub mod error;
pub mod export;
pub mod gather;
pub mod regression;
pub mod report;
pub mod status;

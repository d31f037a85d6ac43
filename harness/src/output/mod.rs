//! What comes out of runs: cell folders gathered into polars frames ([`gather`]), the
//! progress of an experiment ([`status`]), the paper's tables and figures ([`report`]), the
//! regression golden file ([`regression`]), and learning curves as CSV ([`curve_file`]).
//! Imports every other room; nothing imports it.

pub mod curve_file;
pub mod gather;
pub mod regression;
pub mod report;
pub mod status;

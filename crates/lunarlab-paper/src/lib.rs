//! The paper, as experiments and as a report. [`plan`] says what the
//! reproduction trains (which preset makes which row or curve, on how many
//! seeds); [`reproduce::train`] trains and evaluates it through
//! `lunarlab-train` into a [`Reproduction`]; and [`write()`] turns that into a
//! [`lunarlab_report::Report`] (every table of the paper with its published
//! numbers, [`published`], beside ours, the figures, and each of the paper's
//! claims checked) written as `index.html` and `README.md`, with the raw
//! data as CSV. [`reproduce::reproduce`] does it all, figures included, for
//! `lunarlab reproduce` (which parses flags, shows progress and calls it)
//! and for Python's `lunarlab.reproduce`; neither holds the paper's logic.
//!
//! What the report is made of is in `model`, which experiments make which
//! table in `groups`; the report's sections are built in `report` (its
//! tables in `tables`, the claims checked in `claims`, lunarlab's protocol
//! in `ours`, all of the blocks in `blocks`), its figures drawn in
//! `figures`, its raw data laid out in `data`, the evaluations beyond each
//! run's own made in `evaluations`, and everything written in `write` (each
//! file by `files`).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod blocks;
mod claims;
mod data;
mod error;
mod evaluations;
mod figures;
mod files;
mod groups;
mod model;
mod ours;
pub mod plan;
pub mod published;
mod report;
pub mod reproduce;
pub mod schedule;
pub mod sweep;
mod tables;
mod write;

pub use error::PaperError;
pub use figures::{
    curve_figures, draw_charts, draw_figures, flights, CurveFigure, Flight, Q_SURFACE_CSV,
    Q_SURFACE_PNG, STRIP_COLUMNS, STRIP_EVERY,
};
pub use model::{Behaviour, Outcome, Reproduction, EPSILONS};
pub use plan::{
    config_of, experiment_by_id, named_plan, Experiment, LunarlabPlan, Plan, Stage, EXPERIMENTS,
};
pub use report::build;
pub use write::write;

//! The paper, as a plan of experiments and as a report made of their
//! data. [`plan`] says what the reproduction trains (which preset makes
//! which row or curve, on how many seeds); `lunarlab-reproduce` runs it
//! into a [`Reproduction`], the data this crate's report is made of; and
//! [`write()`] turns that into a [`lunarlab_report::Report`] (every table
//! of the paper with its published numbers, [`published`], beside ours,
//! the figures, and each of the paper's claims checked) written as
//! `index.html` and `README.md`, with the raw data as CSV and the
//! reproduction itself as [`DATA_FILE`], from which [`render_again`]
//! renders the report without training. Nothing here trains or loads an
//! agent.
//!
//! What the report is made of is in `model` (serialised as `serialised`
//! says, stored in `stored`), which experiments make which table in
//! `groups`; the report's sections are built in `report` (its tables in
//! `tables`, the claims checked in `claims`, lunarlab's protocol in `ours`,
//! all of the blocks in `blocks`), its charts drawn in `figures`, its raw
//! data laid out in `data`, and everything written in `write` (each file by
//! `files`).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod blocks;
mod claims;
mod data;
mod error;
mod figures;
mod files;
mod groups;
mod model;
mod ours;
pub mod plan;
pub mod published;
mod report;
mod serialised;
mod stored;
pub mod sweep;
mod tables;
mod write;

pub use error::PaperError;
pub use figures::{
    curve_figures, draw_charts, flights, CurveFigure, Flight, Q_SURFACE_CSV, Q_SURFACE_PNG,
    STRIP_COLUMNS, STRIP_EVERY,
};
pub use files::{create_dirs, write_file};
pub use groups::{behaviour_of, EPSILON_OF, Q_SURFACE_OF};
pub use model::{Behaviour, Outcome, Reproduction, EPSILONS};
pub use plan::{
    config_of, experiment_by_id, named_plan, Experiment, LunarlabPlan, Plan, Stage, EXPERIMENTS,
};
pub use report::build;
pub use stored::{read_data, DATA_FILE};
pub use write::{built_by, render_again, write};

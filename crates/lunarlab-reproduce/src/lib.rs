//! The reproduction run: what turns `lunarlab-paper`'s plan into the data
//! its report is made of. [`reproduce::train`] trains and evaluates every
//! planned experiment on every seed through `lunarlab-train` (the same run
//! folders, checkpoints and loop as `lunarlab train`) into a
//! [`lunarlab_paper::Reproduction`], and [`reproduce::reproduce`] does it
//! all for `lunarlab reproduce` and Python's `lunarlab.reproduce`: trains,
//! flies the gallery's agents for their strips and GIFs ([`draw_figures`])
//! and hands the reproduction to [`lunarlab_paper::write()`], which writes
//! the report and the data file it can be rendered again from.
//!
//! How the seeds share the machine is in [`schedule`], the evaluations
//! beyond each run's own in `evaluations`, the gallery in `gallery`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod error;
mod evaluations;
mod gallery;
pub mod reproduce;
pub mod schedule;

pub use error::ReproduceError;
pub use gallery::draw_figures;
pub use reproduce::{reproduce, Hooks, Planned, Reproduced, Request, Setup, StageTime};

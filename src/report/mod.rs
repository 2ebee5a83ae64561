//! Output files: CSV tables, JSON summaries and SVG plots (the plots with the `plot`
//! feature, which `cli` enables).

#[cfg(feature = "plot")]
pub mod arm;
pub mod compare;
pub mod csv;
pub mod guess;
mod json;
pub mod overlay;
pub mod plot;
#[cfg(feature = "png")]
pub mod png;
pub mod solve;
pub mod sweep;
pub mod verify;

pub use csv::Table;
pub use json::{bvp_status_name, write_json, BvpSummary};
pub(crate) use json::bvp_status_message;
pub use plot::{Curve, CurveRole, Figure, Panel, PlotError};
#[cfg(feature = "plot")]
pub use plot::{write_figure, write_panels};

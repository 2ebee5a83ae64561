//! Output files: CSV tables, JSON summaries and SVG plots.

pub mod arm;
pub mod compare;
pub mod csv;
mod json;
pub mod overlay;
pub mod plot;
pub mod solve;
pub mod verify;

pub use csv::Table;
pub use json::{bvp_status_name, write_json, BvpSummary};
pub use plot::{write_figure, write_panels, Curve, CurveRole, Figure, Panel, PlotError};

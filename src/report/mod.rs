//! Output files: CSV tables and JSON summaries (SVG plots come later).

pub mod csv;
pub mod json;

pub use csv::Table;
pub use json::{bvp_status_name, write_json, BvpSummary};

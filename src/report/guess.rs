//! Reading a guess table (`pontryagin solve --guess FILE`, `[guess] file = ...`) and the
//! summary of how a run used its guess (summary.json `warm_start`).

use std::path::Path;

use serde::Serialize;

use crate::indirect::{GuessError, GuessStage, OcpGuess, WarmPath, WarmStartReport};

use super::bvp_status_name;

/// Reads a CSV guess (a `solution.csv` of `solve`, the `direct.csv` of `verify`, or any
/// table with `t` and the states by name); parameters and boundary multipliers come from a
/// `summary.json` beside it (as `solve` writes it), where there is one.
///
/// # Errors
/// [`GuessError`], with the file and line.
pub fn read_guess_csv(path: &Path) -> Result<OcpGuess, GuessError> {
    let csv = super::csv::read_csv_file(path).map_err(|e| GuessError::Read(e.to_string()))?;
    let mut guess = OcpGuess::from_rows(&csv.columns, &csv.rows, &path.display().to_string())?;
    let summary = path.parent().map(|d| d.join("summary.json"));
    if let Some(text) = summary.and_then(|p| std::fs::read_to_string(p).ok()) {
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
            let pairs = |key: &str| -> Vec<(String, f64)> {
                v.get(key)
                    .and_then(serde_json::Value::as_object)
                    .map(|m| m.iter().filter_map(|(k, x)| Some((k.clone(), x.as_f64()?))).collect())
                    .unwrap_or_default()
            };
            guess.parameters = pairs("parameters");
            guess.boundary_multipliers = pairs("boundary_multipliers");
        }
    }
    Ok(guess)
}

/// summary.json `warm_start`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WarmStartSummary {
    /// Where the guess came from.
    pub source: String,
    /// Whether it had costates for every state.
    pub with_costates: bool,
    /// `solved_at_target`, `fell_back`, `first_iterate` or `not_used`.
    pub path: &'static str,
    /// Newton iterations of the solve at `c = 1` from the guess (`solved_at_target`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub newton_iterations: Option<usize>,
    /// How the solve from the guess ended (`fell_back`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<&'static str>,
    /// The certificate's failure of that solve (`fell_back`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refuted: Option<String>,
    /// One sentence.
    pub message: String,
    /// The stage that computed the guess (the direct start), if the solver ran one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stage: Option<GuessStage>,
}

impl WarmStartSummary {
    /// The summary of `r`.
    #[must_use]
    pub fn new(r: &WarmStartReport) -> Self {
        let mut s = WarmStartSummary {
            source: r.source.clone(),
            with_costates: r.with_costates,
            path: "",
            newton_iterations: None,
            status: None,
            refuted: None,
            message: String::new(),
            stage: r.stage.clone(),
        };
        match &r.path {
            WarmPath::SolvedAtTarget { newton_iterations, nodes } => {
                s.path = "solved_at_target";
                s.newton_iterations = Some(*newton_iterations);
                s.message = format!(
                    "solved the real problem (c = 1) from the guess in {newton_iterations} Newton iterations, {nodes} nodes; no continuation"
                );
            }
            WarmPath::FellBack { status, refuted } => {
                s.path = "fell_back";
                s.status = Some(bvp_status_name(status));
                s.refuted.clone_from(refuted);
                let why = refuted.as_ref().map_or_else(|| bvp_status_name(status).to_owned(), |f| format!("certificate fails: {f}"));
                s.message = format!("the real problem from the guess did not solve ({why}); ran the continuation from its own start");
            }
            WarmPath::FirstIterate => {
                s.path = "first_iterate";
                s.message = "the solver's regularized continuation ran from the guess: the real problem at eps = 1e-3 (or 1e-2) first, then the decades below; where that failed, its own starts (designed_continuation.first_solve)".into();
            }
            WarmPath::NotUsed => {
                s.path = "not_used";
                s.message = "not used: the solver rewrites this problem (see `rewrites`) and runs its continuation from its own start".into();
            }
        }
        s
    }
}

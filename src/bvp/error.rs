//! Setup errors: a problem/guess/settings combination that can never run.

/// Why [`crate::bvp::solve`] refused to start. (A run that started and failed reports a
/// [`crate::bvp::BvpStatus`] instead, with its last iterate.)
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BvpSetupError {
    /// A setting is out of range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The problem has `n_states() == 0`.
    #[error("the problem has no state components (n_states() == 0)")]
    NoStates,
    /// A slice has the wrong length.
    #[error("wrong size of {what}: expected {expected}, got {got}")]
    WrongSize {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// The guess mesh is not increasing (only an interface time may appear twice).
    #[error("guess mesh not increasing at node {index}: t[{prev}] = {t_prev}, t[{index}] = {t}", prev = index - 1)]
    MeshNotIncreasing { index: usize, t_prev: f64, t: f64 },
    /// A mesh time is NaN or infinite.
    #[error("guess mesh time at node {index} is not finite ({t})")]
    NonFiniteMesh { index: usize, t: f64 },
    /// A region (between interfaces, or the whole interval) has fewer than 2 nodes.
    #[error("region {region} of the guess mesh has {nodes} node(s); at least 2 are needed")]
    RegionTooShort { region: usize, nodes: usize },
    /// An interface time is not strictly inside `(a, b)`, or interfaces are not increasing.
    #[error("interface {index} at t = {t} is not strictly inside ({a}, {b}) or not increasing")]
    InterfaceOutside { index: usize, t: f64, a: f64, b: f64 },
    /// The guess mesh does not contain interface `index` exactly twice (left and right
    /// limit), or contains another time twice.
    #[error("guess mesh must contain interface {index} (t = {t}) exactly twice")]
    InterfaceNotInMesh { index: usize, t: f64 },
    /// A guess value is NaN or infinite.
    #[error("guess value y[{component}] at node {node} (t = {t}) is not finite ({value})")]
    NonFiniteGuess {
        node: usize,
        t: f64,
        component: usize,
        value: f64,
    },
    /// A parameter guess is NaN or infinite.
    #[error("guess parameter p[{component}] is not finite ({value})")]
    NonFiniteParam { component: usize, value: f64 },
    /// The guess mesh already has more nodes than `max_nodes`.
    #[error("guess mesh has {nodes} nodes, more than max_nodes = {max_nodes}")]
    TooManyNodes { nodes: usize, max_nodes: usize },
}

//! Setup errors: a problem/guess/settings combination that can never run.

/// Why [`crate::bvp::solve`] refused to start. (A run that started and failed reports a
/// [`crate::bvp::BvpStatus`] instead, with its last iterate.)
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BvpSetupError {
    /// A setting is out of range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// The `BvpSettings` field, e.g. `"tol"`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, e.g. `"must be in (0, 1)"`.
        reason: &'static str,
    },
    /// The problem has `n_states() == 0`.
    #[error("the problem has no state components (n_states() == 0)")]
    NoStates,
    /// A slice has the wrong length.
    #[error("wrong size of {what}: expected {expected}, got {got}")]
    WrongSize {
        /// Which slice and the length rule, e.g. `"guess.p (n_params)"`.
        what: &'static str,
        /// The length the problem's dimensions require.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The guess mesh is not increasing (only an interface time may appear twice).
    #[error("guess mesh not increasing at node {index}: t[{prev}] = {t_prev}, t[{index}] = {t}", prev = index - 1)]
    MeshNotIncreasing {
        /// The node whose time is not above its predecessor's.
        index: usize,
        /// Time of node `index - 1`.
        t_prev: f64,
        /// Time of node `index`.
        t: f64,
    },
    /// A mesh time is NaN or infinite.
    #[error("guess mesh time at node {index} is not finite ({t})")]
    NonFiniteMesh {
        /// The node.
        index: usize,
        /// Its time as given.
        t: f64,
    },
    /// A region (between interfaces, or the whole interval) has fewer than 2 nodes.
    #[error("region {region} of the guess mesh has {nodes} node(s); at least 2 are needed")]
    RegionTooShort {
        /// Region number, 0 for the first region `[a, tau_1]`.
        region: usize,
        /// Its number of nodes in the guess mesh.
        nodes: usize,
    },
    /// An interface time is not strictly inside `(a, b)`, or interfaces are not increasing.
    #[error("interface {index} at t = {t} is not strictly inside ({a}, {b}) or not increasing")]
    InterfaceOutside {
        /// Position in `BvpProblem::interfaces()`.
        index: usize,
        /// The interface time.
        t: f64,
        /// Start of the interval (first mesh node).
        a: f64,
        /// End of the interval (last mesh node).
        b: f64,
    },
    /// The guess mesh does not contain interface `index` exactly twice (left and right
    /// limit), or contains another time twice.
    #[error("guess mesh must contain interface {index} (t = {t}) exactly twice")]
    InterfaceNotInMesh {
        /// Position in `BvpProblem::interfaces()`.
        index: usize,
        /// The interface time.
        t: f64,
    },
    /// A guess value is NaN or infinite.
    #[error("guess value y[{component}] at node {node} (t = {t}) is not finite ({value})")]
    NonFiniteGuess {
        /// The mesh node.
        node: usize,
        /// Its time.
        t: f64,
        /// The state component `i` of `y[node * n + i]`.
        component: usize,
        /// The value found.
        value: f64,
    },
    /// A parameter guess is NaN or infinite.
    #[error("guess parameter p[{component}] is not finite ({value})")]
    NonFiniteParam {
        /// Index `k` into `p`.
        component: usize,
        /// The value found.
        value: f64,
    },
    /// The guess mesh already has more nodes than `max_nodes`.
    #[error("guess mesh has {nodes} nodes, more than max_nodes = {max_nodes}")]
    TooManyNodes {
        /// Nodes of the guess mesh.
        nodes: usize,
        /// The limit `BvpSettings::max_nodes`.
        max_nodes: usize,
    },
}

//! Errors of the policy crate.

/// What can go wrong loading, running or training a policy.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// A weights or config file is missing or unreadable.
    #[error(
        "cannot read {path}: {source}; train a policy with `cargo run --release --example train_policy` or point to assets/policy/"
    )]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The config file is not valid JSON for [`crate::PolicyConfig`].
    #[error("{path} is not a valid policy config: {message}")]
    Config { path: String, message: String },
    /// The weights file is corrupt or not safetensors.
    #[error("{path} is not a readable safetensors file: {message}")]
    Weights { path: String, message: String },
    /// A tensor in the weights file is missing or has the wrong shape.
    #[error("tensor '{name}' in {path}: expected shape {expected:?}, found {found}")]
    Shape {
        path: String,
        name: String,
        expected: Vec<usize>,
        found: String,
    },
    /// An input value is NaN or infinite.
    #[error(
        "policy input '{field}' is not finite; the state is corrupt or the simulation diverged"
    )]
    NonFiniteInput { field: &'static str },
    /// The network produced a NaN or infinite setpoint.
    #[error(
        "the policy produced a non-finite setpoint for motor {index}; the weights may be corrupt"
    )]
    NonFiniteOutput { index: usize },
    /// A batch call got inputs of different lengths.
    #[error("batch of {got} inputs for a policy batch of {expected}")]
    BatchSize { expected: usize, got: usize },
    /// A training configuration value is invalid.
    #[error("invalid training configuration: {0}")]
    InvalidTrainConfig(String),
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] ilc_sim::SimError),
    /// candle failed (shapes inside the network, allocation).
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

//! Errors of the evaluation crate.

/// What can go wrong running the protocol.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// An impossible argument (frequency, count, shard).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The stack failed during an episode.
    #[error(transparent)]
    Control(#[from] ilc_behavior::controller::ControlError),
    /// Embedding an instruction failed.
    #[error(transparent)]
    Language(#[from] ilc_language::LanguageError),
    /// Loading the policy failed.
    #[error(transparent)]
    Policy(#[from] ilc_policy::PolicyError),
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] ilc_sim::SimError),
    /// Reading or writing results failed.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

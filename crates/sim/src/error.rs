//! Errors of the simulator crate.

/// What can go wrong when building or stepping a Cassie simulation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// MuJoCo rejected the MJCF; `message` is MuJoCo's own.
    #[error("MuJoCo could not load the Cassie model: {message}")]
    ModelLoad { message: String },
    /// The model file could not be read.
    #[error("cannot read the model file {path}: {source}")]
    ModelFile {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A name the simulator needs is missing from the model.
    #[error(
        "the model has no {kind} named '{name}': use assets/cassie/cassie.xml or a model with the same names"
    )]
    MissingName { kind: &'static str, name: String },
    /// A PD setpoint was NaN or infinite.
    #[error(
        "PD setpoint {index} ({joint}) is {value}: the controller produced a non-finite target"
    )]
    NonFiniteTarget {
        index: usize,
        joint: &'static str,
        value: f64,
    },
    /// The physics diverged (NaN state or a MuJoCo instability warning).
    #[error(
        "the simulation became unstable at t = {time:.4} s: {reason}; reset the episode (a smaller physics timestep or lower gains may help)"
    )]
    Unstable { time: f64, reason: String },
    /// A configuration value is out of its valid range.
    #[error("invalid simulator configuration: {0}")]
    InvalidConfig(String),
    /// The episode has ended in a fall; reset before stepping again.
    #[error("the robot has fallen ({reason}); call reset before stepping again")]
    Fallen { reason: crate::FallReason },
}

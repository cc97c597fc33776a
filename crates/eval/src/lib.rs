//! The interruption evaluation protocol of the paper: episodes with a random first instruction,
//! 2 s uninterrupted, then `n` interruptions at frequency `f` (one every `1/f` s), each a new
//! instruction from the random or the adversarial distribution; an episode fails when the robot
//! falls and succeeds 3 s after the last interruption. A [`Gate`] may defer or drop
//! interruptions (the detector issue plugs a learned one in). Episodes are reproducible: episode
//! `k` of a cell draws everything from `(seed, distribution, f, n, k)`, and its result does not
//! depend on the thread count, the shard, or the episodes stepped beside it in lockstep
//! ([`grid::run_episodes`]), only on the number of lockstep lanes.

pub mod adversarial;
mod error;
pub mod grid;
pub mod protocol;

pub use error::EvalError;
pub use protocol::{
    Distribution, DropEveryInterruption, Gate, GateDecision, Interrupter, Resolution,
};

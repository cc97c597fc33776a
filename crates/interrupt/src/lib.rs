//! The learned detector of unstable interruptions (the paper's third contribution) and the
//! mitigation gate built on it.
//!
//! - [`dataset`]: examples `(state, instruction, unstable?)` from recorded protocol episodes, as
//!   in the paper, balanced and split by episode.
//! - [`classifier`]: the MLP classifier in candle (language MLP [512, 512], state MLP
//!   [512, 512], joint MLP [512, 32, 1]).
//! - [`roc`]: AUROC, ROC curves and the threshold for a target true-positive rate.
//! - [`gate`]: a [`ilc_eval::Gate`] that defers an instruction while the detector predicts a fall.

pub mod classifier;
pub mod dataset;
pub mod gate;
pub mod roc;

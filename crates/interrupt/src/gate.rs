//! The mitigation strategy of the paper as a protocol [`Gate`]: on a new instruction, classify
//! (current state, its embedding); stable -> switch now; unstable -> keep executing the previous
//! command and re-classify at every tick with the current state. (An instruction that arrives
//! while one is pending replaces it; the protocol counts the replaced one as ignored.)

use ilc_behavior::demonstrations::{ROBOT_STATE_DIM, push_robot_state};
use ilc_eval::{Gate, GateDecision};
use ilc_sim::CassieState;

use crate::classifier::Detector;

/// The detector-gated switch.
pub struct DetectorGate {
    detector: Detector,
    threshold: f32,
    scratch: Vec<f32>,
}

impl DetectorGate {
    /// A gate deferring while `P(unstable) >= threshold`.
    pub fn new(detector: Detector, threshold: f32) -> Self {
        Self {
            detector,
            threshold,
            scratch: Vec::with_capacity(ROBOT_STATE_DIM),
        }
    }
}

impl Gate for DetectorGate {
    fn decide(
        &mut self,
        state: &CassieState,
        phase: f64,
        embedding: &[f32],
        _waited_ticks: u32,
    ) -> GateDecision {
        self.scratch.clear();
        push_robot_state(&mut self.scratch, state, phase);
        match self.detector.probability(embedding, &self.scratch) {
            Ok(p) if p < self.threshold => GateDecision::Switch,
            Ok(_) => GateDecision::Wait,
            // A detector that cannot judge must not block commands forever.
            Err(_) => GateDecision::Switch,
        }
    }
}

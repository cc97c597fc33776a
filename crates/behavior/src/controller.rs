//! The language-controlled locomotion stack at 50 Hz: the current instruction's embedding and
//! the state history since it (the behavior transformer, incrementally) give the velocity
//! command; the GRU policy turns it into PD setpoints for the simulator.
//!
//! A new instruction resets the history (a new transformer session). When the stop flag is
//! predicted, the command is zero (stepping in place). With no instruction yet the command is
//! zero too.

use ilc_policy::{GruPolicy, LocomotionPolicy, PolicyError, VelocityCommand};
use ilc_sim::{CassieSim, RobotSim, SimError};

use crate::demonstrations::push_behavior_state;
use crate::grammar::{Segment, Until};
use crate::training::{BehaviorError, TrainedBehavior};
use crate::transformer::{BehaviorSession, Prediction};

/// Errors of one controlled tick.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The policy failed.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The behavior transformer failed.
    #[error(transparent)]
    Behavior(#[from] BehaviorError),
    /// The simulator failed for another reason than a fall or instability.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// What one tick did.
#[derive(Debug, Clone, Copy)]
pub struct TickReport {
    /// The transformer's prediction (`None` with no instruction).
    pub prediction: Option<Prediction>,
    /// The velocity command sent to the policy.
    pub command: VelocityCommand,
    /// The robot has fallen, or the physics diverged (which ends an episode the same way).
    pub fell: bool,
}

/// The stack for one robot.
pub struct LanguageController<'a> {
    behavior: &'a TrainedBehavior,
    policy: GruPolicy,
    session: Option<BehaviorSession<'a>>,
    footsteps_since_instruction: u32,
    scratch: Vec<f32>,
}

impl<'a> LanguageController<'a> {
    /// A controller with no instruction yet.
    pub fn new(behavior: &'a TrainedBehavior, policy: GruPolicy) -> Self {
        Self {
            behavior,
            policy,
            session: None,
            footsteps_since_instruction: 0,
            scratch: Vec::with_capacity(64),
        }
    }

    /// The locomotion policy.
    pub fn policy(&self) -> &GruPolicy {
        &self.policy
    }

    /// Starts a new episode: no instruction, fresh policy memory.
    pub fn reset(&mut self) {
        self.session = None;
        self.policy.reset();
    }

    /// Switches to a new instruction given its embedding; the history restarts.
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size.
    pub fn set_instruction(&mut self, embedding: &[f32]) -> Result<(), ControlError> {
        let embedding = self.behavior.config.normalize_embedding(embedding);
        self.session = Some(
            self.behavior
                .model
                .session(&embedding)
                .map_err(BehaviorError::from)?,
        );
        self.footsteps_since_instruction = 0;
        Ok(())
    }

    /// Ticks since the current instruction.
    pub fn ticks_since_instruction(&self) -> usize {
        self.session.as_ref().map_or(0, |s| s.ticks())
    }

    /// The command the transformer would give for the current state, without a tick: used by
    /// callers that must decide before stepping. Returns the prediction and command.
    fn predict(
        &mut self,
        sim: &CassieSim,
    ) -> Result<(Option<Prediction>, VelocityCommand), ControlError> {
        let Some(session) = self.session.as_mut() else {
            return Ok((None, VelocityCommand::STOP));
        };
        self.scratch.clear();
        let phase = self.policy.config().phase_at(sim.state().time);
        push_behavior_state(
            &mut self.scratch,
            sim.measured_state(),
            phase,
            self.footsteps_since_instruction,
            session.ticks() as u32,
        );
        self.behavior.config.normalize(&mut self.scratch);
        let prediction = session.step(&self.scratch).map_err(BehaviorError::from)?;
        let command = if prediction.stop {
            VelocityCommand::STOP
        } else {
            let [x, y, turn] = Segment {
                classes: prediction.classes,
                until: Until::Forever,
            }
            .velocities();
            VelocityCommand::new(x, y, turn)
        };
        Ok((Some(prediction), command))
    }

    /// One 50 Hz tick with `command` given directly (bypassing the transformer), e.g. the
    /// random warm-up commands before an instruction.
    ///
    /// # Errors
    /// Policy or simulator errors (falls are reported in [`TickReport::fell`]).
    pub fn tick_with_command(
        &mut self,
        sim: &mut CassieSim,
        command: VelocityCommand,
    ) -> Result<TickReport, ControlError> {
        let phase = self.policy.config().phase_at(sim.state().time);
        let setpoints = self.policy.act(sim.measured_state(), phase, &command)?;
        let fell = match sim.step(&setpoints) {
            Ok(state) => state.fallen(),
            Err(SimError::Unstable { .. }) => true,
            Err(e) => return Err(e.into()),
        };
        self.footsteps_since_instruction +=
            sim.state().touchdown.iter().filter(|&&t| t).count() as u32;
        Ok(TickReport {
            prediction: None,
            command,
            fell,
        })
    }

    /// One 50 Hz tick: transformer step on the measured state, policy, simulator.
    ///
    /// # Errors
    /// Policy, transformer or simulator errors (falls and instabilities are reported in
    /// [`TickReport::fell`] instead).
    pub fn tick(&mut self, sim: &mut CassieSim) -> Result<TickReport, ControlError> {
        let (prediction, command) = self.predict(sim)?;
        let report = self.tick_with_command(sim, command)?;
        Ok(TickReport {
            prediction,
            ..report
        })
    }
}

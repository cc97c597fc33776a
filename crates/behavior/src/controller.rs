//! The language-controlled locomotion stack at 50 Hz: the current instruction's embedding and
//! the state history since it (the behavior transformer, incrementally) give the velocity
//! command; the GRU policy turns it into PD setpoints for the simulator.
//!
//! A new instruction resets the history (a new transformer session). When the stop flag is
//! predicted, the command is zero (stepping in place). With no instruction yet the command is
//! zero too.
//!
//! [`LanguageController`] runs one robot (lowest latency: the live demo, the tick bench);
//! [`LanguageLanes`] runs many robots in lockstep, one simulator each, with every network call
//! batched over them (highest throughput: the evaluations).

use ilc_policy::{GruPolicy, LocomotionPolicy, PolicyError, VelocityCommand};
use ilc_sim::constants::NUM_MOTORS;
use ilc_sim::{CassieSim, RobotSim, SimError};

use crate::demonstrations::{SegmentClock, push_behavior_state};
use crate::grammar::{Segment, Until};
use crate::training::{BehaviorError, TrainedBehavior};
use crate::transformer::{BehaviorLanes, BehaviorSession, Prediction};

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
    /// A gentle transition whose bounds are not all positive, or whose speeding-up bounds are
    /// not finite.
    #[error(
        "a gentle transition's bounds {bounds:?} must be positive, and finite when speeding up (m/s², m/s², rad/s²; slowing down may be infinite: at once)"
    )]
    InvalidTransition {
        /// The bounds given.
        bounds: GentleBounds,
    },
}

/// What one tick did.
#[derive(Debug, Clone, Copy)]
pub struct TickReport {
    /// The transformer's prediction (`None` with no instruction).
    pub prediction: Option<Prediction>,
    /// The velocity command sent to the policy.
    pub command: VelocityCommand,
    /// A gentle transition ([`Transition::Gentle`]) set the command sent: it lagged the
    /// transformer's, up to the tick it caught up.
    pub gentle: bool,
    /// The robot has fallen, or the physics diverged (which ends an episode the same way).
    pub fell: bool,
}

/// The velocity command of class indices `(x, y, turn)` and a stop flag (a prediction's or
/// the oracle's target): zero when the stop flag is set.
pub(crate) fn command_of(classes: [u8; 3], stop: bool) -> VelocityCommand {
    if stop {
        return VelocityCommand::STOP;
    }
    let [x, y, turn] = Segment {
        classes,
        until: Until::Forever,
    }
    .velocities();
    VelocityCommand::new(x, y, turn)
}

/// How the command sent to the policy takes up a new instruction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Transition {
    /// At once: the policy gets the transformer's command from the first tick.
    #[default]
    Immediate,
    /// Gently: the command sent moves from the one sent before the switch towards the
    /// transformer's within these bounds, one tick at a time, and follows it at once again
    /// after catching up. A mitigation beyond the paper's for a switch judged risky: the
    /// instruction takes effect now, its command is approached slowly.
    Gentle(GentleBounds),
}

/// How fast a gentle transition's command may change, per component (x, y in m/s², turn in
/// rad/s²): one bound while a component's magnitude shrinks towards zero (slowing down), one
/// while it grows (speeding up, from zero on when it changes sign).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GentleBounds {
    /// Bounds while speeding up; positive and finite.
    pub speeding_up: [f64; 3],
    /// Bounds while slowing down; positive, `f64::INFINITY` for at once.
    pub slowing_down: [f64; 3],
}

impl GentleBounds {
    /// The same bound `acceleration` on every component, speeding up and slowing down.
    pub const fn symmetric(acceleration: f64) -> Self {
        Self {
            speeding_up: [acceleration; 3],
            slowing_down: [acceleration; 3],
        }
    }

    /// Whether a controller can take them up.
    ///
    /// # Errors
    /// [`ControlError::InvalidTransition`] naming the bounds.
    pub fn check(&self) -> Result<(), ControlError> {
        let speeding_up = self.speeding_up.iter().all(|a| a.is_finite() && *a > 0.0);
        let slowing_down = self.slowing_down.iter().all(|a| *a > 0.0);
        if speeding_up && slowing_down {
            Ok(())
        } else {
            Err(ControlError::InvalidTransition { bounds: *self })
        }
    }

    /// Moves `sent` one tick of `dt` seconds towards `target`. A component slowing down
    /// moves towards the target, or towards zero when the target has the other sign, at most
    /// at its slowing-down bound; the rest of the tick after reaching zero, and a component
    /// speeding up, at most at its speeding-up bound. Equal bounds give a plain rate limit.
    fn advance(&self, sent: &mut VelocityCommand, target: &VelocityCommand, dt: f64) {
        let values = [
            &mut sent.x_velocity,
            &mut sent.y_velocity,
            &mut sent.turn_rate,
        ];
        let targets = [target.x_velocity, target.y_velocity, target.turn_rate];
        for (((value, target), speeding_up), slowing_down) in values
            .into_iter()
            .zip(targets)
            .zip(self.speeding_up)
            .zip(self.slowing_down)
        {
            *value = approach(*value, target, speeding_up * dt, slowing_down * dt);
        }
    }
}

/// `value` moved towards `target` by at most `slowing_step` while its magnitude shrinks and
/// `speeding_step` while it grows (both positive; a sign change slows to zero first, and spends
/// the rest of the tick speeding up). With equal steps this is the plain rate limit
/// `value + (target - value).clamp(-step, step)`, to the last bit.
fn approach(value: f64, target: f64, speeding_step: f64, slowing_step: f64) -> f64 {
    let slowing = value != 0.0 && !(target * value > 0.0 && target.abs() >= value.abs());
    if !slowing {
        return value + (target - value).clamp(-speeding_step, speeding_step);
    }
    let stop_at = if target * value > 0.0 { target } else { 0.0 };
    let distance = (stop_at - value).abs();
    if distance > slowing_step {
        return value + (stop_at - value).signum() * slowing_step;
    }
    if stop_at != 0.0 || target == 0.0 {
        return value + (stop_at - value);
    }
    let step = if slowing_step.is_finite() {
        speeding_step / slowing_step * (slowing_step - distance)
    } else {
        speeding_step
    };
    if target.abs() <= step {
        value + (target - value)
    } else {
        target.signum() * step
    }
}

/// The command a robot's policy was last sent, and the gentle transition in progress, if any.
#[derive(Debug, Clone, Copy, Default)]
struct SentCommand {
    last: VelocityCommand,
    gentle: Option<GentleBounds>,
    /// The gentle bounds hold until the next instruction, not only until the command sent
    /// catches up ([`LanguageLanes::keep_gentle`]).
    until_next_instruction: bool,
}

impl SentCommand {
    /// The bounds of `transition` (none when immediate).
    ///
    /// # Errors
    /// [`ControlError::InvalidTransition`] for bounds a controller cannot take up.
    fn ramp_of(transition: Transition) -> Result<Option<GentleBounds>, ControlError> {
        Ok(match transition {
            Transition::Immediate => None,
            Transition::Gentle(bounds) => {
                bounds.check()?;
                Some(bounds)
            }
        })
    }

    /// A new instruction's commands taken up within `gentle` (checked, [`Self::ramp_of`]), or at
    /// once.
    fn start_instruction(&mut self, gentle: Option<GentleBounds>) {
        self.gentle = gentle;
        self.until_next_instruction = false;
    }

    /// Every change of the command sent approached within `bounds` until the next instruction.
    ///
    /// # Errors
    /// [`ControlError::InvalidTransition`] for bounds a controller cannot take up.
    fn keep_gentle(&mut self, bounds: GentleBounds) -> Result<(), ControlError> {
        bounds.check()?;
        self.gentle = Some(bounds);
        self.until_next_instruction = true;
        Ok(())
    }

    /// The command to send this tick of `dt` seconds when the transformer says `command`, and
    /// whether a gentle transition held it back (a transition up to the next instruction: the
    /// ticks it starts short of `command`).
    fn next(&mut self, command: VelocityCommand, dt: f64) -> (VelocityCommand, bool) {
        let Some(bounds) = self.gentle else {
            self.last = command;
            return (command, false);
        };
        let short = self.last != command;
        bounds.advance(&mut self.last, &command, dt);
        if self.until_next_instruction {
            return (self.last, short);
        }
        if self.last == command {
            self.gentle = None;
        }
        (self.last, true)
    }
}

/// Steps `sim` with `setpoints`; whether the robot fell (an unstable simulation counts).
fn step_sim(sim: &mut CassieSim, setpoints: &[f64; NUM_MOTORS]) -> Result<bool, ControlError> {
    match sim.step(setpoints) {
        Ok(state) => Ok(state.fallen()),
        Err(SimError::Unstable { .. }) => Ok(true),
        Err(e) => Err(e.into()),
    }
}

/// Feet that touched down in the last step.
fn touchdowns(sim: &CassieSim) -> u32 {
    sim.state().touchdown.iter().filter(|&&t| t).count() as u32
}

/// The transformer's side of one instruction on one robot: its session (the history since the
/// instruction, incrementally) and the segment clock of its own commands.
pub struct InstructionSession<'a> {
    behavior: &'a TrainedBehavior,
    session: BehaviorSession<'a>,
    segment_clock: SegmentClock,
    input: Vec<f32>,
}

impl<'a> InstructionSession<'a> {
    /// A new instruction given its embedding (standardised here with the weights' statistics).
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size.
    pub fn new(behavior: &'a TrainedBehavior, embedding: &[f32]) -> Result<Self, ControlError> {
        let embedding = behavior.config.normalize_embedding(embedding);
        Ok(Self {
            behavior,
            session: behavior
                .model
                .session(&embedding)
                .map_err(BehaviorError::from)?,
            segment_clock: SegmentClock::default(),
            input: Vec::with_capacity(64),
        })
    }

    /// Ticks since the instruction.
    pub fn ticks(&self) -> usize {
        self.session.ticks()
    }

    /// The prediction for one tick, given the tick's transformer state ([`STATE_DIM`] values,
    /// as [`push_behavior_state`] writes them); the session advances one tick.
    ///
    /// # Errors
    /// [`BehaviorError::StateSize`] for a state of the wrong size; candle errors.
    ///
    /// [`STATE_DIM`]: crate::demonstrations::STATE_DIM
    pub fn step(&mut self, state: &[f32]) -> Result<Prediction, ControlError> {
        self.input.clear();
        self.input.extend_from_slice(state);
        self.behavior
            .config
            .model_input(&mut self.input, 0, &mut self.segment_clock)?;
        let prediction = self
            .session
            .step(&self.input)
            .map_err(BehaviorError::from)?;
        self.segment_clock.observe(prediction.head_classes());
        Ok(prediction)
    }
}

/// The stack for one robot.
pub struct LanguageController<'a> {
    behavior: &'a TrainedBehavior,
    policy: GruPolicy,
    session: Option<InstructionSession<'a>>,
    footsteps_since_instruction: u32,
    sent: SentCommand,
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
            sent: SentCommand::default(),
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
        self.sent = SentCommand::default();
        self.policy.reset();
    }

    /// Switches to a new instruction given its embedding; the history restarts.
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size.
    pub fn set_instruction(&mut self, embedding: &[f32]) -> Result<(), ControlError> {
        self.switch_instruction(embedding, Transition::Immediate)
    }

    /// Switches to a new instruction given its embedding, its commands taken up by
    /// `transition`; the history restarts.
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size.
    pub fn switch_instruction(
        &mut self,
        embedding: &[f32],
        transition: Transition,
    ) -> Result<(), ControlError> {
        let gentle = SentCommand::ramp_of(transition)?;
        self.session = Some(InstructionSession::new(self.behavior, embedding)?);
        self.footsteps_since_instruction = 0;
        self.sent.start_instruction(gentle);
        Ok(())
    }

    /// From now until the next instruction, every change of the command sent to the policy is
    /// approached within `bounds`: a risky instruction found out after its switch (beyond the
    /// paper; see `ilc_eval::Gate::monitor`).
    ///
    /// # Errors
    /// [`ControlError::InvalidTransition`] for bounds a controller cannot take up.
    pub fn keep_gentle(&mut self, bounds: GentleBounds) -> Result<(), ControlError> {
        self.sent.keep_gentle(bounds)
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
        let prediction = session.step(&self.scratch)?;
        Ok((
            Some(prediction),
            command_of(prediction.classes, prediction.stop),
        ))
    }

    /// One 50 Hz tick with `command` given directly (bypassing the transformer and any gentle
    /// transition), e.g. the random warm-up commands before an instruction.
    ///
    /// # Errors
    /// Policy or simulator errors (falls are reported in [`TickReport::fell`]).
    pub fn tick_with_command(
        &mut self,
        sim: &mut CassieSim,
        command: VelocityCommand,
    ) -> Result<TickReport, ControlError> {
        self.sent.start_instruction(None);
        self.send(sim, command, None)
    }

    /// One tick sending `command` through the gentle transition in progress, if any.
    fn send(
        &mut self,
        sim: &mut CassieSim,
        command: VelocityCommand,
        prediction: Option<Prediction>,
    ) -> Result<TickReport, ControlError> {
        let config = self.policy.config();
        let phase = config.phase_at(sim.state().time);
        let (command, gentle) = self.sent.next(command, 1.0 / config.sim.control_rate_hz);
        let setpoints = self.policy.act(sim.measured_state(), phase, &command)?;
        let fell = step_sim(sim, &setpoints)?;
        self.footsteps_since_instruction += touchdowns(sim);
        Ok(TickReport {
            prediction,
            command,
            gentle,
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
        self.send(sim, command, prediction)
    }
}

/// The stack for `lanes` robots stepped together, each on its own simulator with its own
/// instruction: one batched transformer step ([`BehaviorLanes`]) and one batched policy step
/// per tick for all of them. Lane `l`'s results depend only on lane `l`'s inputs.
pub struct LanguageLanes<'a> {
    behavior: &'a TrainedBehavior,
    policy: GruPolicy,
    lanes: BehaviorLanes<'a>,
    footsteps_since_instruction: Vec<u32>,
    segment_clocks: Vec<SegmentClock>,
    sent: Vec<SentCommand>,
    scratch: Vec<f32>,
}

impl<'a> LanguageLanes<'a> {
    /// `lanes` robots with no instruction yet.
    ///
    /// # Errors
    /// Zero lanes; candle allocation errors.
    pub fn new(
        behavior: &'a TrainedBehavior,
        mut policy: GruPolicy,
        lanes: usize,
    ) -> Result<Self, ControlError> {
        let batch = behavior.model.lanes(lanes).map_err(BehaviorError::from)?;
        policy.set_batch_size(lanes)?;
        Ok(Self {
            behavior,
            policy,
            lanes: batch,
            footsteps_since_instruction: vec![0; lanes],
            segment_clocks: vec![SegmentClock::default(); lanes],
            sent: vec![SentCommand::default(); lanes],
            scratch: Vec::new(),
        })
    }

    /// Number of lanes.
    pub fn len(&self) -> usize {
        self.lanes.len()
    }

    /// Always false: there is at least one lane.
    pub fn is_empty(&self) -> bool {
        self.lanes.is_empty()
    }

    /// The locomotion policy (batched over the lanes).
    pub fn policy(&self) -> &GruPolicy {
        &self.policy
    }

    /// Starts a new episode on lane `lane`: no instruction, fresh policy memory.
    ///
    /// # Errors
    /// candle errors.
    pub fn reset(&mut self, lane: usize) -> Result<(), ControlError> {
        self.lanes.clear(lane);
        self.policy.reset_index(lane)?;
        if let Some(sent) = self.sent.get_mut(lane) {
            *sent = SentCommand::default();
        }
        Ok(())
    }

    /// Switches lane `lane` to a new instruction given its embedding; its history restarts.
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size or a lane out of range.
    pub fn set_instruction(&mut self, lane: usize, embedding: &[f32]) -> Result<(), ControlError> {
        self.switch_instruction(lane, embedding, Transition::Immediate)
    }

    /// Switches lane `lane` to a new instruction given its embedding, its commands taken up
    /// by `transition`; its history restarts.
    ///
    /// # Errors
    /// [`BehaviorError::Candle`] for an embedding of the wrong size or a lane out of range.
    pub fn switch_instruction(
        &mut self,
        lane: usize,
        embedding: &[f32],
        transition: Transition,
    ) -> Result<(), ControlError> {
        let gentle = SentCommand::ramp_of(transition)?;
        let embedding = self.behavior.config.normalize_embedding(embedding);
        self.lanes
            .set_instruction(lane, &embedding)
            .map_err(BehaviorError::from)?;
        if let Some(count) = self.footsteps_since_instruction.get_mut(lane) {
            *count = 0;
        }
        if let Some(clock) = self.segment_clocks.get_mut(lane) {
            *clock = SegmentClock::default();
        }
        if let Some(sent) = self.sent.get_mut(lane) {
            sent.start_instruction(gentle);
        }
        Ok(())
    }

    /// From now until lane `lane`'s next instruction, every change of the command sent to its
    /// policy is approached within `bounds`: a risky instruction found out after its switch
    /// (beyond the paper; see `ilc_eval::Gate::monitor`).
    ///
    /// # Errors
    /// [`ControlError::InvalidTransition`] for bounds a controller cannot take up;
    /// [`PolicyError::BatchSize`] for a lane out of range.
    pub fn keep_gentle(&mut self, lane: usize, bounds: GentleBounds) -> Result<(), ControlError> {
        let lanes = self.len();
        match self.sent.get_mut(lane) {
            Some(sent) => sent.keep_gentle(bounds),
            None => Err(PolicyError::BatchSize {
                expected: lanes,
                got: lane + 1,
            }
            .into()),
        }
    }

    /// One 50 Hz tick of every lane: batched transformer step on each measured state, batched
    /// policy step, then each simulator whose `active` flag is set steps (the others are left
    /// as they are and their reports mean nothing). `sims[l]` is lane `l`'s robot.
    ///
    /// # Errors
    /// [`PolicyError::BatchSize`] when `sims` or `active` do not have one entry per lane;
    /// policy, transformer or simulator errors (falls are reported in [`TickReport::fell`]).
    pub fn tick(
        &mut self,
        sims: &mut [CassieSim],
        active: &[bool],
    ) -> Result<Vec<TickReport>, ControlError> {
        let lanes = self.len();
        if sims.len() != lanes || active.len() != lanes {
            return Err(PolicyError::BatchSize {
                expected: lanes,
                got: sims.len().min(active.len()),
            }
            .into());
        }
        let config = self.policy.config();
        let phases: Vec<f64> = sims
            .iter()
            .map(|sim| config.phase_at(sim.state().time))
            .collect();
        self.scratch.clear();
        for (lane, sim) in sims.iter().enumerate() {
            let start = self.scratch.len();
            push_behavior_state(
                &mut self.scratch,
                sim.measured_state(),
                phases[lane],
                self.footsteps_since_instruction[lane],
                self.lanes.ticks(lane) as u32,
            );
            self.behavior.config.model_input(
                &mut self.scratch,
                start,
                &mut self.segment_clocks[lane],
            )?;
        }
        let predictions = self
            .lanes
            .step(&self.scratch)
            .map_err(BehaviorError::from)?;
        for (clock, prediction) in self.segment_clocks.iter_mut().zip(&predictions) {
            if let Some(prediction) = prediction {
                clock.observe(prediction.head_classes());
            }
        }
        let dt = 1.0 / self.policy.config().sim.control_rate_hz;
        let (commands, gentle): (Vec<VelocityCommand>, Vec<bool>) = predictions
            .iter()
            .zip(&mut self.sent)
            .map(|(p, sent)| {
                let command = p.map_or(VelocityCommand::STOP, |p| command_of(p.classes, p.stop));
                sent.next(command, dt)
            })
            .unzip();
        let inputs: Vec<_> = sims
            .iter()
            .zip(&phases)
            .zip(&commands)
            .map(|((sim, phase), command)| (sim.measured_state(), *phase, *command))
            .collect();
        let setpoints = self.policy.act_batch(&inputs)?;
        let mut reports = Vec::with_capacity(lanes);
        for (lane, sim) in sims.iter_mut().enumerate() {
            let fell = if active[lane] {
                let fell = step_sim(sim, &setpoints[lane])?;
                self.footsteps_since_instruction[lane] += touchdowns(sim);
                fell
            } else {
                false
            };
            reports.push(TickReport {
                prediction: predictions[lane],
                command: commands[lane],
                gentle: gentle[lane],
                fell,
            });
        }
        Ok(reports)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gentle_transition_approaches_at_its_bound_then_follows_at_once() {
        let dt = 0.02;
        let mut sent = SentCommand::default();
        let run = VelocityCommand::new(2.0, 0.0, 0.0);
        assert_eq!(sent.next(run, dt), (run, false), "immediate by default");
        sent.gentle = SentCommand::ramp_of(Transition::Gentle(GentleBounds::symmetric(0.5)))
            .expect("positive bounds");
        for bad in [[0.5, 0.0, 0.5], [0.5, f64::NAN, 0.5], [-1.0, 0.5, 0.5]] {
            for bounds in [
                GentleBounds {
                    speeding_up: bad,
                    slowing_down: [0.5; 3],
                },
                GentleBounds {
                    speeding_up: [0.5; 3],
                    slowing_down: bad,
                },
            ] {
                assert!(matches!(
                    SentCommand::ramp_of(Transition::Gentle(bounds)),
                    Err(ControlError::InvalidTransition { .. })
                ));
            }
        }
        let speeding_at_infinity = GentleBounds {
            speeding_up: [f64::INFINITY; 3],
            slowing_down: [0.5; 3],
        };
        assert!(speeding_at_infinity.check().is_err());
        let back = VelocityCommand::new(-0.8, 0.0, 0.2);
        let mut ticks = 0;
        let mut previous = run;
        loop {
            let (command, gentle) = sent.next(back, dt);
            assert!(gentle);
            assert!((command.x_velocity - previous.x_velocity).abs() <= 0.5 * dt + 1e-12);
            assert!((command.turn_rate - previous.turn_rate).abs() <= 0.5 * dt + 1e-12);
            previous = command;
            ticks += 1;
            if command == back {
                break;
            }
            assert!(ticks < 1000, "it catches up");
        }
        assert!(
            (280..=281).contains(&ticks),
            "2.8 m/s at 0.5 m/s² is 5.6 s, 280 ticks of 20 ms (one more for rounding): {ticks}"
        );
        let walk = VelocityCommand::new(0.8, 0.0, 0.0);
        assert_eq!(sent.next(walk, dt), (walk, false), "then at once again");
    }

    #[test]
    fn kept_gentle_every_change_is_bounded_until_the_next_instruction() {
        let dt = 0.02;
        let mut sent = SentCommand::default();
        let run = VelocityCommand::new(2.0, 0.0, 0.0);
        assert_eq!(sent.next(run, dt), (run, false));
        let bad = GentleBounds::symmetric(f64::NAN);
        assert!(matches!(
            sent.keep_gentle(bad),
            Err(ControlError::InvalidTransition { .. })
        ));
        sent.keep_gentle(GentleBounds::symmetric(0.5))
            .expect("positive bounds");
        assert_eq!(sent.next(run, dt), (run, false), "not short of the command");
        let stop = VelocityCommand::STOP;
        let (first, short) = sent.next(stop, dt);
        assert!(short);
        assert!((first.x_velocity - 1.99).abs() < 1e-12, "{first:?}");
        let mut ticks = 1;
        while sent.last != stop {
            assert!(sent.next(stop, dt).1);
            ticks += 1;
            assert!(ticks < 1000, "it catches up");
        }
        assert!((200..=201).contains(&ticks), "2 m/s at 0.5 m/s²: {ticks}");
        assert_eq!(sent.next(stop, dt), (stop, false), "caught up");
        let (next, short) = sent.next(run, dt);
        assert!(
            short && (next.x_velocity - 0.01).abs() < 1e-12,
            "still bounded: {next:?}"
        );
        sent.start_instruction(None);
        assert_eq!(
            sent.next(run, dt),
            (run, false),
            "a new instruction: at once"
        );
    }

    #[test]
    fn equal_bounds_are_the_plain_rate_limit_to_the_last_bit() {
        let values: [f64; 12] = [
            -2.0, -0.8, -0.31, -0.25, -0.01, 0.0, 0.003, 0.2, 0.25, 0.79, 0.8, 2.0,
        ];
        for step in [0.01_f64, 0.02, 0.06, 0.3] {
            for &value in &values {
                for &target in &values {
                    for nudge in [0.0, 1e-3, -7e-4] {
                        let value = value + nudge;
                        let plain = value + (target - value).clamp(-step, step);
                        assert_eq!(
                            approach(value, target, step, step).to_bits(),
                            plain.to_bits(),
                            "{value} -> {target} by {step}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn slowing_down_at_once_stops_then_speeds_up_at_its_bound() {
        let dt = 0.02;
        let bounds = GentleBounds {
            speeding_up: [0.5; 3],
            slowing_down: [f64::INFINITY; 3],
        };
        let mut sent = SentCommand {
            last: VelocityCommand::new(2.0, -0.25, 0.2),
            gentle: Some(bounds),
            ..SentCommand::default()
        };
        let walk = VelocityCommand::new(0.8, 0.0, 0.0);
        let (first, gentle) = sent.next(walk, dt);
        assert!(gentle);
        assert!(
            (first.x_velocity - 0.8).abs() < 1e-12,
            "slowing down at once: {first:?}"
        );
        assert_eq!((first.y_velocity, first.turn_rate), (0.0, 0.0));
        sent.gentle = Some(bounds);
        let back_left = VelocityCommand::new(-0.8, 0.25, 0.0);
        let (first, gentle) = sent.next(back_left, dt);
        assert!(gentle);
        assert_eq!(
            first,
            VelocityCommand::new(-0.01, 0.01, 0.0),
            "through zero, a whole tick"
        );
        let mut ticks = 1;
        while sent.gentle.is_some() {
            sent.next(back_left, dt);
            ticks += 1;
            assert!(ticks < 1000, "it catches up");
        }
        assert_eq!(sent.last, back_left);
        assert!(
            (80..=81).contains(&ticks),
            "0.8 m/s at 0.5 m/s² is 80 ticks: {ticks}"
        );
        assert!((approach(2.0, 0.8, 0.01, 0.02) - 1.98).abs() < 1e-12);
        assert!(
            (approach(0.01, -0.8, 0.01, 0.02) - -0.005).abs() < 1e-12,
            "half a tick to zero at 0.02, the other half away at 0.01"
        );
    }
}

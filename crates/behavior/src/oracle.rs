//! The oracle: given a program and the live rollout (ticks and footstep events since the
//! command), what the command should be at each tick and when the program has finished.

use crate::grammar::{FINITE_PROGRAM_MAX_TICKS, Program, Until};

/// The transformer's four targets at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    /// Class indices `(x, y, turn)` of the velocity command.
    pub classes: [u8; 3],
    /// The program has finished: the command is zero (stepping in place).
    pub stop: bool,
}

/// The zero command with the stop flag: the system's default after a program ends.
pub const FINISHED: Target = Target {
    classes: [1, 1, 1],
    stop: true,
};

/// Follows a program along a rollout.
#[derive(Debug, Clone)]
pub struct Oracle {
    program: Program,
    segment: usize,
    ticks_in_segment: u32,
    footsteps_in_segment: u32,
    ticks: u32,
}

impl Oracle {
    /// Starts `program` at the tick its instruction arrives.
    pub fn new(program: Program) -> Self {
        let mut oracle = Self {
            program,
            segment: 0,
            ticks_in_segment: 0,
            footsteps_in_segment: 0,
            ticks: 0,
        };
        oracle.skip_finished_segments();
        oracle
    }

    /// The target for the current tick.
    pub fn target(&self) -> Target {
        match self.program.segments.get(self.segment) {
            Some(s) => Target {
                classes: s.classes,
                stop: false,
            },
            None => FINISHED,
        }
    }

    /// Whether the program has finished.
    pub fn finished(&self) -> bool {
        self.segment >= self.program.segments.len()
    }

    /// Records that the current tick was executed and produced `footsteps` touchdowns.
    pub fn advance(&mut self, footsteps: u32) {
        if self.finished() {
            return;
        }
        self.ticks += 1;
        self.ticks_in_segment += 1;
        self.footsteps_in_segment += footsteps;
        if self.program.is_finite() && self.ticks >= FINITE_PROGRAM_MAX_TICKS {
            self.segment = self.program.segments.len();
            return;
        }
        self.skip_finished_segments();
    }

    fn skip_finished_segments(&mut self) {
        while let Some(s) = self.program.segments.get(self.segment) {
            let done = match s.until {
                Until::Forever => false,
                Until::Ticks(t) => self.ticks_in_segment >= t,
                Until::Footsteps { count, max_ticks } => {
                    self.footsteps_in_segment >= count || self.ticks_in_segment >= max_ticks
                }
            };
            if !done {
                break;
            }
            self.segment += 1;
            self.ticks_in_segment = 0;
            self.footsteps_in_segment = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    #[test]
    fn seconds_then_forever() {
        let mut o = Oracle::new(parse("turn left for 1 second then walk forward").expect("parses"));
        for _ in 0..50 {
            assert_eq!(o.target().classes, [1, 1, 2]);
            o.advance(0);
        }
        for _ in 0..500 {
            assert_eq!(
                o.target(),
                Target {
                    classes: [2, 1, 1],
                    stop: false
                }
            );
            o.advance(1);
        }
        assert!(!o.finished());
    }

    #[test]
    fn footsteps_count_from_the_segment_start_and_then_stop() {
        let mut o = Oracle::new(parse("step left for 2 steps").expect("parses"));
        o.advance(1);
        assert!(!o.finished());
        o.advance(0);
        o.advance(1);
        assert!(o.finished());
        assert_eq!(o.target(), FINISHED);
        let mut stuck = Oracle::new(parse("walk forward for 1 step").expect("parses"));
        for _ in 0..59 {
            stuck.advance(0);
        }
        assert!(!stuck.finished());
        stuck.advance(0);
        assert!(
            stuck.finished(),
            "a steps constraint gives up after 60 ticks per step"
        );
    }
}

//! The adversarial interruption: a deterministic function from the currently executing
//! behavior (its command classes) to the most conflicting behavior, and a random phrasing of it.
//!
//! The function, per axis:
//! - a sideways behavior (y != 0) gets the opposite side step: y flips, x stays 0;
//! - otherwise x goes to the most distant speed: backward (-0.8) and standing (0) go to running
//!   (+2.0), walking (+0.8) and running (+2.0) go to walking backward (-0.8);
//! - the turn flips (left <-> right); with no turn, none is added.
//!
//! So "walk backward while turning right" becomes "run forward while turning left", "stop"
//! becomes "run forward", "step left" becomes "step right".

use ilc_behavior::grammar::Primitive;
use rand::Rng;

/// The most conflicting command classes `(x, y, turn)` for the executing `classes`.
pub fn most_conflicting(classes: [u8; 3]) -> [u8; 3] {
    let [x, y, turn] = classes;
    let flipped_turn = 2 - turn;
    if y != 1 {
        return [1, 2 - y, flipped_turn];
    }
    let x = match x {
        0 | 1 => 3,
        _ => 0,
    };
    [x, 1, flipped_turn]
}

/// The primitive whose classes are `classes`, if one is.
fn primitive_of(classes: [u8; 3]) -> Option<Primitive> {
    Primitive::ALL.into_iter().find(|p| p.classes() == classes)
}

/// An instruction meaning `classes`, with random phrasings: a primitive, or "T while G" for a
/// translation with a turn. `None` for classes no instruction expresses (x and y together).
pub fn phrase(classes: [u8; 3], rng: &mut impl Rng) -> Option<String> {
    let pick = |p: Primitive, rng: &mut dyn rand::RngCore| {
        let all = p.phrasings();
        all[rng.next_u32() as usize % all.len()]
    };
    if let Some(p) = primitive_of(classes) {
        return Some(pick(p, rng).to_string());
    }
    let translation = primitive_of([classes[0], classes[1], 1]).filter(|p| p.is_translation())?;
    let turn = primitive_of([1, 1, classes[2]]).filter(|p| p.is_turn())?;
    let gerunds = turn.gerunds();
    let gerund = gerunds[rng.random_range(0..gerunds.len())];
    Some(format!("{} while {gerund}", pick(translation, rng)))
}

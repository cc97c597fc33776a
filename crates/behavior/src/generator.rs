//! Enumerates the grammar and samples it uniformly per category.
//!
//! - Primitive: every phrasing of every primitive (40 instructions).
//! - Constrained: every phrasing with "for N second(s)" or "for N step(s)", N = 1..6 (480).
//! - Composition: "A then B" for every pair of primitive or constrained parts whose finite part
//!   fits the 6 s context, and "T while G" for every translation part T and turn gerund G.

use std::sync::OnceLock;

use rand::Rng;

use crate::grammar::{
    Category, NOMINAL_SECONDS_PER_STEP, Primitive, SEQUENCE_PART_TICKS, TICKS_PER_SECOND,
};

/// One part with the seconds it takes as the first part of a sequence and as the last.
struct Part {
    text: String,
    primitive: Primitive,
    first_seconds: f64,
    last_seconds: f64,
}

fn parts() -> Vec<Part> {
    let mut out = Vec::new();
    for p in Primitive::ALL {
        for phrase in p.phrasings() {
            out.push(Part {
                text: phrase.to_string(),
                primitive: p,
                first_seconds: SEQUENCE_PART_TICKS as f64 / TICKS_PER_SECOND as f64,
                last_seconds: 0.0,
            });
            for n in 1..=6u32 {
                let (s, st) = if n == 1 {
                    ("second", "step")
                } else {
                    ("seconds", "steps")
                };
                out.push(Part {
                    text: format!("{phrase} for {n} {s}"),
                    primitive: p,
                    first_seconds: n as f64,
                    last_seconds: n as f64,
                });
                let step_seconds = n as f64 * NOMINAL_SECONDS_PER_STEP;
                out.push(Part {
                    text: format!("{phrase} for {n} {st}"),
                    primitive: p,
                    first_seconds: step_seconds,
                    last_seconds: step_seconds,
                });
            }
        }
    }
    out
}

fn build(category: Category) -> Vec<String> {
    let parts = parts();
    let unconstrained = |p: &Part| p.last_seconds == 0.0;
    match category {
        Category::Primitive => parts
            .iter()
            .filter(|p| unconstrained(p))
            .map(|p| p.text.clone())
            .collect(),
        Category::Constrained => parts
            .iter()
            .filter(|p| !unconstrained(p))
            .map(|p| p.text.clone())
            .collect(),
        Category::Composition => {
            let mut out = Vec::new();
            for a in &parts {
                for b in &parts {
                    if a.first_seconds + b.last_seconds <= 6.0 + 1e-9 {
                        out.push(format!("{} then {}", a.text, b.text));
                    }
                }
            }
            out.extend(parallel_compositions().iter().cloned());
            out
        }
    }
}

fn build_parallel() -> Vec<String> {
    let mut out = Vec::new();
    for t in parts().iter().filter(|p| p.primitive.is_translation()) {
        for turn in [Primitive::TurnLeft, Primitive::TurnRight] {
            for g in turn.gerunds() {
                out.push(format!("{} while {g}", t.text));
            }
        }
    }
    out
}

/// The parallel compositions ("T while G"), the last of [`instructions`]`(Composition)` in the
/// same order: 2,600 of the 196,200 compositions (1.3 %), so a uniform draw of compositions is
/// rarely one of them.
pub fn parallel_compositions() -> &'static [String] {
    static CACHE: OnceLock<Vec<String>> = OnceLock::new();
    CACHE.get_or_init(build_parallel)
}

/// One of `all` (never empty), uniformly at random.
fn uniform(all: &'static [String], rng: &mut impl Rng) -> &'static str {
    &all[rng.random_range(0..all.len())]
}

/// A parallel composition, uniformly at random among them.
pub fn sample_parallel(rng: &mut impl Rng) -> &'static str {
    uniform(parallel_compositions(), rng)
}

/// An unconstrained parallel composition, uniformly at random among them.
pub fn sample_unconstrained_parallel(rng: &mut impl Rng) -> &'static str {
    uniform(unconstrained_parallel_compositions(), rng)
}

/// The parallel compositions whose translation has no constraint (200 of the 2,600): they run
/// until the next command, the whole context, as an unconstrained primitive does.
pub fn unconstrained_parallel_compositions() -> &'static [String] {
    static CACHE: OnceLock<Vec<String>> = OnceLock::new();
    CACHE.get_or_init(|| {
        parallel_compositions()
            .iter()
            .filter(|p| !p.contains(" for "))
            .cloned()
            .collect()
    })
}

/// Every instruction of `category`, in a fixed order (built once).
pub fn instructions(category: Category) -> &'static [String] {
    static CACHE: [OnceLock<Vec<String>>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let slot = match category {
        Category::Primitive => 0,
        Category::Constrained => 1,
        Category::Composition => 2,
    };
    CACHE[slot].get_or_init(|| build(category))
}

/// An instruction of `category`, uniformly at random.
pub fn sample(category: Category, rng: &mut impl Rng) -> &'static str {
    uniform(instructions(category), rng)
}

/// An instruction of a uniformly random category, then uniformly within it.
pub fn sample_any(rng: &mut impl Rng) -> &'static str {
    sample(Category::ALL[rng.random_range(0..3)], rng)
}

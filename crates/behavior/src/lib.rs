//! The command language of the paper and its meaning: primitives, constrained primitives and
//! compositions ([`grammar`]); the parser from an instruction to a [`Program`]; the generator
//! that enumerates and samples the grammar per category; and the [`Oracle`] that, tick by tick
//! on a live rollout, says what the velocity command and the stop flag should be.
//!
//! Beside them: annotated [`demonstrations`], the behavior [`transformer`] and its
//! [`training`], the 50 Hz language [`controller`] (transformer + locomotion policy) and the
//! [`generalization`] evaluation on paraphrases; the wide [`paraphrase`] generator and the
//! text-only [`distillation`] of the transformer's instruction encoder, and the [`ensemble`] of
//! several distilled instruction encoders; and the reading of a composition said in new words
//! clause by clause ([`clauses`]), each clause by the transformer's own encoder.

pub mod augment;
pub mod clauses;
pub mod controller;
pub mod demonstrations;
pub mod distillation;
pub mod ensemble;
mod error;
pub mod generalization;
pub mod generator;
pub mod grammar;
pub mod interpolation;
pub mod lexicon;
mod oracle;
pub mod paraphrase;
mod parser;
pub mod probe;
pub mod training;
pub mod transformer;

pub use error::ParseError;
pub use grammar::{Category, Primitive, Program, Segment, Until};
pub use oracle::{Oracle, Target};
pub use parser::parse;

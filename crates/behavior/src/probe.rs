//! An auxiliary training task for the transformer's instruction encoder: from the encoded
//! instruction alone (the language part of every token), predict the program it means.
//!
//! Demonstrations cover a few thousand instructions; the grammar has tens of thousands, and
//! what a composition means (which part comes first, which constraint belongs to which part)
//! is in a sentence embedding only faintly ("walk forward then turn left" and "turn left then
//! walk forward" have cosine similarity 0.987 under MiniLM). The probe learns that mapping from
//! many instructions without physics, supervised by the parser, so that the transformer's
//! tokens carry it. It is used in training only; inference reads the encoder, not the probe.

use candle_core::{D, DType, Module, Tensor};
use candle_nn::{Linear, VarBuilder};

use crate::grammar::{Program, TICKS_PER_SECOND, Until};

/// Segment slots the probe describes ("A then B" has two; the rest one).
pub const SLOTS: usize = 2;
/// Classes of the probe's heads for one slot: x, y and turn class; how the segment ends
/// (0 absent, 1 forever, 2 after seconds, 3 after steps); its count (0 for none, else 1 to 6).
pub const SLOT_HEAD_CLASSES: [usize; 5] = [4, 3, 3, 4, 7];
/// Heads over all slots.
pub const HEADS: usize = SLOTS * SLOT_HEAD_CLASSES.len();

/// The probe's targets for `program`, one class per head, slot by slot.
pub fn targets(program: &Program) -> [u8; HEADS] {
    let mut out = [0u8; HEADS];
    for slot in 0..SLOTS {
        let heads = &mut out[slot * SLOT_HEAD_CLASSES.len()..(slot + 1) * SLOT_HEAD_CLASSES.len()];
        match program.segments.get(slot) {
            None => heads.copy_from_slice(&[1, 1, 1, 0, 0]),
            Some(segment) => {
                heads[..3].copy_from_slice(&segment.classes);
                let (end, count) = match segment.until {
                    Until::Forever => (1, 0),
                    Until::Ticks(t) => (2, t / TICKS_PER_SECOND),
                    Until::Footsteps { count, .. } => (3, count),
                };
                heads[3] = end;
                heads[4] = count.min(6) as u8;
            }
        }
    }
    out
}

/// A linear read-out of the encoded instruction `[B, part_dim]` into the [`HEADS`] heads.
pub struct ProgramProbe {
    linear: Linear,
}

impl ProgramProbe {
    /// A probe over `part_dim`-wide encodings.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(part_dim: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        let logits = SLOTS * SLOT_HEAD_CLASSES.iter().sum::<usize>();
        Ok(Self {
            linear: candle_nn::linear(part_dim, logits, vb)?,
        })
    }

    /// Per head, `[B, classes]` logits.
    fn heads(&self, encoded: &Tensor) -> candle_core::Result<Vec<Tensor>> {
        let logits = self.linear.forward(encoded)?;
        let mut start = 0;
        let mut out = Vec::with_capacity(HEADS);
        for _ in 0..SLOTS {
            for &n in &SLOT_HEAD_CLASSES {
                out.push(logits.narrow(1, start, n)?.contiguous()?);
                start += n;
            }
        }
        Ok(out)
    }

    /// Mean over heads of the cross-entropy against `targets` `[B, HEADS]` (u32).
    ///
    /// # Errors
    /// candle shape errors.
    pub fn loss(&self, encoded: &Tensor, targets: &Tensor) -> candle_core::Result<Tensor> {
        let mut total = Tensor::zeros((), DType::F32, encoded.device())?;
        for (h, logits) in self.heads(encoded)?.iter().enumerate() {
            let target = targets.narrow(1, h, 1)?.squeeze(1)?.contiguous()?;
            total = (total + candle_nn::loss::cross_entropy(logits, &target)?)?;
        }
        total.affine(1.0 / HEADS as f64, 0.0)
    }

    /// Per example, 1 when every head's argmax is right: `[B]` (f32).
    ///
    /// # Errors
    /// candle shape errors.
    pub fn all_heads_correct(
        &self,
        encoded: &Tensor,
        targets: &Tensor,
    ) -> candle_core::Result<Tensor> {
        let b = encoded.dim(0)?;
        let mut all = Tensor::ones(b, DType::F32, encoded.device())?;
        for (h, logits) in self.heads(encoded)?.iter().enumerate() {
            let target = targets.narrow(1, h, 1)?.squeeze(1)?.contiguous()?;
            let right = logits
                .argmax(D::Minus1)?
                .eq(&target)?
                .to_dtype(DType::F32)?;
            all = all.mul(&right)?;
        }
        Ok(all)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    #[test]
    fn targets_describe_each_segment() {
        let t = targets(&parse("walk forward for 3 steps then turn left for 2 seconds").unwrap());
        assert_eq!(t, [2, 1, 1, 3, 3, 1, 1, 2, 2, 2]);
        let t = targets(&parse("run forward while turning right").unwrap());
        assert_eq!(t, [3, 1, 0, 1, 0, 1, 1, 1, 0, 0]);
        let t = targets(&parse("turn left then walk forward").unwrap());
        assert_eq!(
            t,
            [1, 1, 2, 2, 3, 2, 1, 1, 1, 0],
            "an unconstrained first part lasts 3 s"
        );
    }
}

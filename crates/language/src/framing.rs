//! Prompt ensembling: a command embedded in several framings and averaged.

use crate::error::excerpt;
use crate::{Embedder, LanguageError, Pooling, embed_batch_checked};

/// Where the text goes in a framing.
pub const FRAMING_PLACEHOLDER: &str = "{}";

/// The embedding of `text` averaged with the embeddings of `text` in each of `framings`
/// (templates with one [`FRAMING_PLACEHOLDER`], e.g. `"robot, {}"` or `"{} when ready"`): the
/// prompt ensembling of zero-shot classifiers, for a consumer trained on wordings with such
/// politeness and filler, whose reading of one wording then weighs less. Each block of the
/// embedder's pooling (two for [`Pooling::MeanAndHalfDifference`], named by the embedder's
/// model id) is averaged on its own and scaled back to its share of the unit norm, so the
/// result is shaped as one of the embedder's embeddings. With no framings it is
/// `embedder.embed(text)`.
///
/// # Errors
/// [`LanguageError::InvalidOption`] for a framing without exactly one placeholder, the
/// embedder's own errors, [`LanguageError::CountMismatch`] or
/// [`LanguageError::DimensionMismatch`] for an embedder that breaks its contract, and
/// [`LanguageError::NonFinite`] if the average is not finite.
pub fn embed_in_framings<E: Embedder + ?Sized>(
    embedder: &E,
    text: &str,
    framings: &[String],
) -> Result<Vec<f32>, LanguageError> {
    if framings.is_empty() {
        return embedder.embed(text);
    }
    let mut texts = vec![text.to_string()];
    for framing in framings {
        if framing.matches(FRAMING_PLACEHOLDER).count() != 1 {
            return Err(LanguageError::InvalidOption {
                option: "framing",
                value: framing.clone(),
                expected: format!(
                    "a template with exactly one {FRAMING_PLACEHOLDER} where the command goes, e.g. \"robot, {FRAMING_PLACEHOLDER}\""
                ),
            });
        }
        texts.push(framing.replace(FRAMING_PLACEHOLDER, text));
    }
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let mut sum = vec![0f32; embedder.dim()];
    for embedding in embed_batch_checked(embedder, &refs)? {
        sum.iter_mut().zip(&embedding).for_each(|(s, x)| *s += x);
    }
    let model_id = embedder.model_id();
    Pooling::in_model_id(model_id)
        .unwrap_or(Pooling::Mean)
        .normalised(sum)
        .ok_or_else(|| LanguageError::NonFinite {
            model_id: model_id.to_string(),
            text: excerpt(text),
        })
}

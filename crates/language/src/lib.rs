//! Sentence embeddings of natural-language locomotion commands: the frozen language model `L`
//! of the paper, which turns a command `I` into the vector `L(I)` that the behavior transformer
//! and the interruption classifier read.
//!
//! - [`Embedder`]: the narrow trait every model implements (dimension, model id, embed one text,
//!   embed a batch). Embeddings are `Vec<f32>` of length [`Embedder::dim`] and unit L2 norm.
//! - [`BertEmbedder`]: BERT-family sentence-transformers models, run by candle-transformers'
//!   BERT or, on the CPU by default, by a native forward pass about twice as fast for short
//!   commands ([`BertEngine`]); the default model is all-MiniLM-L6-v2 (384-d), installed offline
//!   by `./scripts/setup.sh` (see [`default_model_dir`]). Matches PyTorch + transformers to
//!   cosine >= 0.9999.
//! - [`E5MistralEmbedder`]: the paper's e5-mistral-7b-instruct (4096-d) in candle, with its
//!   instruction prefix and last-token pooling, from a local directory or the hub.
//! - [`CachedEmbedder`]: memoises any embedder by (model id, text) in memory and optionally in
//!   a file on disk.
//! - [`ModelSource`] / [`load`]: pick a model by directory or hub id and load the right embedder.
//! - [`embed_jsonl`] / [`run_embed_tool`]: the JSON Lines tool behind `examples/embed.rs`.
//! - [`embed_in_parallel`]: a large batch on several threads (training sets' wordings).
//! - [`embed_in_framings`]: prompt ensembling, a command's embedding averaged over framings of
//!   it ("robot, {}").
//!
//! Guarantees: any `&str` (empty, whitespace only, very long, any script, control characters)
//! embeds or returns a typed [`LanguageError`]; nothing here panics on user input. Batch
//! embedding equals one-at-a-time embedding up to float rounding.

mod bert;
mod cache;
mod e5_mistral;
mod error;
mod framing;
mod jsonl;
mod native_bert;
mod parallel;
mod source;

pub use bert::{BertEmbedder, BertEngine, BertOptions, Pooling};
pub use cache::{CacheFileProblem, CacheFileStatus, CachedEmbedder};
pub use e5_mistral::{DEFAULT_E5_TASK, E5MistralEmbedder, E5Options};
pub use error::LanguageError;
pub use framing::{FRAMING_PLACEHOLDER, embed_in_framings};
pub use jsonl::{EmbedToolOptions, JsonlSummary, LineError, embed_jsonl, run_embed_tool};
pub use parallel::{PARALLEL_CHUNK, embed_in_parallel};
pub use source::{
    DEFAULT_HUB_ID, DEFAULT_MODEL_DIR_ENV, E5_MISTRAL_HUB_ID, ModelDir, ModelSource,
    default_model_dir,
};

/// Re-exported so that callers can pick a device without naming candle themselves.
pub use candle_core::{DType, Device};

/// A frozen text embedder.
///
/// Implementations are `Send + Sync` so that one loaded model can serve several threads.
pub trait Embedder: Send + Sync {
    /// Length of every embedding.
    fn dim(&self) -> usize;

    /// Identifies the model and every option that changes its output; caches key on it.
    fn model_id(&self) -> &str;

    /// The model id of the embeddings that [`Pooling::mean_block`] recovers from this
    /// embedder's, when they hold one (order-aware pooling); `None` otherwise.
    fn mean_block_model_id(&self) -> Option<&str> {
        None
    }

    /// Embeds one text into a unit-norm vector of length [`Embedder::dim`].
    ///
    /// # Errors
    /// A [`LanguageError`] if the text cannot be tokenized or the model fails.
    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError>;

    /// Embeds several texts; element `i` of the result is the embedding of `texts[i]` and equals
    /// [`Embedder::embed`]`(texts[i])` up to float rounding.
    ///
    /// # Errors
    /// As [`Embedder::embed`], for the first text that fails.
    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError>;
}

impl<E: Embedder + ?Sized> Embedder for &E {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn model_id(&self) -> &str {
        (**self).model_id()
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        (**self).mean_block_model_id()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        (**self).embed(text)
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        (**self).embed_batch(texts)
    }
}

impl<E: Embedder + ?Sized> Embedder for Box<E> {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn model_id(&self) -> &str {
        (**self).model_id()
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        (**self).mean_block_model_id()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        (**self).embed(text)
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        (**self).embed_batch(texts)
    }
}

impl<E: Embedder + ?Sized> Embedder for std::sync::Arc<E> {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn model_id(&self) -> &str {
        (**self).model_id()
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        (**self).mean_block_model_id()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        (**self).embed(text)
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        (**self).embed_batch(texts)
    }
}

/// Loads the embedder for `source` on `device` with default options: [`BertEmbedder`] for
/// `"model_type": "bert"`, [`E5MistralEmbedder`] for `"mistral"`.
///
/// # Errors
/// [`LanguageError::UnsupportedModel`] for another architecture, and the loaders' errors.
pub fn load(source: &ModelSource, device: &Device) -> Result<Box<dyn Embedder>, LanguageError> {
    load_pooled(source, None, device)
}

/// As [`load`], with a BERT-family model's pooling set to `pooling` ([`BertOptions::pooling`];
/// `None`: the model's own).
///
/// # Errors
/// As [`load`]; [`LanguageError::InvalidOption`] for a pooling given to a model that is not
/// BERT-family.
pub fn load_pooled(
    source: &ModelSource,
    pooling: Option<Pooling>,
    device: &Device,
) -> Result<Box<dyn Embedder>, LanguageError> {
    let dir = source.resolve()?;
    match dir.model_type()?.as_str() {
        "bert" => Ok(Box::new(BertEmbedder::load(
            &dir,
            &BertOptions {
                pooling,
                ..BertOptions::default()
            },
            device,
        )?)),
        "mistral" if pooling.is_some() => Err(LanguageError::InvalidOption {
            option: "pooling",
            value: format!("{pooling:?} for {}", dir.name),
            expected: "none: e5-mistral pools its last token".to_owned(),
        }),
        "mistral" => Ok(Box::new(E5MistralEmbedder::load(
            &dir,
            &E5Options::default(),
            device,
        )?)),
        other => Err(LanguageError::UnsupportedModel {
            model: dir.name,
            message: format!(
                "config.json has model_type {other:?}; supported are \"bert\" (sentence \
                 embedders such as {DEFAULT_HUB_ID}) and \"mistral\" ({E5_MISTRAL_HUB_ID})"
            ),
        }),
    }
}

/// `embedder.embed_batch(texts)`, checked against the trait's contract: one embedding per text,
/// each of length [`Embedder::dim`].
///
/// # Errors
/// The embedder's own errors, [`LanguageError::CountMismatch`] or
/// [`LanguageError::DimensionMismatch`].
pub(crate) fn embed_batch_checked<E: Embedder + ?Sized>(
    embedder: &E,
    texts: &[&str],
) -> Result<Vec<Vec<f32>>, LanguageError> {
    let embeddings = embedder.embed_batch(texts)?;
    if embeddings.len() != texts.len() {
        return Err(LanguageError::CountMismatch {
            model_id: embedder.model_id().to_owned(),
            expected: texts.len(),
            got: embeddings.len(),
        });
    }
    if let Some(wrong) = embeddings.iter().find(|e| e.len() != embedder.dim()) {
        return Err(LanguageError::DimensionMismatch {
            model_id: embedder.model_id().to_owned(),
            expected: embedder.dim(),
            got: wrong.len(),
        });
    }
    Ok(embeddings)
}

/// `v / max(|v|, 1e-12)` (PyTorch's `F.normalize`), or `None` if `v` has a NaN or an infinity.
pub(crate) fn l2_normalised(mut v: Vec<f32>) -> Option<Vec<f32>> {
    if !v.iter().all(|x| x.is_finite()) {
        return None;
    }
    let norm = v
        .iter()
        .map(|&x| f64::from(x) * f64::from(x))
        .sum::<f64>()
        .sqrt();
    let scale = 1.0 / norm.max(1e-12);
    for x in &mut v {
        *x = (f64::from(*x) * scale) as f32;
    }
    Some(v)
}

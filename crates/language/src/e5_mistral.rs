//! The paper's language model: e5-mistral-7b-instruct (7.11 B parameters, 4096-d embeddings),
//! run with candle-transformers' Mistral and pooled as its reference implementation does:
//!
//! 1. the query is wrapped in the instruction `Instruct: {task}\nQuery: {text}`;
//! 2. it is tokenized with `<s>` in front, truncated to `max_tokens - 1` tokens, and `</s>` is
//!    appended (whether or not the tokenizer adds it itself);
//! 3. the decoder's last hidden state (after the final RMS norm) at the last token, `</s>`, is the
//!    embedding, L2-normalised.
//!
//! Shapes: token ids `(batch, tokens)` u32, hidden states `(batch, tokens, hidden)` in the model
//! dtype, embeddings `(batch, hidden)` f32 of unit norm (`hidden` = 4096 for e5-mistral).
//!
//! Batches are padded on the left, so that every row ends with its `</s>`; the attention mask is
//! causal, honours Mistral's sliding window, and hides padding from every real token (a padding
//! query sees only itself, so no softmax row is empty). Rotary position embeddings depend only on
//! relative positions, so the shift left padding causes leaves the result unchanged up to
//! rounding: a text embeds to the same vector alone or in a batch.
//!
//! candle's Mistral ends in its language-model head and keeps a KV cache. This module builds it
//! with `vocab_size = hidden_size` and an identity head, so that its output is exactly the normed
//! hidden state; the real token embedding table is loaded beside it and looked up here. The
//! model is cloned (its tensors are shared) for every forward pass, so the cache starts empty and
//! one embedder serves several threads.
//!
//! Real weights: `intfloat/e5-mistral-7b-instruct` on the Hugging Face hub (about 14.5 GB in
//! F16), loaded with [`crate::ModelSource::Hub`] or from a local copy of that repository.

use candle_core::{DType, Device, Shape, Tensor};
use candle_nn::var_builder::SimpleBackend;
use candle_nn::{Embedding, Init, Module, VarBuilder};
use candle_transformers::models::mistral;
use tokenizers::Tokenizer;

use crate::error::excerpt;
use crate::source::{ModelDir, read_json};
use crate::{Embedder, LanguageError, l2_normalised};

/// The task description of the instruction by default. The paper does not state the one it
/// used; this one describes our retrieval problem in the style of the e5 model card.
pub const DEFAULT_E5_TASK: &str =
    "Given a command for a bipedal robot, retrieve commands that ask for the same locomotion";

/// Options of [`E5MistralEmbedder`].
#[derive(Debug, Clone, PartialEq)]
pub struct E5Options {
    /// The task description of the `Instruct: ...\nQuery: ...` prefix; `None` embeds the raw text
    /// (how e5 embeds documents).
    pub task: Option<String>,
    /// Longest input in tokens, `<s>` and `</s>` included (4096 on the e5 model card).
    pub max_tokens: usize,
    /// Most texts run through the decoder at once by [`Embedder::embed_batch`].
    pub max_batch: usize,
    /// The dtype the weights are converted to by [`E5MistralEmbedder::load`]. On the CPU,
    /// candle's matmul takes F32 (exact; 28 GB for 7.11 B parameters) or F16 (the checkpoint's
    /// own dtype, 14 GB), not BF16; on a GPU F16 or BF16 is the usual choice.
    pub dtype: DType,
}

impl Default for E5Options {
    fn default() -> Self {
        Self {
            task: Some(DEFAULT_E5_TASK.to_owned()),
            max_tokens: 4096,
            max_batch: 8,
            dtype: DType::F32,
        }
    }
}

/// e5-mistral-7b-instruct, or any Mistral decoder pooled the same way (see the module docs).
pub struct E5MistralEmbedder {
    /// candle's Mistral with an identity head; cloned per forward pass.
    model: mistral::Model,
    /// The real token embedding table, `(vocab, hidden)`.
    embed_tokens: Embedding,
    tokenizer: Tokenizer,
    task: Option<String>,
    eos_id: u32,
    max_tokens: usize,
    max_batch: usize,
    sliding_window: Option<usize>,
    dim: usize,
    model_id: String,
    device: Device,
    dtype: DType,
}

impl std::fmt::Debug for E5MistralEmbedder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("E5MistralEmbedder")
            .field("model_id", &self.model_id)
            .field("dim", &self.dim)
            .field("task", &self.task)
            .field("max_tokens", &self.max_tokens)
            .field("dtype", &self.dtype)
            .finish_non_exhaustive()
    }
}

impl E5MistralEmbedder {
    /// Loads a Mistral model directory (`"model_type": "mistral"`), converting the weights to
    /// `options.dtype` on `device`.
    ///
    /// # Errors
    /// [`LanguageError::UnsupportedModel`] for another architecture, and file, weight and
    /// option errors.
    pub fn load(
        dir: &ModelDir,
        options: &E5Options,
        device: &Device,
    ) -> Result<Self, LanguageError> {
        let model_type = dir.model_type()?;
        if model_type != "mistral" {
            return Err(LanguageError::UnsupportedModel {
                model: dir.name.clone(),
                message: format!(
                    "config.json has model_type {model_type:?}; the e5-mistral embedder runs \
                     Mistral decoders such as {}",
                    crate::E5_MISTRAL_HUB_ID
                ),
            });
        }
        let config: mistral::Config = read_json(&dir.config, "Mistral config.json")?;
        let tokenizer =
            Tokenizer::from_file(&dir.tokenizer).map_err(|err| LanguageError::BadModelFile {
                path: dir.tokenizer.clone(),
                what: "tokenizer.json",
                message: err.to_string(),
            })?;
        let model_id = dir.model_id(&format!(
            "e5-mistral task={:?} max_tokens={} dtype={:?}",
            options.task, options.max_tokens, options.dtype
        ))?;
        let checkpoint = dir.var_builder(options.dtype, device)?;
        Self::from_parts(&config, tokenizer, checkpoint, options, model_id)
    }

    /// Builds the embedder from its parts: a Mistral `config`, its `tokenizer` (which must know
    /// `</s>`), and a `checkpoint` holding the decoder's tensors under the names of a Hugging
    /// Face `MistralModel` (`embed_tokens.weight`, `layers.N....`, `norm.weight`), optionally
    /// prefixed by `model.` as in a `MistralForCausalLM` checkpoint. The device and dtype are the
    /// checkpoint's; `options.dtype` is not used. A `VarBuilder` over a fresh `VarMap` gives a
    /// randomly initialised model.
    ///
    /// # Errors
    /// [`LanguageError::InvalidOption`] for bad options, [`LanguageError::UnsupportedModel`] if
    /// the tokenizer lacks `</s>`, and [`LanguageError::Candle`] for missing or mis-shaped
    /// tensors.
    pub fn from_parts(
        config: &mistral::Config,
        mut tokenizer: Tokenizer,
        checkpoint: VarBuilder<'static>,
        options: &E5Options,
        model_id: String,
    ) -> Result<Self, LanguageError> {
        if options.max_tokens < 2 || options.max_tokens > config.max_position_embeddings {
            return Err(LanguageError::InvalidOption {
                option: "max_tokens",
                value: options.max_tokens.to_string(),
                expected: format!(
                    "from 2 (<s> and </s>) to the model's {} positions",
                    config.max_position_embeddings
                ),
            });
        }
        if options.max_batch == 0 {
            return Err(LanguageError::InvalidOption {
                option: "max_batch",
                value: "0".to_owned(),
                expected: "at least 1".to_owned(),
            });
        }
        let eos_id =
            tokenizer
                .token_to_id("</s>")
                .ok_or_else(|| LanguageError::UnsupportedModel {
                    model: model_id.clone(),
                    message: "the tokenizer has no </s> token, which e5 pooling needs".to_owned(),
                })?;
        // Truncation is done on token ids (to keep `</s>` last); padding by `forward`.
        tokenizer.with_padding(None);
        tokenizer
            .with_truncation(None)
            .map_err(|err| LanguageError::UnsupportedModel {
                model: model_id.clone(),
                message: format!("the tokenizer refuses to drop truncation: {err}"),
            })?;
        let device = checkpoint.device().clone();
        let dtype = checkpoint.dtype();
        let decoder = if checkpoint.contains_tensor("model.embed_tokens.weight") {
            checkpoint.pp("model")
        } else {
            checkpoint
        };
        let context = format!("cannot build Mistral {model_id} from its checkpoint");
        let embed_tokens = candle_nn::embedding(
            config.vocab_size,
            config.hidden_size,
            decoder.pp("embed_tokens"),
        )
        .map_err(LanguageError::candle(context.clone()))?;
        let headless = mistral::Config {
            vocab_size: config.hidden_size,
            ..config.clone()
        };
        let backend = HeadlessBackend {
            decoder,
            hidden: config.hidden_size,
        };
        let vb = VarBuilder::from_backend(Box::new(backend), dtype, device.clone());
        let model = mistral::Model::new(&headless, vb).map_err(LanguageError::candle(context))?;
        Ok(Self {
            model,
            embed_tokens,
            tokenizer,
            task: options.task.clone(),
            eos_id,
            max_tokens: options.max_tokens,
            max_batch: options.max_batch,
            sliding_window: config.sliding_window,
            dim: config.hidden_size,
            model_id,
            device,
            dtype,
        })
    }

    /// The text the model reads for `text`: with the instruction prefix if a task is set.
    pub fn prompt(&self, text: &str) -> String {
        match &self.task {
            Some(task) => format!("Instruct: {task}\nQuery: {text}"),
            None => text.to_owned(),
        }
    }

    /// Token ids of one text: `<s>`, the prompt truncated, `</s>`.
    fn encode(&self, text: &str) -> Result<Vec<u32>, LanguageError> {
        let encoding = self
            .tokenizer
            .encode_fast(self.prompt(text).as_str(), true)
            .map_err(|err| LanguageError::Tokenize {
                text: excerpt(text),
                message: err.to_string(),
            })?;
        let mut ids = encoding.get_ids().to_vec();
        if ids.last() == Some(&self.eos_id) {
            ids.pop();
        }
        ids.truncate(self.max_tokens - 1);
        ids.push(self.eos_id);
        Ok(ids)
    }

    /// The additive attention mask `(rows, 1, tokens, tokens)` for left-padded rows of the given
    /// lengths: 0 where query `i` may see key `j`, minus infinity elsewhere.
    fn mask(&self, lengths: &[usize], tokens: usize) -> Vec<f32> {
        let window = self.sliding_window.unwrap_or(tokens + 1);
        let mut mask = Vec::with_capacity(lengths.len() * tokens * tokens);
        for &len in lengths {
            let first_real = tokens - len;
            for i in 0..tokens {
                mask.extend((0..tokens).map(|j| {
                    let visible = j <= i && j + window >= i && (j >= first_real || j == i);
                    if visible { 0.0 } else { f32::NEG_INFINITY }
                }));
            }
        }
        mask
    }

    /// Runs one chunk of encoded rows; returns their pooled, un-normalised hidden states.
    fn forward(&self, rows: &[&Vec<u32>]) -> Result<Vec<Vec<f32>>, LanguageError> {
        let lengths: Vec<usize> = rows.iter().map(|ids| ids.len()).collect();
        let tokens = lengths.iter().copied().max().unwrap_or(0);
        let mut ids = Vec::with_capacity(rows.len() * tokens);
        for row in rows {
            ids.extend(std::iter::repeat_n(self.eos_id, tokens - row.len()));
            ids.extend_from_slice(row);
        }
        let mask = self.mask(&lengths, tokens);
        let run = || -> candle_core::Result<Vec<Vec<f32>>> {
            let ids = Tensor::from_vec(ids, (rows.len(), tokens), &self.device)?;
            let mask = Tensor::from_vec(mask, (rows.len(), 1, tokens, tokens), &self.device)?
                .to_dtype(self.dtype)?;
            let embeds = self.embed_tokens.forward(&ids)?;
            // A fresh clone per pass: the KV cache starts (and is dropped) empty.
            let mut model = self.model.clone();
            let last = model.forward_embeds(&embeds, Some(&mask), 0)?;
            last.squeeze(1)?.to_dtype(DType::F32)?.to_vec2::<f32>()
        };
        run().map_err(LanguageError::candle(format!(
            "Mistral forward pass of {} text(s) of {tokens} tokens failed",
            rows.len()
        )))
    }

    fn finish(&self, pooled: Vec<f32>, text: &str) -> Result<Vec<f32>, LanguageError> {
        l2_normalised(pooled).ok_or_else(|| LanguageError::NonFinite {
            model_id: self.model_id.clone(),
            text: excerpt(text),
        })
    }
}

impl Embedder for E5MistralEmbedder {
    fn dim(&self) -> usize {
        self.dim
    }

    fn model_id(&self) -> &str {
        &self.model_id
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        let ids = self.encode(text)?;
        let pooled = self.forward(&[&ids])?.pop();
        let pooled = pooled.ok_or_else(|| LanguageError::CountMismatch {
            model_id: self.model_id.clone(),
            expected: 1,
            got: 0,
        })?;
        self.finish(pooled, text)
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        let encoded = texts
            .iter()
            .map(|text| self.encode(text))
            .collect::<Result<Vec<_>, _>>()?;
        let mut order: Vec<usize> = (0..texts.len()).collect();
        order.sort_by_key(|&i| encoded[i].len());
        let mut out = vec![Vec::new(); texts.len()];
        for chunk in order.chunks(self.max_batch) {
            let rows: Vec<&Vec<u32>> = chunk.iter().map(|&i| &encoded[i]).collect();
            for (&i, pooled) in chunk.iter().zip(self.forward(&rows)?) {
                out[i] = self.finish(pooled, texts[i])?;
            }
        }
        Ok(out)
    }
}

/// Serves candle's Mistral (built with `vocab_size = hidden`) from a decoder checkpoint: the
/// head is the identity, the embedding table a never-read placeholder (a broadcast zero, no
/// memory), everything else the checkpoint's tensor of the same name without `model.`.
struct HeadlessBackend {
    decoder: VarBuilder<'static>,
    hidden: usize,
}

impl HeadlessBackend {
    const HEAD: &'static str = "lm_head.weight";
    const EMBED: &'static str = "model.embed_tokens.weight";

    fn decoder_name(name: &str) -> &str {
        name.strip_prefix("model.").unwrap_or(name)
    }
}

impl SimpleBackend for HeadlessBackend {
    fn get(
        &self,
        shape: Shape,
        name: &str,
        init: Init,
        dtype: DType,
        dev: &Device,
    ) -> candle_core::Result<Tensor> {
        match name {
            Self::HEAD => Tensor::eye(self.hidden, dtype, dev),
            Self::EMBED => Tensor::zeros((), dtype, dev)?.broadcast_as(shape),
            _ => self
                .decoder
                .get_with_hints_dtype(shape, Self::decoder_name(name), init, dtype),
        }
    }

    fn get_unchecked(&self, name: &str, dtype: DType, dev: &Device) -> candle_core::Result<Tensor> {
        match name {
            Self::HEAD | Self::EMBED => self.get(
                Shape::from((self.hidden, self.hidden)),
                name,
                Init::Const(0.0),
                dtype,
                dev,
            ),
            _ => self
                .decoder
                .get_unchecked_dtype(Self::decoder_name(name), dtype),
        }
    }

    fn contains_tensor(&self, name: &str) -> bool {
        matches!(name, Self::HEAD | Self::EMBED)
            || self.decoder.contains_tensor(Self::decoder_name(name))
    }
}

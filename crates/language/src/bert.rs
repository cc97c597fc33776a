//! Sentence embeddings from BERT-family encoders (all-MiniLM-L6-v2 by default), matching
//! sentence-transformers: tokenize without padding, truncate to the model's maximum length, run
//! the encoder, pool over the attention mask, L2-normalise.
//!
//! Shapes: token ids `(batch, tokens)` u32, encoder output `(batch, tokens, hidden)` f32,
//! embeddings `(batch, hidden)`, each of unit L2 norm. `hidden` is 384 for all-MiniLM-L6-v2.
//! The order-aware [`Pooling::MeanAndHalfDifference`] gives `(batch, 2 * hidden)` instead.
//!
//! The `tokenizer.json` of all-MiniLM-L6-v2 asks to pad every input to 128 tokens; that padding is
//! switched off. A batch is sorted by token count and cut into chunks of at most
//! [`BertOptions::max_batch`] texts.
//!
//! Two engines run the encoder ([`BertEngine`]): candle-transformers' `BertModel` on any candle
//! device, where each chunk is padded to its longest member and the padding is masked out of
//! the attention and of the pooling; and, on the CPU by default, this crate's native forward pass
//! (`native_bert`), which never pads and is several times faster for short commands. Either way
//! a text embeds to the same vector alone or in any batch (bit for bit with the native engine,
//! up to float rounding of about 1e-7 with candle's), and both agree with PyTorch to a cosine
//! above 0.9999.

use candle_core::{D, DType, Device, Tensor};
use candle_transformers::models::bert::{BertModel, Config};
use tokenizers::{
    PostProcessor, Tokenizer, TruncationDirection, TruncationParams, TruncationStrategy,
};

use crate::error::excerpt;
use crate::native_bert::NativeBert;
use crate::source::{ModelDir, POOLING_CONFIG, SENTENCE_BERT_CONFIG, read_json};
use crate::{Embedder, LanguageError, l2_normalised};

/// How token vectors become one sentence vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pooling {
    /// The mean over the tokens the attention mask keeps (all-MiniLM-L6-v2 and most
    /// sentence-transformers models).
    Mean,
    /// The vector of the first (`[CLS]`) token (e.g. the BGE models).
    Cls,
    /// Order-aware (not a sentence-transformers mode): two blocks of `hidden`, the mean over
    /// all tokens and the difference of the means over the first and the second half of the
    /// tokens (the middle token of an odd count in both), each of unit norm and scaled by
    /// 1/sqrt(2), so the whole is of unit norm and `2 * hidden` long. Mean pooling all but
    /// loses which part of a sentence a word is in: all-MiniLM-L6-v2 embeds "go forward for 3
    /// seconds then turn left for 2 seconds" and its swap "... for 2 seconds then ... for 3
    /// seconds" at a cosine of 0.9997, and their difference blocks at 0.923 (as far apart as
    /// "go forward for 3 seconds" and "... for 2 seconds" under mean pooling, 0.938). Chosen
    /// with [`BertOptions::pooling`].
    MeanAndHalfDifference,
}

impl Pooling {
    /// The pooling a model id names: [`Pooling::MeanAndHalfDifference`] for a [`BertEmbedder`] that
    /// pools so (its id ends in [`Pooling::ORDER_AWARE_ID_SUFFIX`]), `None` for every other
    /// id (the model's own pooling, as the model ids of older weights record it).
    pub fn in_model_id(model_id: &str) -> Option<Self> {
        model_id
            .ends_with(Self::ORDER_AWARE_ID_SUFFIX)
            .then_some(Self::MeanAndHalfDifference)
    }

    /// What a [`BertEmbedder`] with [`Pooling::MeanAndHalfDifference`] appends to its model id.
    pub const ORDER_AWARE_ID_SUFFIX: &'static str = " pooling=MeanAndHalfDifference";

    /// The embedding of the model's own mean pooling inside an order-aware one
    /// ([`Pooling::MeanAndHalfDifference`]): its first half, scaled back to unit norm. It
    /// equals, up to float rounding, what a [`Pooling::Mean`] embedder of the same model gives
    /// (the id [`Embedder::mean_block_model_id`] names), so that a consumer trained on that
    /// one (the interruption detector) reads order-aware embeddings.
    pub fn mean_block(order_aware: &[f32]) -> Vec<f32> {
        let scale = std::f32::consts::SQRT_2;
        order_aware[..order_aware.len() / 2]
            .iter()
            .map(|x| x * scale)
            .collect()
    }

    /// Vectors of `hidden` in one embedding.
    fn blocks(self) -> usize {
        match self {
            Self::Mean | Self::Cls => 1,
            Self::MeanAndHalfDifference => 2,
        }
    }

    /// `pooled` (of length a multiple of [`Pooling::blocks`]) with each block scaled to unit
    /// norm and then by 1/sqrt(blocks), so the whole is of unit norm; `None` if it is not finite.
    pub(crate) fn normalised(self, pooled: Vec<f32>) -> Option<Vec<f32>> {
        let blocks = self.blocks();
        if blocks == 1 {
            return l2_normalised(pooled);
        }
        let scale = 1.0 / (blocks as f32).sqrt();
        let mut out = Vec::with_capacity(pooled.len());
        for block in pooled.chunks_exact((pooled.len() / blocks).max(1)) {
            let block = l2_normalised(block.to_vec())?;
            out.extend(block.iter().map(|x| x * scale));
        }
        Some(out)
    }

    /// Pools one text's token states (`tokens * hidden`, row-major), un-normalised.
    fn pool(self, rows: &[f32], hidden: usize) -> Vec<f32> {
        let mean = |rows: &[f32]| {
            let mut pooled = vec![0f32; hidden];
            let count = rows.len() / hidden;
            for row in rows.chunks_exact(hidden) {
                for (p, v) in pooled.iter_mut().zip(row) {
                    *p += v;
                }
            }
            pooled.iter_mut().for_each(|p| *p /= count as f32);
            pooled
        };
        match self {
            Self::Cls => rows[..hidden].to_vec(),
            Self::Mean => mean(rows),
            Self::MeanAndHalfDifference => {
                let tokens = rows.len() / hidden;
                let first = mean(&rows[..tokens.div_ceil(2) * hidden]);
                let second = mean(&rows[tokens / 2 * hidden..]);
                let mut pooled = mean(rows);
                pooled.extend(first.iter().zip(&second).map(|(a, b)| a - b));
                pooled
            }
        }
    }
}

/// Which implementation runs the BERT encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BertEngine {
    /// [`BertEngine::Native`] on a CPU with AVX-512 or AVX2 + FMA, [`BertEngine::Candle`]
    /// otherwise (other devices, other CPUs).
    #[default]
    Auto,
    /// candle-transformers' `BertModel`, on any candle device.
    Candle,
    /// This crate's CPU forward pass (CPU only), f32 weights. On a CPU without AVX-512 or
    /// AVX2 + FMA it runs a portable loop, slower than [`BertEngine::Candle`].
    Native,
    /// This crate's CPU forward pass with the linear weights rounded to f16 (half the memory
    /// traffic; cosine to the f32 result above 0.99999). Opt-in: not exact.
    NativeF16,
}

/// Options of [`BertEmbedder::load`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BertOptions {
    /// Longest input in tokens, special tokens included; longer inputs are truncated. `None`
    /// takes `max_seq_length` of `sentence_bert_config.json` (256 for all-MiniLM-L6-v2) or
    /// else the model's `max_position_embeddings`.
    pub max_tokens: Option<usize>,
    /// Most texts run through the encoder at once by [`Embedder::embed_batch`].
    pub max_batch: usize,
    /// The implementation of the encoder.
    pub engine: BertEngine,
    /// The pooling; `None` takes the model's own (`1_Pooling/config.json`, mean without it).
    pub pooling: Option<Pooling>,
}

impl Default for BertOptions {
    fn default() -> Self {
        Self {
            max_tokens: None,
            max_batch: 32,
            engine: BertEngine::Auto,
            pooling: None,
        }
    }
}

/// The encoder, by engine.
enum Encoder {
    Candle(BertModel),
    Native {
        model: NativeBert,
        /// Whether the linear weights were rounded to f16.
        f16: bool,
    },
}

/// A BERT-family sentence embedder (see the module docs).
pub struct BertEmbedder {
    encoder: Encoder,
    tokenizer: Tokenizer,
    pooling: Pooling,
    max_tokens: usize,
    max_batch: usize,
    pad_id: u32,
    /// The encoder's width.
    hidden: usize,
    /// The embedding's length: `hidden` times the pooling's blocks.
    dim: usize,
    model_id: String,
    /// With order-aware pooling, the id of the same model with mean pooling (see
    /// [`Pooling::mean_block`]).
    mean_block_model_id: Option<String>,
    device: Device,
}

impl std::fmt::Debug for BertEmbedder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BertEmbedder")
            .field("model_id", &self.model_id)
            .field("dim", &self.dim)
            .field("pooling", &self.pooling)
            .field("max_tokens", &self.max_tokens)
            .field("engine", &self.engine())
            .finish_non_exhaustive()
    }
}

impl BertEmbedder {
    /// Loads a BERT-family model directory (`config.json` with `"model_type": "bert"`) in F32
    /// on `device`.
    ///
    /// # Errors
    /// [`LanguageError::UnsupportedModel`] for another architecture or pooling mode,
    /// [`LanguageError::InvalidOption`] for a bad option, and file or weight errors.
    pub fn load(
        dir: &ModelDir,
        options: &BertOptions,
        device: &Device,
    ) -> Result<Self, LanguageError> {
        let model_type = dir.model_type()?;
        if model_type != "bert" {
            return Err(LanguageError::UnsupportedModel {
                model: dir.name.clone(),
                message: format!(
                    "config.json has model_type {model_type:?}; the sentence embedder runs \
                     BERT-family models (model_type \"bert\"), e.g. \
                     sentence-transformers/all-MiniLM-L6-v2"
                ),
            });
        }
        let config: Config = read_json(&dir.config, "BERT config.json")?;
        let pooling = match options.pooling {
            Some(pooling) => pooling,
            None => read_pooling(dir)?,
        };
        let max_tokens = match options.max_tokens {
            Some(max) => max,
            None => read_max_seq_length(dir)?.unwrap_or(config.max_position_embeddings),
        };
        if options.max_batch == 0 {
            return Err(LanguageError::InvalidOption {
                option: "max_batch",
                value: "0".to_owned(),
                expected: "at least 1".to_owned(),
            });
        }
        let pad_id =
            u32::try_from(config.pad_token_id).map_err(|_| LanguageError::BadModelFile {
                path: dir.config.clone(),
                what: "BERT config.json",
                message: format!("pad_token_id {} is not a token id", config.pad_token_id),
            })?;
        let tokenizer = load_tokenizer(dir, max_tokens, config.max_position_embeddings)?;
        let vocab = tokenizer.get_vocab_size(true);
        if vocab > config.vocab_size {
            return Err(LanguageError::BadModelFile {
                path: dir.tokenizer.clone(),
                what: "tokenizer.json of this model",
                message: format!(
                    "it has {vocab} tokens but config.json only {}; the tokenizer belongs to \
                     another model",
                    config.vocab_size
                ),
            });
        }
        let native = match options.engine {
            BertEngine::Auto => device.is_cpu() && ilc_kernels::simd_available(),
            BertEngine::Candle => false,
            BertEngine::Native | BertEngine::NativeF16 if device.is_cpu() => true,
            BertEngine::Native | BertEngine::NativeF16 => {
                return Err(LanguageError::InvalidOption {
                    option: "engine",
                    value: format!("{:?} on {device:?}", options.engine),
                    expected: "Native only on Device::Cpu; Candle or Auto elsewhere".to_owned(),
                });
            }
        };
        let vb = dir.var_builder(DType::F32, device)?;
        let context = format!(
            "cannot build BERT from the weights in {} (are they a BERT checkpoint matching \
             config.json?)",
            dir.dir.display()
        );
        let encoder = if native {
            let f16 = options.engine == BertEngine::NativeF16;
            let model =
                NativeBert::load(vb, &config, f16).map_err(LanguageError::candle(context))?;
            Encoder::Native { model, f16 }
        } else {
            Encoder::Candle(BertModel::load(vb, &config).map_err(LanguageError::candle(context))?)
        };
        // f16 weights change the output (slightly): such embeddings get their own id.
        let precision = if options.engine == BertEngine::NativeF16 && native {
            " weights=f16"
        } else {
            ""
        };
        let id_of = |pooling: Pooling| {
            dir.model_id(&format!(
                "bert pooling={pooling:?} max_tokens={max_tokens}{precision}"
            ))
        };
        let mut model_id = id_of(pooling)?;
        let mut mean_block_model_id = None;
        if pooling == Pooling::MeanAndHalfDifference {
            model_id.push_str(Pooling::ORDER_AWARE_ID_SUFFIX);
            mean_block_model_id = Some(id_of(Pooling::Mean)?);
        }
        Ok(Self {
            encoder,
            tokenizer,
            pooling,
            max_tokens,
            max_batch: options.max_batch,
            pad_id,
            hidden: config.hidden_size,
            dim: config.hidden_size * pooling.blocks(),
            model_id,
            mean_block_model_id,
            device: device.clone(),
        })
    }

    /// The pooling mode in use.
    pub fn pooling(&self) -> Pooling {
        self.pooling
    }

    /// The longest input in tokens (special tokens included); longer inputs are truncated.
    pub fn max_tokens(&self) -> usize {
        self.max_tokens
    }

    /// The engine in use (never [`BertEngine::Auto`]).
    pub fn engine(&self) -> BertEngine {
        match self.encoder {
            Encoder::Candle(_) => BertEngine::Candle,
            Encoder::Native { f16: false, .. } => BertEngine::Native,
            Encoder::Native { f16: true, .. } => BertEngine::NativeF16,
        }
    }

    /// Token ids and token type ids of one text, truncated.
    fn encode(&self, text: &str) -> Result<(Vec<u32>, Vec<u32>), LanguageError> {
        let encoding =
            self.tokenizer
                .encode_fast(text, true)
                .map_err(|err| LanguageError::Tokenize {
                    text: excerpt(text),
                    message: err.to_string(),
                })?;
        if encoding.get_ids().is_empty() {
            return Err(LanguageError::Tokenize {
                text: excerpt(text),
                message: "the tokenizer produced no tokens (it adds no special tokens)".to_owned(),
            });
        }
        Ok((
            encoding.get_ids().to_vec(),
            encoding.get_type_ids().to_vec(),
        ))
    }

    /// Runs one chunk of encoded texts; returns their pooled, un-normalised vectors.
    fn forward(&self, encoded: &[&(Vec<u32>, Vec<u32>)]) -> Result<Vec<Vec<f32>>, LanguageError> {
        match &self.encoder {
            Encoder::Candle(model) => self.forward_candle(model, encoded),
            Encoder::Native { model, .. } => self.forward_native(model, encoded),
        }
    }

    fn forward_native(
        &self,
        model: &NativeBert,
        encoded: &[&(Vec<u32>, Vec<u32>)],
    ) -> Result<Vec<Vec<f32>>, LanguageError> {
        let tokens: Vec<_> = encoded
            .iter()
            .map(|(ids, types)| (ids.as_slice(), types.as_slice()))
            .collect();
        let states = model
            .forward(&tokens)
            .map_err(|message| LanguageError::UnsupportedModel {
                model: self.model_id.clone(),
                message: format!("{message}; the tokenizer does not match the model"),
            })?;
        Ok(states
            .iter()
            .map(|rows| self.pooling.pool(rows, self.hidden))
            .collect())
    }

    /// Runs one padded chunk through candle: `encoded[i]` are the ids of row `i`.
    fn forward_candle(
        &self,
        model: &BertModel,
        encoded: &[&(Vec<u32>, Vec<u32>)],
    ) -> Result<Vec<Vec<f32>>, LanguageError> {
        let rows = encoded.len();
        let tokens = encoded.iter().map(|(ids, _)| ids.len()).max().unwrap_or(0);
        let mut ids = Vec::with_capacity(rows * tokens);
        let mut type_ids = Vec::with_capacity(rows * tokens);
        let mut mask = Vec::with_capacity(rows * tokens);
        for (row_ids, row_types) in encoded {
            let pad = tokens - row_ids.len();
            ids.extend_from_slice(row_ids);
            ids.extend(std::iter::repeat_n(self.pad_id, pad));
            type_ids.extend_from_slice(row_types);
            type_ids.extend(std::iter::repeat_n(0, pad));
            mask.extend(std::iter::repeat_n(1u32, row_ids.len()));
            mask.extend(std::iter::repeat_n(0u32, pad));
        }
        let padded = mask.len() != mask.iter().filter(|&&m| m == 1).count();
        let run = || -> candle_core::Result<Vec<Vec<f32>>> {
            let ids = Tensor::from_vec(ids, (rows, tokens), &self.device)?;
            let type_ids = Tensor::from_vec(type_ids, (rows, tokens), &self.device)?;
            let mask = Tensor::from_vec(mask, (rows, tokens), &self.device)?;
            // Without padding the mask is all ones: let BERT skip building it.
            let hidden = model.forward(&ids, &type_ids, padded.then_some(&mask))?;
            let pooled = match self.pooling {
                Pooling::Cls => hidden.narrow(1, 0, 1)?.squeeze(1)?,
                Pooling::Mean if !padded => hidden.mean(1)?,
                Pooling::Mean => {
                    let mask = mask.to_dtype(DType::F32)?.unsqueeze(D::Minus1)?;
                    let summed = hidden.broadcast_mul(&mask)?.sum(1)?;
                    summed.broadcast_div(&mask.sum(1)?)?
                }
                Pooling::MeanAndHalfDifference => {
                    // Each row's own tokens, pooled as the native engine pools them.
                    return Ok(hidden
                        .to_vec3::<f32>()?
                        .iter()
                        .zip(encoded)
                        .map(|(states, (row_ids, _))| {
                            self.pooling
                                .pool(&states[..row_ids.len()].concat(), self.hidden)
                        })
                        .collect());
                }
            };
            pooled.to_vec2::<f32>()
        };
        run().map_err(LanguageError::candle(format!(
            "BERT forward pass of {rows} text(s) of {tokens} tokens failed"
        )))
    }

    /// Normalises a pooled row block by block (see [`Pooling`]), checking that it is finite.
    fn finish(&self, pooled: Vec<f32>, text: &str) -> Result<Vec<f32>, LanguageError> {
        let non_finite = || LanguageError::NonFinite {
            model_id: self.model_id.clone(),
            text: excerpt(text),
        };
        self.pooling.normalised(pooled).ok_or_else(non_finite)
    }
}

impl Embedder for BertEmbedder {
    fn dim(&self) -> usize {
        self.dim
    }

    fn model_id(&self) -> &str {
        &self.model_id
    }

    fn mean_block_model_id(&self) -> Option<&str> {
        self.mean_block_model_id.as_deref()
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        let encoded = self.encode(text)?;
        let pooled = self.forward(&[&encoded])?.pop();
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
        // Similar lengths together, so that chunks carry little padding.
        let mut order: Vec<usize> = (0..texts.len()).collect();
        order.sort_by_key(|&i| encoded[i].0.len());
        let mut out = vec![Vec::new(); texts.len()];
        for chunk in order.chunks(self.max_batch) {
            let rows: Vec<_> = chunk.iter().map(|&i| &encoded[i]).collect();
            for (&i, pooled) in chunk.iter().zip(self.forward(&rows)?) {
                out[i] = self.finish(pooled, texts[i])?;
            }
        }
        Ok(out)
    }
}

/// The tokenizer with padding off and truncation at `max_tokens` (special tokens included).
pub(crate) fn load_tokenizer(
    dir: &ModelDir,
    max_tokens: usize,
    max_positions: usize,
) -> Result<Tokenizer, LanguageError> {
    let mut tokenizer =
        Tokenizer::from_file(&dir.tokenizer).map_err(|err| LanguageError::BadModelFile {
            path: dir.tokenizer.clone(),
            what: "tokenizer.json",
            message: err.to_string(),
        })?;
    let special = tokenizer
        .get_post_processor()
        .map_or(0, |processor| processor.added_tokens(false));
    if max_tokens <= special || max_tokens > max_positions {
        return Err(LanguageError::InvalidOption {
            option: "max_tokens",
            value: max_tokens.to_string(),
            expected: format!(
                "more than the {special} special tokens and at most the model's {max_positions} \
                 positions"
            ),
        });
    }
    tokenizer.with_padding(None);
    tokenizer
        .with_truncation(Some(TruncationParams {
            max_length: max_tokens,
            strategy: TruncationStrategy::LongestFirst,
            stride: 0,
            direction: TruncationDirection::Right,
        }))
        .map_err(|err| LanguageError::BadModelFile {
            path: dir.tokenizer.clone(),
            what: "tokenizer.json accepting truncation",
            message: err.to_string(),
        })?;
    Ok(tokenizer)
}

/// `max_seq_length` of `sentence_bert_config.json`, if the file exists.
fn read_max_seq_length(dir: &ModelDir) -> Result<Option<usize>, LanguageError> {
    #[derive(serde::Deserialize)]
    struct SentenceBertConfig {
        max_seq_length: usize,
    }
    dir.optional(SENTENCE_BERT_CONFIG)
        .map(|path| {
            read_json::<SentenceBertConfig>(&path, "sentence_bert_config.json")
                .map(|config| config.max_seq_length)
        })
        .transpose()
}

/// The pooling mode of `1_Pooling/config.json`, [`Pooling::Mean`] if the file is absent.
fn read_pooling(dir: &ModelDir) -> Result<Pooling, LanguageError> {
    #[derive(serde::Deserialize)]
    struct PoolingConfig {
        #[serde(default)]
        pooling_mode_cls_token: bool,
        #[serde(default)]
        pooling_mode_mean_tokens: bool,
        #[serde(default)]
        pooling_mode_max_tokens: bool,
        #[serde(default)]
        pooling_mode_mean_sqrt_len_tokens: bool,
        #[serde(default)]
        pooling_mode_weightedmean_tokens: bool,
        #[serde(default)]
        pooling_mode_lasttoken: bool,
    }
    let Some(path) = dir.optional(POOLING_CONFIG) else {
        return Ok(Pooling::Mean);
    };
    let config: PoolingConfig = read_json(&path, "sentence-transformers pooling config")?;
    let others = config.pooling_mode_max_tokens
        || config.pooling_mode_mean_sqrt_len_tokens
        || config.pooling_mode_weightedmean_tokens
        || config.pooling_mode_lasttoken;
    match (
        config.pooling_mode_mean_tokens,
        config.pooling_mode_cls_token,
        others,
    ) {
        (true, false, false) => Ok(Pooling::Mean),
        (false, true, false) => Ok(Pooling::Cls),
        _ => Err(LanguageError::UnsupportedModel {
            model: dir.name.clone(),
            message: format!(
                "{} asks for a pooling mode other than exactly one of mean or CLS; pick a model \
                 with mean or CLS pooling",
                path.display()
            ),
        }),
    }
}

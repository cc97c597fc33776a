//! The behavior transformer of the paper.
//!
//! Token `i` (one per 50 Hz tick since the command) is the concatenation
//! `[128-d sinusoidal position of i | E_emb(language embedding) | E_state(robot state at i)]`
//! (384-d), the encoders being MLPs `[in, 256, 128]` with ReLU. Three pre-norm transformer layers
//! (8 heads of 48, feed-forward 1024, causal attention) read the tokens; four linear heads give,
//! per tick, logits for the x-velocity (4 classes), y-velocity (3), turn-rate (3) and the stop
//! flag (2). Context 300 ticks. [`BehaviorConfig::position_code`] can zero the position part
//! and [`BehaviorConfig::layer_norm`] can drop every layer norm (ablations). The layer norms
//! and the attention's softmax are differentiable under training (candle-nn's fused kernels,
//! which record no backward op, run only at inference; until session 12 they silently kept
//! every weight below the final norm, and the queries and keys, from training: see the
//! README).
//!
//! [`BehaviorSession`] runs it incrementally at 50 Hz with a key/value cache: one new token per
//! tick. Beyond the context it slides: the oldest cached token is dropped and new tokens keep the
//! last position index (299), so a tick never costs more than 300 cached positions. A model
//! with [`BehaviorConfig::attention_ticks`] set slides its cache at that span instead, its
//! positions still counting the ticks since the command. With an attention span of one tick a
//! token attends only to itself, so each layer runs on the token's own value and the queries,
//! keys and softmax are skipped (in training too; they would get no gradient).
//!
//! [`BehaviorTransformer::rounded`] gives the same network for inference with every weight
//! matrix in f32, f16 or 8-bit integers, run by `ilc-kernels`' few-row kernel: the batch-1 step
//! is bound by streaming the weights, so f16 halves the bytes a tick reads and int8 quarters
//! them.
//!
//! [`BehaviorLanes`] does the same for many robots stepped together (one token per robot per
//! tick, each robot with its own command and history): every weight is read once per tick for
//! all of them, which is what makes large evaluations fast on a CPU whose batch-1 step is bound
//! by streaming the weights.

use candle_core::{D, DType, Device, IndexOp, Module, Tensor};
use candle_nn::{LayerNorm, Linear, VarBuilder};
use serde::{Deserialize, Serialize};

pub use ilc_kernels::Precision;

use crate::grammar::CONTEXT_TICKS;

/// Sizes of a behavior transformer; saved beside its weights. A field this version does not
/// know is an error, not ignored: weights from a later version (an instruction adapter, say)
/// must not run as a different network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehaviorConfig {
    /// Size of the language embedding (384 for all-MiniLM-L6-v2, 4096 for e5-mistral).
    pub embedding_dim: usize,
    /// The embedder the weights were trained with (model id).
    pub embedder_id: String,
    /// Size of the robot-state vector per tick.
    pub state_dim: usize,
    /// Size of each of the three token parts (position, language, state). Default 128.
    pub part_dim: usize,
    /// Hidden size of both encoder MLPs. Default 256.
    pub encoder_hidden: usize,
    /// Transformer layers. Default 3.
    pub layers: usize,
    /// Attention heads. Default 8.
    pub heads: usize,
    /// Feed-forward size. Default 1024.
    pub feed_forward: usize,
    /// Context in ticks. Default 300.
    pub context: usize,
    /// `None` (the paper's, and every file written before this field): each tick attends to
    /// every tick since the command (up to the context). `Some(w)`: to the last `w` ticks only,
    /// in training and at 50 Hz alike; such a model is trained on random windows of `w` ticks
    /// (see [`crate::training::BehaviorTrainer`]).
    #[serde(default)]
    pub attention_ticks: Option<usize>,
    /// `true` (the paper's, and every file written before this field): the position part of
    /// each token holds the sinusoidal code of the tick's index since the command. `false`:
    /// zeros, an ablation in which the state's own clock (seconds since the command) is the
    /// only time the network reads.
    #[serde(default = "enabled")]
    pub position_code: bool,
    /// `true` (the paper's, and every file written before this field): pre-norm layers, each
    /// block's attention and feed-forward reading a layer-normalised token, and a final norm
    /// before the heads. `false`: no layer norm anywhere.
    #[serde(default = "enabled")]
    pub layer_norm: bool,
    /// 0 (the paper's, and every file written before this field): the standardised embedding
    /// enters the instruction encoder as it is. `h > 0`: first through the instruction
    /// adapter, a residual MLP [h] of the embedding's own size (`e + mlp(e)`), which
    /// [`crate::distillation`] adds to a trained transformer (its output layer starting at zero,
    /// so the transformer is unchanged until the adapter learns) to give the encoder the
    /// capacity to read wide paraphrases.
    #[serde(default)]
    pub embedding_adapter: usize,
    /// 1 (the paper's, and every file written before this field): one instruction encoder.
    /// `k > 1`: an ensemble of `k` instruction encoders (each with its own adapter when
    /// `embedding_adapter > 0`) whose language parts are averaged; [`crate::ensemble`] joins
    /// students distilled from one teacher with different seeds, which differ in nothing else.
    /// Member 0's tensors keep the single encoder's names, member `j`'s are prefixed
    /// `instruction{j}.`.
    #[serde(default = "one")]
    pub instruction_encoders: usize,
}

fn enabled() -> bool {
    true
}

fn one() -> usize {
    1
}

impl BehaviorConfig {
    /// The paper's sizes for an embedder of `embedding_dim` and a state of `state_dim`.
    pub fn paper(embedding_dim: usize, embedder_id: &str, state_dim: usize) -> Self {
        Self {
            embedding_dim,
            embedder_id: embedder_id.to_string(),
            state_dim,
            part_dim: 128,
            encoder_hidden: 256,
            layers: 3,
            heads: 8,
            feed_forward: 1024,
            context: CONTEXT_TICKS as usize,
            attention_ticks: None,
            position_code: true,
            layer_norm: true,
            embedding_adapter: 0,
            instruction_encoders: 1,
        }
    }

    /// How many ticks (the current one included) a tick attends to.
    pub fn attention_span(&self) -> usize {
        self.attention_ticks
            .map_or(self.context, |w| w.clamp(1, self.context))
    }

    /// Token size: three parts.
    pub fn model_dim(&self) -> usize {
        3 * self.part_dim
    }
}

/// Per-tick logits of the four heads, each `[batch, ticks, classes]`.
pub struct HeadLogits {
    /// x-velocity, 4 classes.
    pub x: Tensor,
    /// y-velocity, 3 classes.
    pub y: Tensor,
    /// turn-rate, 3 classes.
    pub turn: Tensor,
    /// stop flag, 2 classes (index 1 = finished).
    pub stop: Tensor,
}

/// Number of classes of each head, in [`HeadLogits`] order.
pub const HEAD_CLASSES: [usize; 4] = [4, 3, 3, 2];

/// A linear map `y = x W^T + b` (`W` `[out, in]`): trainable in candle, or with `W` held in a
/// [`Precision`] and run by [`ilc_kernels`]' few-row kernel, which reads every weight once per
/// call (inference only, see [`BehaviorTransformer::rounded`]).
#[derive(Clone)]
enum Projection {
    Trainable(Linear),
    Rounded(ilc_kernels::Linear),
}

fn kernel_error(error: ilc_kernels::ShapeError) -> candle_core::Error {
    candle_core::Error::Msg(error.to_string())
}

impl Projection {
    fn new(input: usize, output: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(Self::Trainable(candle_nn::linear(input, output, vb)?))
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        match self {
            Self::Trainable(linear) => linear.forward(x),
            Self::Rounded(linear) => {
                let y = linear
                    .apply(&x.flatten_all()?.to_vec1::<f32>()?)
                    .map_err(kernel_error)?;
                let mut dims = x.dims().to_vec();
                if let Some(last) = dims.last_mut() {
                    *last = linear.outputs();
                }
                Tensor::from_vec(y, dims, x.device())
            }
        }
    }

    /// Outputs `start..start + len` of a trainable map, sharing its weights' storage (so
    /// training updates reach both).
    fn outputs(&self, start: usize, len: usize) -> candle_core::Result<Self> {
        match self {
            Self::Trainable(linear) => Ok(Self::Trainable(Linear::new(
                linear.weight().narrow(0, start, len)?,
                linear.bias().map(|b| b.narrow(0, start, len)).transpose()?,
            ))),
            Self::Rounded(_) => Err(candle_core::Error::Msg(
                "a rounded projection cannot be split".into(),
            )),
        }
    }

    /// The map for the few-row kernel with its weight in `precision`.
    fn rounded(&self, precision: Precision) -> candle_core::Result<Self> {
        let Self::Trainable(linear) = self else {
            return Err(candle_core::Error::Msg(
                "the weights are rounded already: round the trained network".into(),
            ));
        };
        let (outputs, inputs) = linear.weight().dims2()?;
        Ok(Self::Rounded(
            ilc_kernels::Linear::new(
                linear.weight().flatten_all()?.to_vec1::<f32>()?,
                linear.bias().map(Tensor::to_vec1::<f32>).transpose()?,
                outputs,
                inputs,
                precision,
            )
            .map_err(kernel_error)?,
        ))
    }
}

#[derive(Clone)]
struct Mlp {
    first: Projection,
    second: Projection,
}

impl Mlp {
    fn new(
        input: usize,
        hidden: usize,
        output: usize,
        vb: VarBuilder,
    ) -> candle_core::Result<Self> {
        Ok(Self {
            first: Projection::new(input, hidden, vb.pp("0"))?,
            second: Projection::new(hidden, output, vb.pp("1"))?,
        })
    }

    fn rounded(&self, precision: Precision) -> candle_core::Result<Self> {
        Ok(Self {
            first: self.first.rounded(precision)?,
            second: self.second.rounded(precision)?,
        })
    }
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        self.second.forward(&self.first.forward(x)?.relu()?)
    }
}

/// The layer norms' epsilon.
const LAYER_NORM_EPS: f64 = 1e-5;

/// Softmax over the last dimension. candle-nn's fused `softmax_last_dim` records no backward
/// op (queries and keys would never learn), so where a gradient can flow the softmax is
/// composed of differentiable ops; at inference the fused kernel runs.
fn softmax_last_dim(scores: &Tensor) -> candle_core::Result<Tensor> {
    if scores.track_op() {
        candle_nn::ops::softmax(scores, D::Minus1)
    } else {
        candle_nn::ops::softmax_last_dim(scores)
    }
}

/// A layer norm over the token, or (with [`BehaviorConfig::layer_norm`] off) the identity.
#[derive(Clone)]
struct Norm(Option<LayerNorm>);

impl Norm {
    fn new(cfg: &BehaviorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(Self(if cfg.layer_norm {
            Some(candle_nn::layer_norm(cfg.model_dim(), LAYER_NORM_EPS, vb)?)
        } else {
            None
        }))
    }

    /// candle-nn's `LayerNorm::forward` takes a fused kernel for contiguous inputs that
    /// records no backward op: under training it would silently cut the gradient to
    /// everything below the norm (its own scale and shift included). So where a gradient can
    /// flow (the input or the norm's weights carry a graph) the norm is composed of
    /// differentiable ops; at inference the fused kernel runs.
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        match &self.0 {
            Some(norm) if x.track_op() || norm.weight().track_op() => {
                let bias = norm
                    .bias()
                    .ok_or_else(|| candle_core::Error::Msg("layer norm without a bias".into()))?;
                candle_nn::ops::layer_norm_slow(x, norm.weight(), bias, LAYER_NORM_EPS as f32)
            }
            Some(norm) => norm.forward(x),
            None => Ok(x.clone()),
        }
    }
}

#[derive(Clone)]
struct Block {
    norm1: Norm,
    qkv: Projection,
    /// The value rows of `qkv`: with an attention span of one tick a token attends only to
    /// itself (softmax weight exactly 1), so its attention output is its value and the
    /// queries and keys need not be computed at inference.
    value: Projection,
    out: Projection,
    norm2: Norm,
    ff1: Projection,
    ff2: Projection,
    heads: usize,
}

impl Block {
    fn new(cfg: &BehaviorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        let d = cfg.model_dim();
        let qkv = Projection::new(d, 3 * d, vb.pp("qkv"))?;
        Ok(Self {
            norm1: Norm::new(cfg, vb.pp("norm1"))?,
            value: qkv.outputs(2 * d, d)?,
            qkv,
            out: Projection::new(d, d, vb.pp("out"))?,
            norm2: Norm::new(cfg, vb.pp("norm2"))?,
            ff1: Projection::new(d, cfg.feed_forward, vb.pp("ff1"))?,
            ff2: Projection::new(cfg.feed_forward, d, vb.pp("ff2"))?,
            heads: cfg.heads,
        })
    }

    /// The block with its projections' weights in `precision`.
    fn rounded(&self, precision: Precision) -> candle_core::Result<Self> {
        Ok(Self {
            norm1: self.norm1.clone(),
            qkv: self.qkv.rounded(precision)?,
            value: self.value.rounded(precision)?,
            out: self.out.rounded(precision)?,
            norm2: self.norm2.clone(),
            ff1: self.ff1.rounded(precision)?,
            ff2: self.ff2.rounded(precision)?,
            heads: self.heads,
        })
    }

    /// The whole layer for a token that attends only to itself (an attention span of one
    /// tick): its attention output is its own value.
    fn self_only(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let value = self.value.forward(&self.norm1.forward(x)?)?;
        self.finish(x, &value)
    }

    /// Splits `[B, T, 3d]` into q, k, v of `[B, heads, T, d/heads]`.
    fn project(&self, x: &Tensor) -> candle_core::Result<(Tensor, Tensor, Tensor)> {
        let (b, t, _) = x.dims3()?;
        let qkv = self.qkv.forward(&self.norm1.forward(x)?)?;
        let d = qkv.dim(2)? / 3;
        let split = |k: usize| {
            qkv.narrow(2, k * d, d)?
                .reshape((b, t, self.heads, d / self.heads))?
                .transpose(1, 2)?
                .contiguous()
        };
        Ok((split(0)?, split(1)?, split(2)?))
    }

    /// Attention of queries over keys/values, `mask` added to the scores when given.
    fn attend(
        &self,
        x: &Tensor,
        q: &Tensor,
        k: &Tensor,
        v: &Tensor,
        mask: Option<&Tensor>,
    ) -> candle_core::Result<Tensor> {
        let (b, t, d) = x.dims3()?;
        let scale = 1.0 / ((d / self.heads) as f64).sqrt();
        let mut scores = q.matmul(&k.t()?)?.affine(scale, 0.0)?;
        if let Some(m) = mask {
            scores = scores.broadcast_add(m)?;
        }
        let weights = softmax_last_dim(&scores)?;
        let mixed = weights.matmul(v)?.transpose(1, 2)?.reshape((b, t, d))?;
        self.finish(x, &mixed)
    }

    /// The rest of the layer after attention: output projection of the heads' mix `mixed`
    /// `[B, T, d]`, residual, feed-forward, residual.
    fn finish(&self, x: &Tensor, mixed: &Tensor) -> candle_core::Result<Tensor> {
        let x = (x + self.out.forward(mixed)?)?;
        let ff = self
            .ff2
            .forward(&self.ff1.forward(&self.norm2.forward(&x)?)?.relu()?)?;
        x + ff
    }
}

/// Whether the tensor named `name` belongs to an instruction encoder (its adapter included):
/// the first encoder's `embedding_encoder.*` and `embedding_adapter.*`, another member's
/// `instruction{j}.*`. The rest is the body the encoders' language parts feed.
pub fn is_instruction_encoder_tensor(name: &str) -> bool {
    let member = name
        .strip_prefix("instruction")
        .and_then(|rest| rest.split_once('.'))
        .is_some_and(|(j, _)| !j.is_empty() && j.bytes().all(|b| b.is_ascii_digit()));
    member || name.starts_with("embedding_encoder.") || name.starts_with("embedding_adapter.")
}

/// One instruction encoder: the standardised embedding `[B, embedding_dim]`, through the
/// residual adapter when there is one, to the language part `[B, part_dim]`.
#[derive(Clone)]
struct InstructionEncoder {
    adapter: Option<Mlp>,
    encoder: Mlp,
}

impl InstructionEncoder {
    fn new(config: &BehaviorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        let e = config.embedding_dim;
        Ok(Self {
            adapter: (config.embedding_adapter > 0)
                .then(|| Mlp::new(e, config.embedding_adapter, e, vb.pp("embedding_adapter")))
                .transpose()?,
            encoder: Mlp::new(
                e,
                config.encoder_hidden,
                config.part_dim,
                vb.pp("embedding_encoder"),
            )?,
        })
    }

    fn rounded(&self, precision: Precision) -> candle_core::Result<Self> {
        Ok(Self {
            adapter: self
                .adapter
                .as_ref()
                .map(|adapter| adapter.rounded(precision))
                .transpose()?,
            encoder: self.encoder.rounded(precision)?,
        })
    }

    fn forward(&self, embedding: &Tensor) -> candle_core::Result<Tensor> {
        match &self.adapter {
            Some(adapter) => self
                .encoder
                .forward(&(embedding + adapter.forward(embedding)?)?),
            None => self.encoder.forward(embedding),
        }
    }
}

/// The behavior transformer.
#[derive(Clone)]
pub struct BehaviorTransformer {
    config: BehaviorConfig,
    /// [`BehaviorConfig::instruction_encoders`] of them (at least one).
    instruction_encoders: Vec<InstructionEncoder>,
    state_encoder: Mlp,
    blocks: Vec<Block>,
    final_norm: Norm,
    heads: [Projection; 4],
    positions: Tensor,
    device: Device,
}

/// The `[len, dim]` sinusoidal position table (Vaswani et al.).
pub fn sinusoidal_positions(
    len: usize,
    dim: usize,
    device: &Device,
) -> candle_core::Result<Tensor> {
    let mut table = vec![0f32; len * dim];
    for pos in 0..len {
        for i in 0..dim / 2 {
            let angle = pos as f64 / 10000f64.powf(2.0 * i as f64 / dim as f64);
            table[pos * dim + 2 * i] = angle.sin() as f32;
            table[pos * dim + 2 * i + 1] = angle.cos() as f32;
        }
    }
    Tensor::from_vec(table, (len, dim), device)
}

/// `[t, t]` additive mask: tick `i` sees ticks `j` with `i - span < j <= i`.
fn causal_mask(t: usize, span: usize, device: &Device) -> candle_core::Result<Tensor> {
    let mask: Vec<f32> = (0..t)
        .flat_map(|i| {
            (0..t).map(move |j| {
                if j > i || i - j >= span {
                    f32::NEG_INFINITY
                } else {
                    0.0
                }
            })
        })
        .collect();
    Tensor::from_vec(mask, (t, t), device)
}

impl BehaviorTransformer {
    /// Builds (or loads through `vb`) a transformer of `config`'s sizes.
    ///
    /// # Errors
    /// candle errors (shape mismatches when loading).
    pub fn new(config: BehaviorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        let p = config.part_dim;
        let d = config.model_dim();
        let blocks = (0..config.layers)
            .map(|k| Block::new(&config, vb.pp(format!("block{k}"))))
            .collect::<candle_core::Result<_>>()?;
        let head = |name: &str, n: usize| Projection::new(d, n, vb.pp(name));
        if config.instruction_encoders == 0 {
            return Err(candle_core::Error::Msg(
                "instruction_encoders is 0: a behavior transformer needs at least one instruction encoder".into(),
            ));
        }
        let instruction_encoders = (0..config.instruction_encoders)
            .map(|j| match j {
                0 => InstructionEncoder::new(&config, vb.clone()),
                j => InstructionEncoder::new(&config, vb.pp(format!("instruction{j}"))),
            })
            .collect::<candle_core::Result<_>>()?;
        Ok(Self {
            instruction_encoders,
            state_encoder: Mlp::new(
                config.state_dim,
                config.encoder_hidden,
                p,
                vb.pp("state_encoder"),
            )?,
            blocks,
            final_norm: Norm::new(&config, vb.pp("final_norm"))?,
            heads: [
                head("head_x", 4)?,
                head("head_y", 3)?,
                head("head_turn", 3)?,
                head("head_stop", 2)?,
            ],
            positions: if config.position_code {
                sinusoidal_positions(config.context, p, vb.device())?
            } else {
                Tensor::zeros((config.context, p), DType::F32, vb.device())?
            },
            device: vb.device().clone(),
            config,
        })
    }

    /// Its sizes.
    pub fn config(&self) -> &BehaviorConfig {
        &self.config
    }

    /// The same network for inference with every weight matrix (the encoders', the layers'
    /// and the heads') in `precision`, run by `ilc-kernels`' few-row kernel, which reads each
    /// weight once per call: [`Precision::F16`] streams half the bytes of a batch-1 step,
    /// [`Precision::Int8`] a quarter. Its logits differ from the trained network's by the
    /// rounding of the weights (none in [`Precision::F32`], where only the order of the sums
    /// changes); it cannot be trained.
    ///
    /// # Errors
    /// candle errors.
    pub fn rounded(&self, precision: Precision) -> candle_core::Result<Self> {
        let [x, y, turn, stop] = &self.heads;
        Ok(Self {
            instruction_encoders: self
                .instruction_encoders
                .iter()
                .map(|encoder| encoder.rounded(precision))
                .collect::<candle_core::Result<_>>()?,
            state_encoder: self.state_encoder.rounded(precision)?,
            blocks: self
                .blocks
                .iter()
                .map(|block| block.rounded(precision))
                .collect::<candle_core::Result<_>>()?,
            heads: [
                x.rounded(precision)?,
                y.rounded(precision)?,
                turn.rounded(precision)?,
                stop.rounded(precision)?,
            ],
            ..self.clone()
        })
    }

    /// The language part of the tokens: `embedding` `[B, embedding_dim]` (standardised) to
    /// `[B, part_dim]`, through the instruction adapter first when there is one; the mean of
    /// the members' parts for an ensemble ([`BehaviorConfig::instruction_encoders`]).
    ///
    /// # Errors
    /// candle shape errors.
    pub fn encode_instruction(&self, embedding: &Tensor) -> candle_core::Result<Tensor> {
        let mut members = self.instruction_encoders.iter();
        let Some(first) = members.next() else {
            return Err(candle_core::Error::Msg(
                "a behavior transformer without an instruction encoder".into(),
            ));
        };
        let mut sum = first.forward(embedding)?;
        for member in members {
            sum = (sum + member.forward(embedding)?)?;
        }
        match self.instruction_encoders.len() {
            1 => Ok(sum),
            k => sum.affine(1.0 / k as f64, 0.0),
        }
    }

    /// Tokens `[B, T, model_dim]` of `states` `[B, T, state_dim]` at position indices
    /// `positions` `[B, T]` (u32, each below the context).
    fn tokens(
        &self,
        encoded_embedding: &Tensor,
        states: &Tensor,
        positions: &Tensor,
    ) -> candle_core::Result<Tensor> {
        let (b, t, _) = states.dims3()?;
        let positions = self
            .positions
            .index_select(&positions.flatten_all()?, 0)?
            .reshape((b, t, self.config.part_dim))?;
        let language =
            encoded_embedding
                .unsqueeze(1)?
                .broadcast_as((b, t, self.config.part_dim))?;
        let state = self.state_encoder.forward(states)?;
        Tensor::cat(&[&positions, &language, &state], D::Minus1)
    }

    fn output(&self, x: &Tensor) -> candle_core::Result<HeadLogits> {
        let x = self.final_norm.forward(x)?;
        Ok(HeadLogits {
            x: self.heads[0].forward(&x)?,
            y: self.heads[1].forward(&x)?,
            turn: self.heads[2].forward(&x)?,
            stop: self.heads[3].forward(&x)?,
        })
    }

    /// Full causal forward for training: `embedding` `[B, embedding_dim]`, `states`
    /// `[B, T, state_dim]` (T <= context, normalised). Returns per-tick logits.
    ///
    /// # Errors
    /// candle shape errors.
    pub fn forward(&self, embedding: &Tensor, states: &Tensor) -> candle_core::Result<HeadLogits> {
        let (b, t, _) = states.dims3()?;
        let positions = Tensor::arange(0u32, t as u32, &self.device)?
            .unsqueeze(0)?
            .broadcast_as((b, t))?;
        self.forward_at(embedding, states, &positions)
    }

    /// Causal forward over windows of demonstrations: row `b` of `states` `[B, T, state_dim]`
    /// holds ticks `positions[b, 0..T]` (`[B, T]` u32, consecutive, each below the context) of
    /// its command, and attends only within the window (and the attention span). Training on
    /// windows of many demonstrations shows more instructions per optimiser step than whole
    /// demonstrations do.
    ///
    /// # Errors
    /// candle shape errors, or a position beyond the context.
    pub fn forward_at(
        &self,
        embedding: &Tensor,
        states: &Tensor,
        positions: &Tensor,
    ) -> candle_core::Result<HeadLogits> {
        self.forward_encoded_at(&self.encode_instruction(embedding)?, states, positions)
    }

    /// [`Self::forward_at`] from the language parts `[B, part_dim]` the instruction encoders
    /// gave ([`Self::encode_instruction`]): e.g. parts computed once per wording while the
    /// encoders are frozen.
    ///
    /// # Errors
    /// candle shape errors, or a position beyond the context.
    pub fn forward_encoded_at(
        &self,
        encoded: &Tensor,
        states: &Tensor,
        positions: &Tensor,
    ) -> candle_core::Result<HeadLogits> {
        let t = states.dim(1)?;
        let mut x = self.tokens(encoded, states, positions)?;
        let span = self.config.attention_span();
        let mask = (span > 1)
            .then(|| causal_mask(t, span, &self.device))
            .transpose()?;
        for block in &self.blocks {
            x = match &mask {
                None => block.self_only(&x)?,
                Some(mask) => {
                    let (q, k, v) = block.project(&x)?;
                    block.attend(&x, &q, &k, &v, Some(mask))?
                }
            };
        }
        self.output(&x)
    }

    /// The language part `[1, part_dim]` of one command's tokens, checking the embedding's size.
    fn encode_one(&self, embedding: &[f32]) -> candle_core::Result<Tensor> {
        if embedding.len() != self.config.embedding_dim {
            return Err(candle_core::Error::Msg(format!(
                "embedding of {} values for a transformer trained on {}-d embeddings ({})",
                embedding.len(),
                self.config.embedding_dim,
                self.config.embedder_id
            )));
        }
        let e = Tensor::from_slice(embedding, (1, embedding.len()), &self.device)?;
        self.encode_instruction(&e)
    }

    /// Starts an incremental session for one command whose embedding is `embedding`
    /// (`embedding_dim` values).
    ///
    /// # Errors
    /// candle errors, or a wrong embedding size.
    pub fn session(&self, embedding: &[f32]) -> candle_core::Result<BehaviorSession<'_>> {
        Ok(BehaviorSession {
            model: self,
            encoded: self.encode_one(embedding)?,
            cache: vec![None; self.blocks.len()],
            ticks: 0,
        })
    }
}

/// Incremental 50 Hz inference for one command: one token per tick through a key/value cache.
pub struct BehaviorSession<'a> {
    model: &'a BehaviorTransformer,
    encoded: Tensor,
    cache: Vec<Option<(Tensor, Tensor)>>,
    ticks: usize,
}

/// The argmax of each head for one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prediction {
    /// Class indices `(x, y, turn)`.
    pub classes: [u8; 3],
    /// Whether the stop flag is predicted.
    pub stop: bool,
}

impl Prediction {
    /// The four heads' classes as the demonstrations record targets: x, y, turn class, stop
    /// flag (0 or 1).
    pub fn head_classes(&self) -> [u8; 4] {
        let [x, y, turn] = self.classes;
        [x, y, turn, u8::from(self.stop)]
    }
}

fn argmax(logits: &Tensor) -> candle_core::Result<u8> {
    Ok(logits.flatten_all()?.argmax(0)?.to_scalar::<u32>()? as u8)
}

/// Dot product in eight independent partial sums (so that it vectorises).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut partial = [0f32; 8];
    let (a_chunks, b_chunks) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = a_chunks
        .remainder()
        .iter()
        .zip(b_chunks.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a_chunks.zip(b_chunks) {
        for i in 0..8 {
            partial[i] += x[i] * y[i];
        }
    }
    partial.iter().sum::<f32>() + tail
}

/// Index of the first largest value of `row`.
fn host_argmax(row: &[f32]) -> u8 {
    let mut best = 0;
    for (i, v) in row.iter().enumerate() {
        if *v > row[best] {
            best = i;
        }
    }
    best as u8
}

impl BehaviorSession<'_> {
    /// Ticks seen since the command.
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// Feeds the state of this tick (`state_dim` normalised values); returns the logits of
    /// this tick, each `[1, 1, classes]`.
    ///
    /// # Errors
    /// candle errors.
    pub fn step_logits(&mut self, state: &[f32]) -> candle_core::Result<HeadLogits> {
        let model = self.model;
        let span = model.config.attention_span();
        let position = self.ticks.min(model.config.context - 1);
        let s = Tensor::from_slice(state, (1, 1, state.len()), &model.device)?;
        let position = Tensor::from_slice(&[position as u32], (1, 1), &model.device)?;
        let mut x = model.tokens(&self.encoded, &s, &position)?;
        for (block, cache) in model.blocks.iter().zip(self.cache.iter_mut()) {
            if span == 1 {
                x = block.self_only(&x)?;
                continue;
            }
            let (q, k, v) = block.project(&x)?;
            let (k, v) = match cache.take() {
                None => (k, v),
                Some((ck, cv)) => {
                    let (mut ck, mut cv) = (ck, cv);
                    if ck.dim(2)? >= span {
                        let keep = span - 1;
                        ck = ck.narrow(2, ck.dim(2)? - keep, keep)?;
                        cv = cv.narrow(2, cv.dim(2)? - keep, keep)?;
                    }
                    (
                        Tensor::cat(&[&ck, &k], 2)?.contiguous()?,
                        Tensor::cat(&[&cv, &v], 2)?.contiguous()?,
                    )
                }
            };
            x = block.attend(&x, &q, &k, &v, None)?;
            *cache = Some((k, v));
        }
        self.ticks += 1;
        model.output(&x)
    }

    /// Feeds this tick's state and returns the predicted command classes and stop flag.
    ///
    /// # Errors
    /// candle errors.
    pub fn step(&mut self, state: &[f32]) -> candle_core::Result<Prediction> {
        let l = self.step_logits(state)?;
        Ok(Prediction {
            classes: [argmax(&l.x)?, argmax(&l.y)?, argmax(&l.turn)?],
            stop: argmax(&l.stop)? == 1,
        })
    }
}

/// Per-tick cross-entropy of the four heads against targets `[B, T]` (u32 class indices, one
/// tensor per head), averaged over ticks where `weights` `[B, T]` is 1 (padding is 0).
///
/// # Errors
/// candle shape errors.
pub fn loss(
    logits: &HeadLogits,
    targets: &[Tensor; 4],
    weights: &Tensor,
) -> candle_core::Result<Tensor> {
    let mut total: Option<Tensor> = None;
    let count = weights.sum_all()?.affine(1.0, 1e-6)?;
    for (l, t) in [&logits.x, &logits.y, &logits.turn, &logits.stop]
        .into_iter()
        .zip(targets)
    {
        let log_probs = candle_nn::ops::log_softmax(l, D::Minus1)?;
        let picked = log_probs
            .gather(&t.unsqueeze(D::Minus1)?, D::Minus1)?
            .squeeze(D::Minus1)?;
        let head = picked.mul(weights)?.sum_all()?.div(&count)?.neg()?;
        total = Some(match total {
            None => head,
            Some(sum) => sum.add(&head)?,
        });
    }
    total.ok_or_else(|| candle_core::Error::Msg("no heads".into()))
}

/// Whether each head's argmax equals its target, per tick: four `[B, T]` of 0/1 (f32), in
/// [`HeadLogits`] order.
///
/// # Errors
/// candle shape errors.
pub fn heads_correct(
    logits: &HeadLogits,
    targets: &[Tensor; 4],
) -> candle_core::Result<[Tensor; 4]> {
    let head = |l: &Tensor, t: &Tensor| l.argmax(D::Minus1)?.eq(t)?.to_dtype(DType::F32);
    Ok([
        head(&logits.x, &targets[0])?,
        head(&logits.y, &targets[1])?,
        head(&logits.turn, &targets[2])?,
        head(&logits.stop, &targets[3])?,
    ])
}

/// Whether all four heads' argmax equal the targets, per tick: `[B, T]` of 0/1 (f32).
///
/// # Errors
/// candle shape errors.
pub fn all_heads_correct(
    logits: &HeadLogits,
    targets: &[Tensor; 4],
) -> candle_core::Result<Tensor> {
    all_correct(&heads_correct(logits, targets)?)
}

/// The ticks where all four heads of [`heads_correct`] are right: `[B, T]` of 0/1 (f32).
///
/// # Errors
/// candle shape errors.
pub fn all_correct(heads: &[Tensor; 4]) -> candle_core::Result<Tensor> {
    heads[0].mul(&heads[1])?.mul(&heads[2])?.mul(&heads[3])
}

/// Index helper for tests and tools: the logits of tick `t` of batch row 0.
///
/// # Errors
/// candle errors.
pub fn tick_logits(l: &HeadLogits, t: usize) -> candle_core::Result<[Tensor; 4]> {
    Ok([
        l.x.i((0, t))?,
        l.y.i((0, t))?,
        l.turn.i((0, t))?,
        l.stop.i((0, t))?,
    ])
}

/// Incremental 50 Hz inference for `lanes` robots stepped together, each lane with its own
/// command and history: the batched counterpart of [`BehaviorSession`], for throughput.
///
/// Every lane receives one token per [`BehaviorLanes::step`]. The projections and feed-forward
/// layers run batched over the lanes; attention runs per lane over that lane's own key/value
/// ring (the last `attention_span` ticks since its command, oldest first), so its predictions
/// equal a [`BehaviorSession`]'s up to floating-point rounding and cost what its history holds.
/// A lane's result depends only on its own inputs: the same episode gives the same result in
/// any lane and beside any other episodes.
pub struct BehaviorLanes<'a> {
    model: &'a BehaviorTransformer,
    /// Per lane, the encoded instruction (`part_dim` values; zeros without a command).
    encoded: Vec<f32>,
    /// Keys and values, `[layer][lane][slot][model_dim]` (slot = tick since the command modulo
    /// the span), heads side by side in each row.
    keys: Vec<f32>,
    values: Vec<f32>,
    /// Per lane, ticks since its command (`None`: no command).
    ticks: Vec<Option<usize>>,
}

impl BehaviorTransformer {
    /// Starts batched inference for `lanes` robots, none with a command yet.
    ///
    /// # Errors
    /// Zero lanes.
    pub fn lanes(&self, lanes: usize) -> candle_core::Result<BehaviorLanes<'_>> {
        if lanes == 0 {
            return Err(candle_core::Error::Msg(
                "at least one lane is needed".into(),
            ));
        }
        let cache =
            self.blocks.len() * lanes * self.config.attention_span() * self.config.model_dim();
        Ok(BehaviorLanes {
            model: self,
            encoded: vec![0.0; lanes * self.config.part_dim],
            keys: vec![0.0; cache],
            values: vec![0.0; cache],
            ticks: vec![None; lanes],
        })
    }
}

impl BehaviorLanes<'_> {
    /// Number of lanes.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Always false: there is at least one lane.
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }

    /// Gives lane `lane` a new command whose embedding is `embedding` (`embedding_dim`
    /// standardised values); its history restarts at the next step.
    ///
    /// # Errors
    /// A wrong embedding size or lane index; candle errors.
    pub fn set_instruction(&mut self, lane: usize, embedding: &[f32]) -> candle_core::Result<()> {
        let model = self.model;
        let p = model.config.part_dim;
        if lane >= self.len() {
            return Err(candle_core::Error::Msg(format!(
                "lane {lane} of {}",
                self.len()
            )));
        }
        let encoded = model
            .encode_one(embedding)?
            .flatten_all()?
            .to_vec1::<f32>()?;
        self.encoded[lane * p..(lane + 1) * p].copy_from_slice(&encoded);
        self.ticks[lane] = Some(0);
        Ok(())
    }

    /// Removes lane `lane`'s command (its predictions become `None`).
    pub fn clear(&mut self, lane: usize) {
        if let Some(ticks) = self.ticks.get_mut(lane) {
            *ticks = None;
        }
    }

    /// Ticks lane `lane` has seen since its command (0 without one).
    pub fn ticks(&self, lane: usize) -> usize {
        self.ticks.get(lane).copied().flatten().unwrap_or(0)
    }

    /// Feeds every lane's state of this tick (`states`: `lanes * state_dim` normalised values,
    /// lane-major; lanes without a command may hold anything finite) and returns the logits of
    /// every lane, each `[lanes, 1, classes]` (rows of lanes without a command mean nothing).
    ///
    /// # Errors
    /// A wrong number of values; candle errors.
    pub fn step_logits(&mut self, states: &[f32]) -> candle_core::Result<HeadLogits> {
        let model = self.model;
        let config = &model.config;
        let lanes = self.len();
        let span = config.attention_span();
        let d = config.model_dim();
        let head_dim = d / config.heads;
        if states.len() != lanes * config.state_dim {
            return Err(candle_core::Error::Msg(format!(
                "{} state values for {lanes} lanes of {}",
                states.len(),
                config.state_dim
            )));
        }
        let positions: Vec<u32> = (0..lanes)
            .map(|lane| self.ticks(lane).min(config.context - 1) as u32)
            .collect();
        let device = &model.device;
        let encoded = Tensor::from_slice(&self.encoded, (lanes, config.part_dim), device)?;
        let s = Tensor::from_slice(states, (lanes, 1, config.state_dim), device)?;
        let positions = Tensor::from_vec(positions, (lanes, 1), device)?;
        let mut x = model.tokens(&encoded, &s, &positions)?;
        let scale = 1.0 / (head_dim as f32).sqrt();
        let mut mixed = vec![0f32; lanes * d];
        let mut weights = vec![0f32; span];
        for (layer, block) in model.blocks.iter().enumerate() {
            if span == 1 {
                x = block.self_only(&x)?;
                continue;
            }
            let (q, k, v) = block.project(&x)?;
            let [q, k, v] = [q, k, v].map(|t| t.flatten_all().and_then(|t| t.to_vec1::<f32>()));
            let (q, k, v) = (q?, k?, v?);
            for lane in 0..lanes {
                let t = self.ticks[lane].unwrap_or(0);
                let ring = (layer * lanes + lane) * span * d;
                let slot = ring + (t % span) * d;
                self.keys[slot..slot + d].copy_from_slice(&k[lane * d..(lane + 1) * d]);
                self.values[slot..slot + d].copy_from_slice(&v[lane * d..(lane + 1) * d]);
                let visible = (t + 1).min(span);
                for head in 0..config.heads {
                    let h = head * head_dim;
                    let query = &q[lane * d + h..lane * d + h + head_dim];
                    // Oldest first: ticks t + 1 - visible ..= t.
                    let rows = (t + 1 - visible..=t).map(|tick| ring + (tick % span) * d + h);
                    let mut max = f32::NEG_INFINITY;
                    for (w, row) in weights.iter_mut().zip(rows.clone()) {
                        let key = &self.keys[row..row + head_dim];
                        *w = scale * dot(query, key);
                        max = max.max(*w);
                    }
                    let mut total = 0.0;
                    for w in &mut weights[..visible] {
                        *w = (*w - max).exp();
                        total += *w;
                    }
                    let out = &mut mixed[lane * d + h..lane * d + h + head_dim];
                    out.fill(0.0);
                    for (w, row) in weights.iter().zip(rows) {
                        let w = w / total;
                        let value = &self.values[row..row + head_dim];
                        for (o, v) in out.iter_mut().zip(value) {
                            *o += w * v;
                        }
                    }
                }
            }
            let m = Tensor::from_slice(&mixed, (lanes, 1, d), device)?;
            x = block.finish(&x, &m)?;
        }
        for ticks in self.ticks.iter_mut().flatten() {
            *ticks += 1;
        }
        model.output(&x)
    }

    /// [`BehaviorLanes::step_logits`], then per lane the prediction (`None` for lanes without
    /// a command).
    ///
    /// # Errors
    /// A wrong number of values; candle errors.
    pub fn step(&mut self, states: &[f32]) -> candle_core::Result<Vec<Option<Prediction>>> {
        let logits = self.step_logits(states)?;
        let rows = [&logits.x, &logits.y, &logits.turn, &logits.stop]
            .map(|l| l.squeeze(1).and_then(|l| l.to_vec2::<f32>()));
        let [x, y, turn, stop] = rows;
        let (x, y, turn, stop) = (x?, y?, turn?, stop?);
        Ok(self
            .ticks
            .iter()
            .enumerate()
            .map(|(lane, ticks)| {
                ticks.map(|_| Prediction {
                    classes: [
                        host_argmax(&x[lane]),
                        host_argmax(&y[lane]),
                        host_argmax(&turn[lane]),
                    ],
                    stop: host_argmax(&stop[lane]) == 1,
                })
            })
            .collect())
    }
}

//! A native CPU forward pass of BERT, the same computation as candle-transformers' `BertModel`
//! (and as the PyTorch reference) written for the short inputs of robot commands.
//!
//! Inputs are never padded: the tokens of all texts of a batch go through the linear layers
//! together as one `(total tokens, hidden)` matrix, and attention runs per text over its own
//! tokens, so no mask is needed and a text's result does not depend on its batch.
//!
//! Per layer (shapes for `n` tokens in all, `t` tokens in one text, hidden `h`, `a` heads of
//! `d = h / a`, intermediate `i`):
//! `qkv = x Wqkvᵀ + b` `(n, 3h)`; per text and head `p = softmax(q kᵀ / √d)` `(t, t)`,
//! `ctx = p v` `(t, d)`; `x = LN(x + ctx Woᵀ + b)`; `x = LN(x + act(x Wiᵀ + b) Wdᵀ + b)`.
//! Embeddings: `LN(word[id] + position[pos] + token_type[type])`. All in f32; layer norms
//! accumulate in f64.

use candle_core::{DType, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::bert::{Config, HiddenAct};

use ilc_kernels::{Linear, Mat, MatMut, Precision, ShapeError, matmul_t};

/// BERT weights as plain vectors, ready for [`NativeBert::forward`].
pub(crate) struct NativeBert {
    word: Vec<f32>,
    position: Vec<f32>,
    token_type: Vec<f32>,
    embed_norm: Norm,
    layers: Vec<Layer>,
    hidden: usize,
    heads: usize,
    act: HiddenAct,
}

struct Norm {
    weight: Vec<f32>,
    bias: Vec<f32>,
    eps: f64,
}

struct Layer {
    /// Query, key and value stacked: `(3h, h)`.
    qkv: Linear,
    attn_out: Linear,
    attn_norm: Norm,
    up: Linear,
    down: Linear,
    out_norm: Norm,
}

/// One text: its token ids and token type ids (same length).
pub(crate) type Tokens<'a> = (&'a [u32], &'a [u32]);

impl NativeBert {
    /// Reads the weights of a BERT checkpoint (names as in Hugging Face `BertModel`, optionally
    /// under `bert.` or `<model_type>.`); with `f16`, the linear weights are rounded to f16.
    ///
    /// # Errors
    /// A candle error for a missing or mis-shaped tensor.
    pub(crate) fn load(
        vb: VarBuilder<'_>,
        config: &Config,
        f16: bool,
    ) -> candle_core::Result<Self> {
        let root = ["", "bert."]
            .into_iter()
            .map(str::to_owned)
            .chain(config.model_type.iter().map(|t| format!("{t}.")))
            .find(|prefix| {
                vb.contains_tensor(&format!("{prefix}embeddings.word_embeddings.weight"))
            })
            .unwrap_or_default();
        let vb = match root.strip_suffix('.') {
            Some(prefix) => vb.pp(prefix),
            None => vb,
        };
        let h = config.hidden_size;
        let i = config.intermediate_size;
        if config.num_attention_heads == 0 || !h.is_multiple_of(config.num_attention_heads) {
            candle_core::bail!(
                "hidden_size {h} is not a multiple of num_attention_heads {}",
                config.num_attention_heads
            );
        }
        let emb = vb.pp("embeddings");
        let precision = if f16 { Precision::F16 } else { Precision::F32 };
        let layers = (0..config.num_hidden_layers)
            .map(|n| {
                let vb = vb.pp(format!("encoder.layer.{n}"));
                let attn = vb.pp("attention");
                let q = linear(&attn.pp("self.query"), h, h)?;
                let k = linear(&attn.pp("self.key"), h, h)?;
                let v = linear(&attn.pp("self.value"), h, h)?;
                let qkv = RawLinear {
                    weight: [q.weight, k.weight, v.weight].concat(),
                    bias: [q.bias, k.bias, v.bias].concat(),
                    out: 3 * h,
                    inp: h,
                };
                Ok(Layer {
                    qkv: qkv.rounded(precision)?,
                    attn_out: linear(&attn.pp("output.dense"), h, h)?.rounded(precision)?,
                    attn_norm: norm(&attn.pp("output.LayerNorm"), h, config.layer_norm_eps)?,
                    up: linear(&vb.pp("intermediate.dense"), h, i)?.rounded(precision)?,
                    down: linear(&vb.pp("output.dense"), i, h)?.rounded(precision)?,
                    out_norm: norm(&vb.pp("output.LayerNorm"), h, config.layer_norm_eps)?,
                })
            })
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            word: read(&emb, (config.vocab_size, h), "word_embeddings.weight")?,
            position: read(
                &emb,
                (config.max_position_embeddings, h),
                "position_embeddings.weight",
            )?,
            token_type: read(
                &emb,
                (config.type_vocab_size, h),
                "token_type_embeddings.weight",
            )?,
            embed_norm: norm(&emb.pp("LayerNorm"), h, config.layer_norm_eps)?,
            layers,
            hidden: h,
            heads: config.num_attention_heads,
            act: config.hidden_act,
        })
    }

    /// The last hidden states of each text, `(tokens, hidden)` row-major.
    ///
    /// # Errors
    /// If a token id, type id or position is outside the model's tables (a tokenizer that does
    /// not match the model, or a text longer than the position table).
    pub(crate) fn forward(&self, texts: &[Tokens<'_>]) -> Result<Vec<Vec<f32>>, String> {
        let h = self.hidden;
        let n: usize = texts.iter().map(|(ids, _)| ids.len()).sum();
        let mut x = vec![0f32; n * h];
        let mut row = 0;
        for (ids, types) in texts {
            for (pos, (&id, &ty)) in ids.iter().zip(types.iter()).enumerate() {
                let dst = &mut x[row * h..(row + 1) * h];
                for (table, index, what) in [
                    (&self.word, id as usize, "token id"),
                    (&self.token_type, ty as usize, "token type id"),
                    (&self.position, pos, "position"),
                ] {
                    let src = table
                        .get(index * h..(index + 1) * h)
                        .ok_or_else(|| format!("{what} {index} is outside the model's table"))?;
                    for (d, s) in dst.iter_mut().zip(src) {
                        *d += s;
                    }
                }
                row += 1;
            }
        }
        self.embed_norm.apply(&mut x, h);
        let lengths: Vec<usize> = texts.iter().map(|(ids, _)| ids.len()).collect();
        for layer in &self.layers {
            x = self
                .layer(layer, x, n, &lengths)
                .map_err(|e| e.to_string())?;
        }
        let mut out = Vec::with_capacity(texts.len());
        let mut start = 0;
        for len in lengths {
            out.push(x[start * h..(start + len) * h].to_vec());
            start += len;
        }
        Ok(out)
    }

    fn layer(
        &self,
        layer: &Layer,
        x: Vec<f32>,
        n: usize,
        lengths: &[usize],
    ) -> Result<Vec<f32>, ShapeError> {
        let h = self.hidden;
        let qkv = layer.qkv.apply(&x)?;
        let ctx = self.attention(&qkv, n, lengths)?;
        let mut a = layer.attn_out.apply(&ctx)?;
        add(&mut a, &x);
        layer.attn_norm.apply(&mut a, h);
        let mut u = layer.up.apply(&a)?;
        match self.act {
            HiddenAct::Gelu => u.iter_mut().for_each(|v| *v = gelu_erf(*v)),
            HiddenAct::GeluApproximate => u.iter_mut().for_each(|v| *v = gelu_tanh(*v)),
            HiddenAct::Relu => u.iter_mut().for_each(|v| *v = v.max(0.0)),
        }
        let mut y = layer.down.apply(&u)?;
        add(&mut y, &a);
        layer.out_norm.apply(&mut y, h);
        Ok(y)
    }

    /// Multi-head self-attention of each text over its own tokens: `qkv` `(n, 3h)` → `(n, h)`.
    fn attention(&self, qkv: &[f32], n: usize, lengths: &[usize]) -> Result<Vec<f32>, ShapeError> {
        let h = self.hidden;
        let d = h / self.heads;
        let scale = 1.0 / (d as f32).sqrt();
        let mut ctx = vec![0f32; n * h];
        let mut start = 0;
        let mut scores = Vec::new();
        let mut v_t = Vec::new();
        for &t in lengths {
            let rows = &qkv[start * 3 * h..(start + t) * 3 * h];
            for head in 0..self.heads {
                let view = |offset: usize| Mat {
                    data: &rows[offset + head * d..],
                    rows: t,
                    cols: d,
                    stride: 3 * h,
                };
                scores.clear();
                scores.resize(t * t, 0.0);
                matmul_t(
                    view(0),
                    view(h),
                    None,
                    &mut MatMut {
                        data: &mut scores,
                        stride: t,
                    },
                )?;
                for row in scores.chunks_exact_mut(t) {
                    softmax(row, scale);
                }
                // v transposed to (d, t), so that p vᵀᵀ is again x · wᵀ.
                v_t.clear();
                v_t.resize(d * t, 0.0);
                for j in 0..t {
                    for c in 0..d {
                        v_t[c * t + j] = rows[j * 3 * h + 2 * h + head * d + c];
                    }
                }
                matmul_t(
                    Mat::new(&scores, t, t),
                    Mat::new(&v_t, d, t),
                    None,
                    &mut MatMut {
                        data: &mut ctx[start * h + head * d..],
                        stride: h,
                    },
                )?;
            }
            start += t;
        }
        Ok(ctx)
    }
}

impl Norm {
    /// Layer norm of every row of `x` (rows of `h` values), in place.
    fn apply(&self, x: &mut [f32], h: usize) {
        for row in x.chunks_exact_mut(h) {
            let mean = row.iter().map(|&v| f64::from(v)).sum::<f64>() / h as f64;
            let var = row
                .iter()
                .map(|&v| (f64::from(v) - mean).powi(2))
                .sum::<f64>()
                / h as f64;
            let inv = 1.0 / (var + self.eps).sqrt();
            for ((v, g), b) in row.iter_mut().zip(&self.weight).zip(&self.bias) {
                *v = ((f64::from(*v) - mean) * inv) as f32 * g + b;
            }
        }
    }
}

fn add(x: &mut [f32], y: &[f32]) {
    for (a, b) in x.iter_mut().zip(y) {
        *a += b;
    }
}

/// Softmax of `row * scale`, in place.
fn softmax(row: &mut [f32], scale: f32) {
    let max = row.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v * scale));
    let mut sum = 0.0;
    for v in row.iter_mut() {
        *v = (*v * scale - max).exp();
        sum += *v;
    }
    for v in row.iter_mut() {
        *v /= sum;
    }
}

/// GELU with the exact error function, as candle's `gelu_erf` and PyTorch's `gelu`.
fn gelu_erf(v: f32) -> f32 {
    (candle_core::cpu::erf::erf_f32(v * std::f32::consts::FRAC_1_SQRT_2) + 1.0) * 0.5 * v
}

/// GELU with the tanh approximation, as candle's `gelu`.
fn gelu_tanh(v: f32) -> f32 {
    0.5 * v * (1.0 + ((2.0 / std::f32::consts::PI).sqrt() * (v + 0.044_715 * v * v * v)).tanh())
}

fn read<S: Into<candle_core::Shape>>(
    vb: &VarBuilder<'_>,
    shape: S,
    name: &str,
) -> candle_core::Result<Vec<f32>> {
    vb.get(shape, name)?
        .to_dtype(DType::F32)?
        .flatten_all()
        .and_then(|t: Tensor| t.to_vec1::<f32>())
}

/// A linear layer read in f32, with its weights still as a plain vector.
struct RawLinear {
    weight: Vec<f32>,
    bias: Vec<f32>,
    out: usize,
    inp: usize,
}

impl RawLinear {
    fn rounded(self, precision: Precision) -> candle_core::Result<Linear> {
        Linear::new(self.weight, Some(self.bias), self.out, self.inp, precision)
            .map_err(|e| candle_core::Error::Msg(e.to_string()))
    }
}

fn linear(vb: &VarBuilder<'_>, inp: usize, out: usize) -> candle_core::Result<RawLinear> {
    Ok(RawLinear {
        weight: read(vb, (out, inp), "weight")?,
        bias: read(vb, out, "bias")?,
        out,
        inp,
    })
}

fn norm(vb: &VarBuilder<'_>, h: usize, eps: f64) -> candle_core::Result<Norm> {
    Ok(Norm {
        weight: read(vb, h, "weight")?,
        bias: read(vb, h, "bias")?,
        eps,
    })
}

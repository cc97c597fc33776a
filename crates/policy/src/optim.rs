//! Optimisation helpers shared by every trainer in the workspace.

use std::collections::HashMap;
use std::sync::Mutex;

use candle_core::backprop::GradStore;
use candle_core::{DType, Device, Shape, Tensor, Var};
use candle_nn::init::{Init, NormalOrUniform};
use candle_nn::var_builder::SimpleBackend;
use candle_nn::{VarBuilder, VarMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Scales the gradients of `vars` in place so that their global L2 norm is at most `max_norm`;
/// returns the norm before clipping.
///
/// # Errors
/// candle errors.
pub fn clip_grad_norm(
    grads: &mut GradStore,
    vars: &[Var],
    max_norm: f64,
) -> candle_core::Result<f64> {
    let mut norm_sq = 0.0f64;
    for var in vars {
        if let Some(g) = grads.get(var.as_tensor()) {
            norm_sq += g.sqr()?.sum_all()?.to_scalar::<f32>()? as f64;
        }
    }
    let norm = norm_sq.sqrt();
    if norm > max_norm {
        let scale = max_norm / (norm + 1e-6);
        for var in vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                let scaled = g.affine(scale, 0.0)?;
                grads.insert(var.as_tensor(), scaled);
            }
        }
    }
    Ok(norm)
}

/// A candle variable store whose new variables are drawn from a seeded generator, so that
/// training runs are reproducible: candle's own CPU initialisation uses an unseeded thread-local
/// generator. Variables are created in the (deterministic) order the model constructor asks for
/// them and drawn from the distribution of each one's [`Init`] hint, exactly as candle would.
pub struct SeededVarMap {
    varmap: VarMap,
    rng: Mutex<ChaCha8Rng>,
}

impl SeededVarMap {
    /// A `VarBuilder` that creates its variables in `varmap`, drawn from `seed`.
    pub fn var_builder(
        varmap: &VarMap,
        seed: u64,
        dtype: DType,
        device: &Device,
    ) -> VarBuilder<'static> {
        let backend = Self {
            varmap: varmap.clone(),
            rng: Mutex::new(ChaCha8Rng::seed_from_u64(seed)),
        };
        VarBuilder::from_backend(Box::new(backend), dtype, device.clone())
    }

    fn sample(&self, shape: &Shape, init: Init) -> candle_core::Result<Vec<f32>> {
        let mut rng = self
            .rng
            .lock()
            .map_err(|_| candle_core::Error::Msg("initialisation generator poisoned".into()))?;
        let n = shape.elem_count();
        let normal = |rng: &mut ChaCha8Rng, mean: f64, std: f64| -> candle_core::Result<Vec<f32>> {
            let d = Normal::new(mean, std).map_err(|e| candle_core::Error::Msg(e.to_string()))?;
            Ok((0..n).map(|_| d.sample(rng) as f32).collect())
        };
        let uniform = |rng: &mut ChaCha8Rng, lo: f64, up: f64| -> Vec<f32> {
            (0..n).map(|_| rng.random_range(lo..up) as f32).collect()
        };
        match init {
            Init::Const(c) => Ok(vec![c as f32; n]),
            Init::Uniform { lo, up } => Ok(uniform(&mut rng, lo, up)),
            Init::Randn { mean, stdev } => normal(&mut rng, mean, stdev),
            Init::Kaiming {
                dist,
                fan,
                non_linearity,
            } => {
                let std = non_linearity.gain() / (fan.for_shape(shape) as f64).sqrt();
                match dist {
                    NormalOrUniform::Uniform => {
                        let bound = 3f64.sqrt() * std;
                        Ok(uniform(&mut rng, -bound, bound))
                    }
                    NormalOrUniform::Normal => normal(&mut rng, 0.0, std),
                }
            }
        }
    }
}

impl SimpleBackend for SeededVarMap {
    fn get(
        &self,
        shape: Shape,
        name: &str,
        init: Init,
        dtype: DType,
        device: &Device,
    ) -> candle_core::Result<Tensor> {
        if let Some(existing) = self.contains(name)? {
            if existing.shape() != &shape {
                candle_core::bail!(
                    "shape mismatch on {name}: {shape:?} <> {:?}",
                    existing.shape()
                );
            }
            return Ok(existing);
        }
        let values = self.sample(&shape, init)?;
        let var = Var::from_tensor(&Tensor::from_vec(values, shape, device)?.to_dtype(dtype)?)?;
        let tensor = var.as_tensor().clone();
        self.varmap
            .data()
            .lock()
            .map_err(|_| candle_core::Error::Msg("variable map poisoned".into()))?
            .insert(name.to_string(), var);
        Ok(tensor)
    }

    fn get_unchecked(&self, name: &str, _: DType, _: &Device) -> candle_core::Result<Tensor> {
        self.contains(name)?
            .ok_or_else(|| candle_core::Error::Msg(format!("no variable {name}")))
    }

    fn contains_tensor(&self, name: &str) -> bool {
        self.contains(name).ok().flatten().is_some()
    }
}

impl SeededVarMap {
    fn contains(&self, name: &str) -> candle_core::Result<Option<Tensor>> {
        let data = self
            .varmap
            .data()
            .lock()
            .map_err(|_| candle_core::Error::Msg("variable map poisoned".into()))?;
        Ok(data.get(name).map(|v| v.as_tensor().clone()))
    }
}

/// The variables of `varmap` sorted by name: a deterministic order for optimisers and gradient
/// clipping (a `VarMap` is a hash map, whose order changes from run to run and would change
/// floating-point sums).
///
/// # Errors
/// A poisoned variable map (a panic while it was locked).
pub fn sorted_vars(varmap: &VarMap) -> candle_core::Result<Vec<Var>> {
    sorted_vars_where(varmap, |_| true)
}

/// [`sorted_vars`] of the variables whose names pass `keep`.
///
/// # Errors
/// A poisoned variable map.
pub fn sorted_vars_where(
    varmap: &VarMap,
    keep: impl Fn(&str) -> bool,
) -> candle_core::Result<Vec<Var>> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| candle_core::Error::Msg("variable map poisoned".into()))?;
    let mut named: Vec<(&String, &Var)> = data.iter().filter(|(k, _)| keep(k)).collect();
    named.sort_by(|a, b| a.0.cmp(b.0));
    Ok(named.into_iter().map(|(_, v)| v.clone()).collect())
}

/// The current values of the variables of `varmap` whose names pass `keep`, by name (for
/// saving weights and checkpoints).
///
/// # Errors
/// [`crate::PolicyError::InvalidTrainConfig`] if the map's lock is poisoned.
pub fn varmap_tensors(
    varmap: &VarMap,
    keep: impl Fn(&str) -> bool,
) -> Result<std::collections::HashMap<String, Tensor>, crate::PolicyError> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| crate::PolicyError::InvalidTrainConfig("variable map poisoned".into()))?;
    Ok(data
        .iter()
        .filter(|(k, _)| keep(k))
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect())
}

/// Sets every variable of `varmap` from the safetensors file at `path`, checking each shape.
///
/// # Errors
/// [`crate::PolicyError::Weights`] for an unreadable file, [`crate::PolicyError::Shape`] naming
/// the first missing or misshapen tensor.
pub fn load_into_varmap(
    varmap: &VarMap,
    path: &std::path::Path,
    device: &Device,
) -> Result<(), crate::PolicyError> {
    let tensors =
        candle_core::safetensors::load(path, device).map_err(|e| crate::PolicyError::Weights {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    set_vars_from(varmap, &tensors, |_| true, &path.display().to_string())
}

/// Sets the variables of `varmap` whose names pass `keep` from `tensors` (by name, as f32),
/// checking each shape; `source` names where the tensors came from in errors.
///
/// # Errors
/// [`crate::PolicyError::Shape`] naming the first missing or misshapen tensor.
pub fn set_vars_from(
    varmap: &VarMap,
    tensors: &HashMap<String, Tensor>,
    keep: impl Fn(&str) -> bool,
    source: &str,
) -> Result<(), crate::PolicyError> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| crate::PolicyError::InvalidTrainConfig("variable map poisoned".into()))?;
    for (name, var) in data.iter().filter(|(k, _)| keep(k)) {
        match tensors.get(name) {
            Some(t) if t.dims() == var.dims() => var.set(&t.to_dtype(DType::F32)?)?,
            other => {
                return Err(crate::PolicyError::Shape {
                    path: source.to_string(),
                    name: name.clone(),
                    expected: var.dims().to_vec(),
                    found: other.map_or("nothing (missing)".into(), |t| format!("{:?}", t.dims())),
                });
            }
        }
    }
    Ok(())
}

/// Adam (no weight decay) over every variable of `varmap`, in name order (reproducible).
///
/// # Errors
/// candle errors.
pub fn adam(varmap: &VarMap, learning_rate: f64) -> candle_core::Result<candle_nn::AdamW> {
    adam_over(sorted_vars(varmap)?, learning_rate)
}

/// Adam (no weight decay) over `vars`.
///
/// # Errors
/// candle errors.
pub fn adam_over(vars: Vec<Var>, learning_rate: f64) -> candle_core::Result<candle_nn::AdamW> {
    use candle_nn::Optimizer;
    candle_nn::AdamW::new(
        vars,
        candle_nn::ParamsAdamW {
            lr: learning_rate,
            weight_decay: 0.0,
            ..candle_nn::ParamsAdamW::default()
        },
    )
}

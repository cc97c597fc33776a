//! Weight-space interpolation of two behavior transformers of one lineage, tensor by tensor:
//! the first times `1 - t` plus the second times `t` (the robust fine-tuning of Wortsman et al.,
//! 2022, "WiSE-FT"). A model continued from another (`train_behavior --init`) keeps its sizes,
//! embedder and input normalisation, so the two lie in one weight space, and the line between
//! them may keep what each does well: the grammar's sequences of the later model, the
//! paraphrases of the earlier.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use candle_core::{Device, Tensor};

use crate::training::{BehaviorError, BehaviorWeightsConfig};

/// Writes into `out` the behavior transformer `(1 - fraction) * from + fraction * to`, where
/// `from` and `to` are folders with `behavior.{safetensors,json}`; returns its configuration.
/// The configuration is `to`'s (its epoch count included) with a provenance naming both.
/// Both files are written atomically.
///
/// # Errors
/// [`BehaviorError::NotInterpolable`] when `fraction` is outside 0..=1 or the two differ in
/// anything but their weights' values (sizes, embedder, inputs, normalisation, tensor names or
/// shapes); [`BehaviorError::Io`], [`BehaviorError::Config`] or candle errors for unreadable
/// or malformed files.
pub fn interpolate(
    from: &Path,
    to: &Path,
    fraction: f64,
    out: &Path,
) -> Result<BehaviorWeightsConfig, BehaviorError> {
    if !(0.0..=1.0).contains(&fraction) {
        return Err(BehaviorError::NotInterpolable(format!(
            "the fraction {fraction} is outside 0..=1 (0 gives the first model, 1 the second)"
        )));
    }
    let from_config = BehaviorWeightsConfig::read(&from.join("behavior.json"))?;
    let to_config = BehaviorWeightsConfig::read(&to.join("behavior.json"))?;
    let same_space = BehaviorWeightsConfig {
        epochs: to_config.epochs,
        provenance: to_config.provenance.clone(),
        ..from_config.clone()
    };
    if same_space != to_config {
        return Err(BehaviorError::NotInterpolable(format!(
            "{} and {} differ in sizes, embedder, inputs or normalisation; only a model continued from the other (train_behavior --init) can be interpolated with it",
            from.display(),
            to.display()
        )));
    }
    let from_weights = read_tensors(from)?;
    let to_weights = read_tensors(to)?;
    let names: BTreeSet<&String> = from_weights.keys().collect();
    if names != to_weights.keys().collect() {
        return Err(BehaviorError::NotInterpolable(format!(
            "{} and {} hold differently named tensors",
            from.display(),
            to.display()
        )));
    }
    let mut mixed = HashMap::new();
    for name in names {
        let (a, b) = (&from_weights[name], &to_weights[name]);
        if a.dims() != b.dims() {
            return Err(BehaviorError::NotInterpolable(format!(
                "tensor {name} is {:?} in {} but {:?} in {}",
                a.dims(),
                from.display(),
                b.dims(),
                to.display()
            )));
        }
        mixed.insert(
            name.clone(),
            (a.affine(1.0 - fraction, 0.0)? + b.affine(fraction, 0.0)?)?,
        );
    }
    write_tensors(out, &mixed)?;
    let config = BehaviorWeightsConfig {
        provenance: format!(
            "interpolate_behavior: {:.3} x {} + {fraction:.3} x {}; first: {}; second: {}",
            1.0 - fraction,
            from.display(),
            to.display(),
            from_config.provenance,
            to_config.provenance
        ),
        ..to_config
    };
    config.write(&out.join("behavior.json"))?;
    Ok(config)
}

/// The tensors of `dir/behavior.safetensors`, by name.
pub(crate) fn read_tensors(dir: &Path) -> Result<HashMap<String, Tensor>, BehaviorError> {
    let path = dir.join("behavior.safetensors");
    let bytes = std::fs::read(&path).map_err(BehaviorError::io(&path))?;
    Ok(candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)?)
}

/// Writes `tensors` to `out/behavior.safetensors` atomically (temporary file, then rename),
/// creating `out`.
pub(crate) fn write_tensors(
    out: &Path,
    tensors: &HashMap<String, Tensor>,
) -> Result<(), BehaviorError> {
    std::fs::create_dir_all(out).map_err(BehaviorError::io(out))?;
    let weights = out.join("behavior.safetensors");
    let tmp = weights.with_extension("tmp");
    candle_core::safetensors::save(tensors, &tmp)?;
    std::fs::rename(&tmp, &weights).map_err(BehaviorError::io(&weights))
}

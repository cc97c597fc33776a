//! An ensemble of instruction encoders: students distilled from one teacher
//! ([`crate::distillation`]) with different seeds differ only in their instruction encoders
//! (and adapters), and on a few commands in a hundred each maps a wording onto another
//! program's code, a different few for each seed. Averaging their language parts
//! ([`crate::transformer::BehaviorConfig::instruction_encoders`]) outvotes a member's drift
//! where the others agree. The transformer after the language part is the shared one, so the
//! ensemble costs one encoder pass per member at each new command and nothing per tick.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::Tensor;

use crate::interpolation::{read_tensors, write_tensors};
use crate::training::{BehaviorError, BehaviorWeightsConfig};

/// Name prefixes of one instruction encoder's tensors.
const INSTRUCTION_PREFIXES: [&str; 2] = ["embedding_adapter.", "embedding_encoder."];

fn is_instruction_tensor(name: &str) -> bool {
    INSTRUCTION_PREFIXES
        .iter()
        .any(|prefix| name.starts_with(prefix))
}

/// Writes into `out` one transformer whose instruction encoder is the ensemble of `members`'
/// (folders with `behavior.{safetensors,json}`, each with one instruction encoder); returns its
/// configuration. Every other tensor (the state encoder, the layers, the heads, the program
/// probe) and the configuration but for the epochs and provenance must be the same in every
/// member: member 0's are kept. Member `j`'s encoder tensors are stored under
/// `instruction{j}.`. Both files are written atomically; nothing is written on an error.
///
/// # Errors
/// [`BehaviorError::NotJoinable`] for fewer than two members, a member that is an ensemble
/// already, or members that differ in anything but their instruction encoders;
/// [`BehaviorError::Io`], [`BehaviorError::Config`] or candle errors for unreadable or
/// malformed files.
pub fn join(members: &[PathBuf], out: &Path) -> Result<BehaviorWeightsConfig, BehaviorError> {
    let [first, rest @ ..] = members else {
        return Err(BehaviorError::NotJoinable("no members were given".into()));
    };
    if rest.is_empty() {
        return Err(BehaviorError::NotJoinable(format!(
            "only one member ({}); an ensemble needs at least two",
            first.display()
        )));
    }
    let configs = members
        .iter()
        .map(|dir| BehaviorWeightsConfig::read(&dir.join("behavior.json")))
        .collect::<Result<Vec<_>, _>>()?;
    for (dir, config) in members.iter().zip(&configs) {
        if config.model.instruction_encoders != 1 {
            return Err(BehaviorError::NotJoinable(format!(
                "{} is an ensemble of {} instruction encoders already; join its members instead",
                dir.display(),
                config.model.instruction_encoders
            )));
        }
        let same = BehaviorWeightsConfig {
            epochs: configs[0].epochs,
            provenance: configs[0].provenance.clone(),
            ..config.clone()
        };
        if same != configs[0] {
            return Err(BehaviorError::NotJoinable(format!(
                "{} and {} differ in sizes, embedder, inputs or normalisation; join students of one teacher",
                first.display(),
                dir.display()
            )));
        }
    }
    let shared = read_tensors(first)?;
    let mut joined: HashMap<String, Tensor> = shared.clone();
    for (j, dir) in members.iter().enumerate().skip(1) {
        let tensors = read_tensors(dir)?;
        if tensors.len() != shared.len() {
            return Err(BehaviorError::NotJoinable(format!(
                "{} holds {} tensors and {} holds {}",
                first.display(),
                shared.len(),
                dir.display(),
                tensors.len()
            )));
        }
        for (name, tensor) in tensors {
            let Some(reference) = shared.get(&name) else {
                return Err(BehaviorError::NotJoinable(format!(
                    "{} holds a tensor {name} that {} does not",
                    dir.display(),
                    first.display()
                )));
            };
            if is_instruction_tensor(&name) {
                if tensor.dims() != reference.dims() {
                    return Err(BehaviorError::NotJoinable(format!(
                        "tensor {name} is {:?} in {} but {:?} in {}",
                        reference.dims(),
                        first.display(),
                        tensor.dims(),
                        dir.display()
                    )));
                }
                joined.insert(format!("instruction{j}.{name}"), tensor);
            } else if !same_values(&tensor, reference)? {
                return Err(BehaviorError::NotJoinable(format!(
                    "tensor {name} differs between {} and {}: only the instruction encoders may; join students distilled from one teacher",
                    first.display(),
                    dir.display()
                )));
            }
        }
    }
    let mut config = configs[0].clone();
    config.model.instruction_encoders = members.len();
    config.provenance = format!(
        "ensemble_behavior of the instruction encoders of {}; {}",
        members
            .iter()
            .map(|dir| dir.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        members
            .iter()
            .zip(&configs)
            .map(|(dir, member)| format!("{}: {}", dir.display(), member.provenance))
            .collect::<Vec<_>>()
            .join("; ")
    );
    write_tensors(out, &joined)?;
    config.write(&out.join("behavior.json"))?;
    Ok(config)
}

/// Whether two tensors have the same shape and bit-for-bit the same values.
fn same_values(a: &Tensor, b: &Tensor) -> Result<bool, BehaviorError> {
    if a.dims() != b.dims() {
        return Ok(false);
    }
    Ok(a.flatten_all()?.to_vec1::<f32>()? == b.flatten_all()?.to_vec1::<f32>()?)
}

//! The e5-mistral code path on a tiny Mistral with random weights: shapes, unit norm, the
//! instruction prefix, last-token pooling under left padding and the sliding window (batch ==
//! single), truncation, both checkpoint layouts and loading from a model directory.

mod support;

use std::collections::HashMap;
use std::path::PathBuf;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use ilc_language::{E5MistralEmbedder, E5Options, Embedder, LanguageError, ModelSource};
use support::tiny_mistral;

fn tiny() -> candle_transformers::models::mistral::Config {
    tiny_mistral::config(32, 64, 2, 4, 2)
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn norm(v: &[f32]) -> f64 {
    v.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>().sqrt()
}

const TEXTS: [&str; 6] = [
    "stop",
    "walk forward for 2 steps then turn left",
    "run",
    "walk forward for 1 steps then turn right while run for 2 seconds then stop", // > window
    "",
    "step in place",
];

#[test]
fn embeddings_have_the_hidden_size_and_unit_norm() {
    let (model, _) = tiny_mistral::random_model(&tiny(), &E5Options::default());
    assert_eq!(model.dim(), 32);
    assert_eq!(model.model_id(), "tiny-mistral");
    for text in TEXTS {
        let embedding = model.embed(text).unwrap();
        assert_eq!(embedding.len(), 32);
        assert!((norm(&embedding) - 1.0).abs() < 1e-5, "{text:?}");
    }
}

#[test]
fn left_padded_batches_equal_one_at_a_time() {
    for max_batch in [1, 2, 8] {
        let options = E5Options {
            max_batch,
            ..E5Options::default()
        };
        let (model, _) = tiny_mistral::random_model(&tiny(), &options);
        let single: Vec<Vec<f32>> = TEXTS.iter().map(|t| model.embed(t).unwrap()).collect();
        let batched = model.embed_batch(&TEXTS).unwrap();
        for ((text, a), b) in TEXTS.iter().zip(&single).zip(&batched) {
            let diff = max_abs_diff(a, b);
            assert!(diff < 1e-4, "batch {max_batch}, {text:?}: {diff}");
        }
        // The result of one text does not depend on its neighbours.
        let reversed: Vec<&str> = TEXTS.iter().rev().copied().collect();
        for (a, b) in single
            .iter()
            .rev()
            .zip(model.embed_batch(&reversed).unwrap())
        {
            assert!(max_abs_diff(a, &b) < 1e-4);
        }
    }
}

#[test]
fn pooling_reads_the_last_token_of_a_causal_decoder() {
    let (model, _) = tiny_mistral::random_model(&tiny(), &E5Options::default());
    // Causal attention: the last token sees the whole text, so any change anywhere matters ...
    let a = model.embed("walk forward then stop").unwrap();
    let b = model.embed("run forward then stop").unwrap();
    assert!(max_abs_diff(&a, &b) > 1e-3);
    // ... and distinct texts, even of equal length, embed apart.
    let c = model.embed("walk backward then stop").unwrap();
    assert!(max_abs_diff(&a, &c) > 1e-3);
}

#[test]
fn the_instruction_prefix_is_applied_and_optional() {
    let (with_task, varmap) = tiny_mistral::random_model(&tiny(), &E5Options::default());
    assert_eq!(
        with_task.prompt("stop"),
        format!("Instruct: {}\nQuery: stop", ilc_language::DEFAULT_E5_TASK)
    );
    let raw_options = E5Options {
        task: None,
        ..E5Options::default()
    };
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
    let raw = E5MistralEmbedder::from_parts(
        &tiny(),
        tiny_mistral::tokenizer(),
        vb,
        &raw_options,
        "raw".to_owned(),
    )
    .unwrap();
    assert_eq!(raw.prompt("stop"), "stop");
    let diff = max_abs_diff(
        &with_task.embed("stop").unwrap(),
        &raw.embed("stop").unwrap(),
    );
    assert!(diff > 1e-3, "same weights, different prompts: {diff}");
}

#[test]
fn long_texts_are_truncated_and_still_end_in_eos() {
    let options = E5Options {
        task: None,
        max_tokens: 6,
        ..E5Options::default()
    };
    let (model, _) = tiny_mistral::random_model(&tiny(), &options);
    // <s> + 4 words + </s>: the words after the fourth are cut.
    let a = model.embed("walk forward turn left run run run").unwrap();
    let b = model.embed("walk forward turn left stop").unwrap();
    assert!(max_abs_diff(&a, &b) < 1e-6);
    let c = model.embed("walk forward turn right").unwrap();
    assert!(max_abs_diff(&a, &c) > 1e-3);
    let huge = "walk ".repeat(50_000);
    assert_eq!(model.embed(&huge).unwrap().len(), 32);
}

#[test]
fn bad_options_are_typed_errors() {
    for options in [
        E5Options {
            max_tokens: 1,
            ..E5Options::default()
        },
        E5Options {
            max_tokens: 1 << 20,
            ..E5Options::default()
        },
        E5Options {
            max_batch: 0,
            ..E5Options::default()
        },
    ] {
        let varmap = candle_nn::VarMap::new();
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
        let result = E5MistralEmbedder::from_parts(
            &tiny(),
            tiny_mistral::tokenizer(),
            vb,
            &options,
            "x".into(),
        );
        assert!(matches!(result, Err(LanguageError::InvalidOption { .. })));
    }
}

/// The tensors of `varmap`, renamed by `rename`.
fn tensors(varmap: &candle_nn::VarMap, rename: impl Fn(&str) -> String) -> HashMap<String, Tensor> {
    let data = varmap.data().lock().unwrap();
    data.iter()
        .map(|(name, var)| (rename(name), var.as_tensor().clone()))
        .collect()
}

#[test]
fn both_checkpoint_layouts_load_the_same_model() {
    let (reference, varmap) = tiny_mistral::random_model(&tiny(), &E5Options::default());
    let names: Vec<String> = tensors(&varmap, str::to_owned).into_keys().collect();
    assert!(
        names.contains(&"embed_tokens.weight".to_owned()),
        "{names:?}"
    );
    assert!(names.contains(&"norm.weight".to_owned()));
    assert!(!names.iter().any(|name| name.starts_with("lm_head")));

    for prefix in ["", "model."] {
        let renamed = tensors(&varmap, |name| format!("{prefix}{name}"));
        let vb = VarBuilder::from_tensors(renamed, DType::F32, &Device::Cpu);
        let model = E5MistralEmbedder::from_parts(
            &tiny(),
            tiny_mistral::tokenizer(),
            vb,
            &E5Options::default(),
            "copy".to_owned(),
        )
        .unwrap_or_else(|err| panic!("prefix {prefix:?}: {err}"));
        for text in TEXTS {
            assert_eq!(model.embed(text).unwrap(), reference.embed(text).unwrap());
        }
    }

    // A checkpoint missing a tensor is a typed error, not a panic.
    let mut incomplete = tensors(&varmap, str::to_owned);
    incomplete.remove("layers.1.mlp.down_proj.weight");
    let vb = VarBuilder::from_tensors(incomplete, DType::F32, &Device::Cpu);
    let result = E5MistralEmbedder::from_parts(
        &tiny(),
        tiny_mistral::tokenizer(),
        vb,
        &E5Options::default(),
        "broken".to_owned(),
    );
    assert!(matches!(result, Err(LanguageError::Candle { .. })));
}

#[test]
fn a_model_directory_loads_through_the_generic_loader() {
    let (reference, varmap) = tiny_mistral::random_model(&tiny(), &E5Options::default());
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ilc-language-tiny-mistral");
    std::fs::create_dir_all(&dir).unwrap();
    let config = serde_json::json!({
        "model_type": "mistral", "architectures": ["MistralModel"],
        "vocab_size": 64, "hidden_size": 32, "intermediate_size": 64, "num_hidden_layers": 2,
        "num_attention_heads": 4, "num_key_value_heads": 2, "hidden_act": "silu",
        "max_position_embeddings": 4096, "rms_norm_eps": 1e-5, "rope_theta": 10000.0,
        "sliding_window": 8, "torch_dtype": "float32"
    });
    std::fs::write(dir.join("config.json"), config.to_string()).unwrap();
    tiny_mistral::tokenizer()
        .save(dir.join("tokenizer.json"), false)
        .unwrap();
    varmap.save(dir.join("model.safetensors")).unwrap();

    let source = ModelSource::parse(dir.to_str().unwrap()).unwrap();
    let loaded = ilc_language::load(&source, &Device::Cpu).unwrap();
    assert_eq!(loaded.dim(), 32);
    assert!(
        loaded.model_id().starts_with("ilc-language-tiny-mistral@"),
        "{}",
        loaded.model_id()
    );
    for text in TEXTS {
        let diff = max_abs_diff(
            &loaded.embed(text).unwrap(),
            &reference.embed(text).unwrap(),
        );
        assert!(diff < 1e-6, "{text:?}: {diff}");
    }
    // The BERT embedder refuses it with a typed error.
    let resolved = source.resolve().unwrap();
    let bert = ilc_language::BertEmbedder::load(
        &resolved,
        &ilc_language::BertOptions::default(),
        &Device::Cpu,
    );
    assert!(matches!(bert, Err(LanguageError::UnsupportedModel { .. })));
}

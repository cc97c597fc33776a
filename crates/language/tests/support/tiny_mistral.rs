//! A tiny Mistral decoder with random weights and a word-level tokenizer, built in memory, for
//! exercising the e5-mistral code path without the 14 GB checkpoint (tests and the bench).

use candle_core::{DType, Device};
use candle_nn::{VarBuilder, VarMap};
use candle_transformers::models::mistral;
use ilc_language::{E5MistralEmbedder, E5Options};
use tokenizers::Tokenizer;

/// Words the tokenizer knows, after `<unk>` (0), `<s>` (1) and `</s>` (2).
const WORDS: [&str; 29] = [
    "walk", "forward", "backward", "turn", "left", "right", "run", "stop", "for", "steps",
    "seconds", "then", "while", "step", "in", "place", "Instruct", "Query", ":", ",", "Given", "a",
    "command", "robot", "retrieve", "the", "same", "1", "2",
];

/// A word-level tokenizer splitting on whitespace and punctuation that prepends `<s>`, like
/// Mistral's (which does not append `</s>` either).
pub fn tokenizer() -> Tokenizer {
    let vocab: Vec<String> = ["<unk>", "<s>", "</s>"]
        .iter()
        .chain(WORDS.iter())
        .enumerate()
        .map(|(id, word)| format!("{word:?}: {id}"))
        .collect();
    let json = format!(
        r#"{{
  "version": "1.0", "truncation": null, "padding": null, "added_tokens": [],
  "normalizer": null, "pre_tokenizer": {{"type": "Whitespace"}}, "decoder": null,
  "post_processor": {{
    "type": "TemplateProcessing",
    "single": [{{"SpecialToken": {{"id": "<s>", "type_id": 0}}}}, {{"Sequence": {{"id": "A", "type_id": 0}}}}],
    "pair": [{{"SpecialToken": {{"id": "<s>", "type_id": 0}}}}, {{"Sequence": {{"id": "A", "type_id": 0}}}}, {{"Sequence": {{"id": "B", "type_id": 1}}}}],
    "special_tokens": {{"<s>": {{"id": "<s>", "ids": [1], "tokens": ["<s>"]}}}}
  }},
  "model": {{"type": "WordLevel", "vocab": {{{}}}, "unk_token": "<unk>"}}
}}"#,
        vocab.join(", ")
    );
    json.parse().expect("tiny tokenizer")
}

/// A Mistral configuration of the given width and depth (sliding window 8, vocabulary 64).
pub fn config(
    hidden: usize,
    intermediate: usize,
    layers: usize,
    heads: usize,
    kv_heads: usize,
) -> mistral::Config {
    mistral::Config {
        vocab_size: 64,
        hidden_size: hidden,
        intermediate_size: intermediate,
        num_hidden_layers: layers,
        num_attention_heads: heads,
        head_dim: None,
        num_key_value_heads: kv_heads,
        hidden_act: candle_nn::Activation::Silu,
        max_position_embeddings: 4096,
        rms_norm_eps: 1e-5,
        rope_theta: 10_000.0,
        sliding_window: Some(8),
        use_flash_attn: false,
    }
}

/// A randomly initialised embedder (F32, CPU) and the variables it was built from, named as in
/// a Hugging Face `MistralModel` checkpoint.
pub fn random_model(config: &mistral::Config, options: &E5Options) -> (E5MistralEmbedder, VarMap) {
    let varmap = VarMap::new();
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
    let model =
        E5MistralEmbedder::from_parts(config, tokenizer(), vb, options, "tiny-mistral".to_owned())
            .expect("tiny Mistral");
    (model, varmap)
}

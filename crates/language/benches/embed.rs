//! Embedding speed: all-MiniLM-L6-v2 per short command and per batch of 32, a cache hit, and the
//! e5-mistral cost (a tiny random Mistral, and one decoder layer at e5-mistral-7b's full width
//! from which the 32-layer cost is extrapolated).
//!
//! Run single-threaded, as the control loop would: `RAYON_NUM_THREADS=1 cargo bench -p
//! ilc-language --bench embed`. Inputs are built outside the timed closures.

#[path = "../tests/support/tiny_mistral.rs"]
mod tiny_mistral;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ilc_language::{
    BertEmbedder, BertEngine, BertOptions, CachedEmbedder, Device, E5Options, Embedder, ModelSource,
};

/// 32 short commands, as the data generator produces them.
const COMMANDS: [&str; 32] = [
    "walk forward",
    "walk backward",
    "step left",
    "step right",
    "turn left",
    "turn right",
    "run forward",
    "stop",
    "walk forward for 3 steps",
    "turn right for 4 seconds",
    "walk backward for 5 steps",
    "run forward for 2 seconds",
    "start running",
    "step in place",
    "walk forward while turning left",
    "run forward while turning right",
    "hop in place",
    "walk left for 2 steps",
    "walk right for 3 steps",
    "turn around",
    "run backward",
    "walk slowly",
    "walk quickly",
    "stop now",
    "turn left for 2 seconds",
    "walk forward for 2 steps then stop",
    "run forward for 3 seconds then walk backward",
    "step left then step right",
    "go forward",
    "move back",
    "keep walking",
    "halt",
];

fn minilm(engine: BertEngine) -> BertEmbedder {
    let dir = ModelSource::default_model()
        .and_then(|source| source.resolve())
        .unwrap_or_else(|err| panic!("{err}"));
    let options = BertOptions {
        engine,
        ..BertOptions::default()
    };
    BertEmbedder::load(&dir, &options, &Device::Cpu).unwrap_or_else(|err| panic!("{err}"))
}

fn bench_minilm(c: &mut Criterion) {
    let short = "walk forward for 3 steps";
    for (name, engine) in [
        ("minilm_native", BertEngine::Native),
        ("minilm_native_f16", BertEngine::NativeF16),
        ("minilm_candle", BertEngine::Candle),
    ] {
        let model = minilm(engine);
        let mut group = c.benchmark_group(name);
        group.throughput(Throughput::Elements(1));
        group.bench_function("embed_short_command", |b| {
            b.iter(|| model.embed(black_box(short)).expect("embed"))
        });
        group.throughput(Throughput::Elements(COMMANDS.len() as u64));
        group.bench_function("embed_batch_32", |b| {
            b.iter(|| {
                model
                    .embed_batch(black_box(&COMMANDS))
                    .expect("embed_batch")
            })
        });
        group.finish();
    }

    let model = minilm(BertEngine::Auto);
    let cached = CachedEmbedder::in_memory(&model);
    cached.embed_batch(&COMMANDS).expect("warm the cache");
    let mut group = c.benchmark_group("cache");
    group.throughput(Throughput::Elements(1));
    group.bench_function("hit_384d", |b| {
        b.iter(|| cached.embed(black_box(short)).expect("hit"))
    });
    group.finish();
}

fn bench_e5_mistral(c: &mut Criterion) {
    let mut group = c.benchmark_group("e5_mistral");
    let command = "walk forward for 2 steps then turn left";
    let (tiny, _) = tiny_mistral::random_model(
        &tiny_mistral::config(32, 64, 2, 4, 2),
        &E5Options::default(),
    );
    group.bench_function("tiny_2_layers_32_wide", |b| {
        b.iter(|| tiny.embed(black_box(command)).expect("embed"))
    });

    // One layer of e5-mistral-7b-instruct (hidden 4096, MLP 14336, 32 heads, 8 KV heads), F32:
    // 218 M of its 7.11 B parameters; the prompt is ~30 tokens, as the real instruction gives.
    let (layer, _) = tiny_mistral::random_model(
        &tiny_mistral::config(4096, 14336, 1, 32, 8),
        &E5Options::default(),
    );
    group.sample_size(10);
    group.bench_function("one_full_width_layer", |b| {
        b.iter(|| layer.embed(black_box(command)).expect("embed"))
    });
    group.finish();
}

criterion_group!(benches, bench_minilm, bench_e5_mistral);
criterion_main!(benches);

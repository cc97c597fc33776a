//! One full 50 Hz tick of the language stack without physics, single thread: the behavior
//! transformer's incremental step (paper sizes: 384-d tokens, 3 layers, 8 heads, FF 1024, KV
//! cache) plus the GRU policy's step. Prints p50 and p99 over ticks 0..300 of a command, for
//! the paper's attention over every tick since the command and for a 25-tick attention span;
//! and the same tick for 16 robots stepped together (batched lanes and a batch-16 policy step;
//! lane `l` starts a new command every 300 ticks, offset by `l * 300 / 16`, so the histories
//! average what the single-robot tick sees), whose time divided by 16 is what one robot's tick
//! costs in the batched evaluations.
//!
//! `default_stack/{as_trained,f32_kernel,f16_kernel,int8_kernel}` is the same full tick for the
//! default stack as the robot runs it (`assets/behavior/written57`: one-tick attention, no
//! layer norms, the progress code, 768-d order-aware embeddings; `assets/policy/ppo_finetune_averaged`:
//! the mirror-averaged GRU): the transformer as trained (candle), and its weights on the few-row
//! kernel in f32, f16 and int8 (`BehaviorTransformer::rounded`).
//!
//! `policy_step/{network_alone,mirror_averaged}` is the GRU policy's step alone for the mirror
//! fine-tune's weights, as they are and with `mirror_averaged` (the network run on the robot's
//! observation and on its mirror image in one batch of two): what the symmetric policy costs.
//!
//! `new_command/{one_encoder,default_ensemble_of_9}` is what a new command costs before its first
//! tick (the session's start: the instruction encoders' pass with a distilled student's adapter
//! [1024]), for one instruction encoder of the default's sizes (random weights) and for the
//! default transformer itself, an ensemble of nine (`BehaviorConfig::instruction_encoders`);
//! it is paid once per command, not per tick.
//!
//! `memory_floor/read_transformer_weights` reads as many f32 values as the transformer has
//! parameters, once per iteration: a batch-1 step multiplies every weight once, so no
//! implementation of the step on this core can be faster than streaming its weights.

use std::hint::black_box;
use std::time::{Duration, Instant};

use candle_core::{DType, Device};
use candle_nn::{VarBuilder, VarMap};
use criterion::{Criterion, criterion_group, criterion_main};
use ilc_behavior::demonstrations::STATE_DIM;
use ilc_behavior::training::TrainedBehavior;
use ilc_behavior::transformer::{BehaviorConfig, BehaviorTransformer, Precision};
use ilc_policy::{GruPolicy, LocomotionPolicy, VelocityCommand};
use ilc_sim::{CassieModel, CassieSim, CassieState, RobotSim, SimConfig};

/// Runs `tick` once, keeps its duration in `samples` and returns it.
fn timed(samples: &mut Vec<Duration>, tick: impl FnOnce()) -> Duration {
    let start = Instant::now();
    tick();
    let elapsed = start.elapsed();
    samples.push(elapsed);
    elapsed
}

/// Benches one full tick (`transformer`'s step with `features`, then `policy`'s) under `name`,
/// a new command every 300 ticks, and prints p50 and p99.
fn bench_full_tick(
    c: &mut Criterion,
    name: &str,
    transformer: &BehaviorTransformer,
    features: &[f32],
    policy: &mut GruPolicy,
    state: &CassieState,
) {
    let embedding = vec![0.05f32; transformer.config().embedding_dim];
    let command = VelocityCommand::new(0.8, 0.0, 0.0);
    let mut samples = Vec::new();
    c.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut session = transformer.session(&embedding).expect("session");
            for k in 0..iters {
                if k % 300 == 0 {
                    session = transformer.session(&embedding).expect("session");
                }
                total += timed(&mut samples, || {
                    black_box(session.step(black_box(features)).expect("step"));
                    black_box(policy.act(black_box(state), 0.3, &command).expect("act"));
                });
            }
            total
        });
    });
    samples.sort();
    if !samples.is_empty() {
        let p = |q: f64| samples[((samples.len() - 1) as f64 * q) as usize];
        println!(
            "{name}: full tick over {} ticks: p50 {:?}, p99 {:?}",
            samples.len(),
            p(0.5),
            p(0.99)
        );
    }
}

fn full_tick(c: &mut Criterion) {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut policy = GruPolicy::load(&assets.join("policy")).expect("shipped policy");
    let model = CassieModel::embedded().expect("model");
    let sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let state = sim.measured_state().clone();
    let features = vec![0.1f32; STATE_DIM];
    for (name, attention_ticks) in [
        ("transformer_step_plus_policy_step", None),
        (
            "transformer_step_plus_policy_step/attention_25_ticks",
            Some(25),
        ),
    ] {
        let varmap = VarMap::new();
        let config = BehaviorConfig {
            attention_ticks,
            ..BehaviorConfig::paper(384, "sentence-transformers/all-MiniLM-L6-v2", STATE_DIM)
        };
        let transformer = BehaviorTransformer::new(
            config,
            VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu),
        )
        .expect("transformer");
        bench_full_tick(c, name, &transformer, &features, &mut policy, &state);
    }
    let mut default_policy =
        GruPolicy::load(&assets.join("policy/ppo_finetune_averaged")).expect("default policy");
    let default_behavior = default_transformer();
    let features = vec![0.1f32; default_behavior.model.config().state_dim];
    bench_full_tick(
        c,
        "default_stack/as_trained",
        &default_behavior.model,
        &features,
        &mut default_policy,
        &state,
    );
    for (name, precision) in [
        ("default_stack/f32_kernel", Precision::F32),
        ("default_stack/f16_kernel", Precision::F16),
        ("default_stack/int8_kernel", Precision::Int8),
    ] {
        let rounded = default_behavior
            .model
            .rounded(precision)
            .expect("rounded transformer");
        bench_full_tick(c, name, &rounded, &features, &mut default_policy, &state);
    }
}

fn policy_step(c: &mut Criterion) {
    let policy_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/policy/ppo_finetune_mirror");
    let shipped = GruPolicy::load(&policy_dir).expect("mirror fine-tune policy");
    let tensors =
        candle_core::safetensors::load(policy_dir.join("policy.safetensors"), &Device::Cpu)
            .expect("weights");
    let model = CassieModel::embedded().expect("model");
    let sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let state = sim.measured_state().clone();
    let command = VelocityCommand::new(0.8, 0.0, 0.0);
    for (name, mirror_averaged) in [
        ("policy_step/network_alone", false),
        ("policy_step/mirror_averaged", true),
    ] {
        let mut config = shipped.config().clone();
        config.mirror_averaged = mirror_averaged;
        let mut policy = GruPolicy::from_tensors(config, tensors.clone(), "bench").expect("policy");
        c.bench_function(name, |b| {
            b.iter(|| black_box(policy.act(black_box(&state), 0.3, &command).expect("act")));
        });
    }
}

/// The default stack's transformer, as shipped.
fn default_transformer() -> TrainedBehavior {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    TrainedBehavior::load(&assets.join("behavior/written57")).expect("default transformer")
}

fn new_command(c: &mut Criterion) {
    let default_behavior = default_transformer();
    let default_config = default_behavior.model.config().clone();
    let varmap = VarMap::new();
    let one_encoder = BehaviorTransformer::new(
        BehaviorConfig {
            instruction_encoders: 1,
            ..default_config.clone()
        },
        VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu),
    )
    .expect("transformer");
    let embedding = vec![0.05f32; default_config.embedding_dim];
    for (name, transformer) in [
        ("new_command/one_encoder", &one_encoder),
        ("new_command/default_ensemble_of_9", &default_behavior.model),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| black_box(transformer.session(black_box(&embedding)).expect("session")))
        });
    }
}

fn memory_floor(c: &mut Criterion) {
    let varmap = VarMap::new();
    let config = BehaviorConfig::paper(384, "sentence-transformers/all-MiniLM-L6-v2", STATE_DIM);
    BehaviorTransformer::new(
        config,
        VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu),
    )
    .expect("transformer");
    let parameters: usize = varmap.all_vars().iter().map(|v| v.elem_count()).sum();
    let weights: Vec<f32> = (0..parameters).map(|i| (i % 7) as f32).collect();
    println!(
        "transformer parameters: {parameters} ({:.1} MB in f32)",
        parameters as f64 * 4e-6
    );
    c.bench_function("memory_floor/read_transformer_weights", |b| {
        b.iter(|| {
            let mut lanes = [0f32; 64];
            for chunk in black_box(&weights).chunks_exact(64) {
                for (lane, value) in lanes.iter_mut().zip(chunk) {
                    *lane += value;
                }
            }
            black_box(lanes)
        });
    });
}

fn sixteen_lanes(c: &mut Criterion) {
    let lanes = 16;
    let policy_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/policy");
    let mut policy = GruPolicy::load(&policy_dir).expect("shipped policy");
    policy.set_batch_size(lanes).expect("batch");
    let model = CassieModel::embedded().expect("model");
    let sim = CassieSim::new(&model, SimConfig::nominal()).expect("sim");
    let state = sim.measured_state().clone();
    let command = VelocityCommand::new(0.8, 0.0, 0.0);
    let inputs = vec![(&state, 0.3, command); lanes];
    let varmap = VarMap::new();
    let config = BehaviorConfig::paper(384, "sentence-transformers/all-MiniLM-L6-v2", STATE_DIM);
    let transformer = BehaviorTransformer::new(
        config,
        VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu),
    )
    .expect("transformer");
    let embedding = vec![0.05f32; 384];
    let features = vec![0.1f32; lanes * STATE_DIM];
    let mut batch = transformer.lanes(lanes).expect("lanes");
    let mut tick = 0usize;
    let mut samples = Vec::new();
    c.bench_function("sixteen_lanes/transformer_step_plus_policy_step", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                for lane in 0..lanes {
                    if (tick + lane * 300 / lanes).is_multiple_of(300) {
                        batch
                            .set_instruction(lane, &embedding)
                            .expect("instruction");
                    }
                }
                tick += 1;
                total += timed(&mut samples, || {
                    black_box(batch.step(black_box(&features)).expect("step"));
                    black_box(policy.act_batch(black_box(&inputs)).expect("act"));
                });
            }
            total
        });
    });
    samples.sort();
    if !samples.is_empty() {
        let p50 = samples[(samples.len() - 1) / 2];
        println!(
            "sixteen lanes: tick p50 {p50:?} for {lanes} robots, {:?} per robot",
            p50 / lanes as u32
        );
    }
}

criterion_group!(
    benches,
    full_tick,
    policy_step,
    new_command,
    memory_floor,
    sixteen_lanes
);
criterion_main!(benches);

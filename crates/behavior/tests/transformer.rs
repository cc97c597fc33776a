//! The behavior transformer: incremental inference with the key/value cache equals the full
//! causal forward, batched lanes equal one session per lane, shapes follow the paper, and the
//! loss falls on a learnable toy problem.

use candle_core::{DType, Device, Tensor};
use candle_nn::{Optimizer, VarMap};
use ilc_behavior::transformer::{
    BehaviorConfig, BehaviorSession, BehaviorTransformer, HeadLogits, Precision, all_heads_correct,
    loss, tick_logits,
};
use ilc_policy::optim::{SeededVarMap, sorted_vars};

fn small() -> BehaviorConfig {
    BehaviorConfig {
        part_dim: 16,
        encoder_hidden: 32,
        layers: 2,
        heads: 4,
        feed_forward: 64,
        context: 12,
        ..BehaviorConfig::paper(8, "test", 5)
    }
}

/// A transformer of `config` with seeded weights, and the variables it was built in.
fn seeded(config: BehaviorConfig) -> anyhow::Result<(VarMap, BehaviorTransformer)> {
    let varmap = VarMap::new();
    let model = BehaviorTransformer::new(
        config,
        SeededVarMap::var_builder(&varmap, 7, DType::F32, &Device::Cpu),
    )?;
    Ok((varmap, model))
}

/// Feeds `states` (ticks of 5 values) to a session of `model` tick by tick, checks each
/// tick's logits against the full forward, and returns the full logits and the session.
fn session_equals_forward<'a>(
    model: &'a BehaviorTransformer,
    embedding: &[f32],
    states: &[f32],
) -> anyhow::Result<(HeadLogits, BehaviorSession<'a>)> {
    let device = Device::Cpu;
    let t = states.len() / 5;
    let full = model.forward(
        &Tensor::from_slice(embedding, (1, embedding.len()), &device)?,
        &Tensor::from_slice(states, (1, t, 5), &device)?,
    )?;
    let mut session = model.session(embedding)?;
    for tick in 0..t {
        let step = session.step_logits(&states[tick * 5..tick * 5 + 5])?;
        for (e, g) in tick_logits(&full, tick)?
            .iter()
            .zip(&tick_logits(&step, 0)?)
        {
            let diff = e.sub(g)?.abs()?.max_all()?.to_scalar::<f32>()?;
            assert!(diff < 1e-4, "tick {tick}: {diff}");
        }
    }
    Ok((full, session))
}

#[test]
fn windows_keep_their_positions_and_rows_stay_independent() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let (_, model) = seeded(small())?;
    let embedding: Vec<f32> = (0..16).map(|i| (i as f32 * 0.3).sin()).collect();
    let embedding = Tensor::from_slice(&embedding, (2, 8), &device)?;
    let t = 6;
    let states: Vec<f32> = (0..2 * t * 5).map(|i| (i as f32 * 0.17).cos()).collect();
    let states = Tensor::from_slice(&states, (2, t, 5), &device)?;
    let from_zero = Tensor::arange(0u32, t as u32, &device)?
        .unsqueeze(0)?
        .repeat((2, 1))?;
    let max_diff = |a: &Tensor, b: &Tensor| -> anyhow::Result<f32> {
        Ok(a.sub(b)?.abs()?.max_all()?.to_scalar::<f32>()?)
    };
    // Positions 0..T are the plain forward.
    let plain = model.forward(&embedding, &states)?;
    let at_zero = model.forward_at(&embedding, &states, &from_zero)?;
    assert!(max_diff(&plain.x, &at_zero.x)? < 1e-6);
    // Row 1 moved to ticks 4..10 of its command: row 0 is unchanged, row 1 is not.
    let shifted: Vec<u32> = (0..t as u32).chain(4..4 + t as u32).collect();
    let shifted = Tensor::from_vec(shifted, (2, t), &device)?;
    let moved = model.forward_at(&embedding, &states, &shifted)?;
    assert!(max_diff(&plain.x.narrow(0, 0, 1)?, &moved.x.narrow(0, 0, 1)?)? < 1e-6);
    assert!(max_diff(&plain.x.narrow(0, 1, 1)?, &moved.x.narrow(0, 1, 1)?)? > 1e-4);
    Ok(())
}

#[test]
fn without_the_position_code_only_the_states_tell_ticks_apart() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let embedding = Tensor::from_slice(
        &[0.3f32, -0.2, 0.5, 0.1, 0.0, 0.7, -0.4, 0.2],
        (1, 8),
        &device,
    )?;
    // The same state at ticks 0 and 5 of a command, each tick attending only to itself.
    let state: Vec<f32> = (0..5).map(|i| (i as f32 * 0.4).cos()).collect();
    let states = Tensor::from_slice(&state, (1, 1, 5), &device)?;
    let at = |model: &BehaviorTransformer, tick: u32| -> anyhow::Result<Tensor> {
        let position = Tensor::from_slice(&[tick], (1, 1), &device)?;
        Ok(model.forward_at(&embedding, &states, &position)?.stop)
    };
    let gap = |model: &BehaviorTransformer| -> anyhow::Result<f32> {
        Ok(at(model, 0)?
            .sub(&at(model, 5)?)?
            .abs()?
            .max_all()?
            .to_scalar::<f32>()?)
    };
    let span_one = BehaviorConfig {
        attention_ticks: Some(1),
        ..small()
    };
    let (_, with_code) = seeded(span_one.clone())?;
    let (_, without_code) = seeded(BehaviorConfig {
        position_code: false,
        ..span_one
    })?;
    assert!(gap(&with_code)? > 1e-4);
    assert!(gap(&without_code)? < 1e-6);
    Ok(())
}

#[test]
fn without_layer_norms_there_are_no_norm_weights_and_a_session_equals_the_forward()
-> anyhow::Result<()> {
    let (varmap, model) = seeded(BehaviorConfig {
        layer_norm: false,
        ..small()
    })?;
    let names: Vec<String> = varmap.data().lock().unwrap().keys().cloned().collect();
    assert!(names.iter().all(|name| !name.contains("norm")), "{names:?}");
    assert!(
        names.iter().any(|name| name.starts_with("block0")),
        "{names:?}"
    );
    let (_, with_norms) = seeded(small())?;
    let embedding: Vec<f32> = (0..8).map(|i| (i as f32 * 0.3).sin()).collect();
    let states: Vec<f32> = (0..6 * 5).map(|i| (i as f32 * 0.17).cos()).collect();
    let (plain, _) = session_equals_forward(&model, &embedding, &states)?;
    let (normed, _) = session_equals_forward(&with_norms, &embedding, &states)?;
    assert!(
        plain
            .x
            .sub(&normed.x)?
            .abs()?
            .max_all()?
            .to_scalar::<f32>()?
            > 1e-4
    );
    Ok(())
}

#[test]
fn a_session_with_an_attention_span_equals_the_banded_forward() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let (_, model) = seeded(BehaviorConfig {
        attention_ticks: Some(4),
        ..small()
    })?;
    let embedding: Vec<f32> = (0..8).map(|i| (i as f32 * 0.3).sin()).collect();
    let t = 10;
    let states: Vec<f32> = (0..t * 5).map(|i| (i as f32 * 0.17).cos()).collect();
    let (full, _) = session_equals_forward(&model, &embedding, &states)?;
    // Each layer looks 3 ticks back, so after two layers tick 0 reaches tick 6 and no further.
    let mut changed = states.clone();
    changed[..5].fill(3.0);
    let other = model.forward(
        &Tensor::from_slice(&embedding, (1, 8), &device)?,
        &Tensor::from_slice(&changed, (1, t, 5), &device)?,
    )?;
    let gap = |from: usize, to: usize| -> anyhow::Result<f32> {
        let part = |l: &HeadLogits| l.x.narrow(1, from, to - from);
        Ok(part(&full)?
            .sub(&part(&other)?)?
            .abs()?
            .max_all()?
            .to_scalar::<f32>()?)
    };
    assert!(gap(6, 7)? > 1e-6);
    assert!(gap(7, t)? < 1e-6, "{}", gap(7, t)?);
    Ok(())
}

/// A one-tick span runs each layer on the token's own value (no queries, keys or softmax): each
/// tick must give what the attention of a full-attention model with the same weights gives
/// over that one tick, also after training steps (through the value rows, a view of the
/// query-key-value weights) have changed them.
#[test]
fn a_one_tick_span_equals_attention_over_one_tick_before_and_after_training() -> anyhow::Result<()>
{
    let device = Device::Cpu;
    let (varmap, one_tick) = seeded(BehaviorConfig {
        attention_ticks: Some(1),
        ..small()
    })?;
    let full_attention = BehaviorTransformer::new(
        small(),
        candle_nn::VarBuilder::from_varmap(&varmap, DType::F32, &device),
    )?;
    let embedding: Vec<f32> = (0..8).map(|i| (i as f32 * 0.3).sin()).collect();
    let e = Tensor::from_slice(&embedding, (1, 8), &device)?;
    let t = 6;
    let states: Vec<f32> = (0..t * 5).map(|i| (i as f32 * 0.17).cos()).collect();
    let compare = || -> anyhow::Result<Vec<f32>> {
        let mut session = one_tick.session(&embedding)?;
        let mut stop_logits = Vec::new();
        for tick in 0..t {
            let state = &states[tick * 5..tick * 5 + 5];
            let alone = full_attention.forward_at(
                &e,
                &Tensor::from_slice(state, (1, 1, 5), &device)?,
                &Tensor::from_slice(&[tick as u32], (1, 1), &device)?,
            )?;
            let step = session.step_logits(state)?;
            for (a, b) in tick_logits(&alone, 0)?.iter().zip(&tick_logits(&step, 0)?) {
                let diff = a.sub(b)?.abs()?.max_all()?.to_scalar::<f32>()?;
                assert!(diff < 1e-5, "tick {tick}: {diff}");
            }
            stop_logits.extend(step.stop.flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(stop_logits)
    };
    let before = compare()?;
    let s = Tensor::from_slice(&states, (1, t, 5), &device)?;
    let class = |n: u32| Tensor::from_vec((0..t as u32).map(|i| i % n).collect(), (1, t), &device);
    let targets = [class(4)?, class(3)?, class(3)?, class(2)?];
    let weights = Tensor::ones((1, t), DType::F32, &device)?;
    // The value rows learn through the view.
    let grads = loss(&one_tick.forward(&e, &s)?, &targets, &weights)?.backward()?;
    let d = small().model_dim();
    for layer in 0..small().layers {
        let name = format!("block{layer}.qkv.weight");
        let var = varmap
            .data()
            .lock()
            .map_err(|_| anyhow::anyhow!("poisoned"))?
            .get(&name)
            .cloned()
            .ok_or_else(|| anyhow::anyhow!("no {name}"))?;
        let grad = grads
            .get(&var)
            .ok_or_else(|| anyhow::anyhow!("{name} gets no gradient"))?;
        let value_rows = grad
            .narrow(0, 2 * d, d)?
            .abs()?
            .sum_all()?
            .to_scalar::<f32>()?;
        assert!(value_rows > 0.0, "{name}: the value rows get no gradient");
    }
    let mut opt = candle_nn::AdamW::new(
        sorted_vars(&varmap)?,
        candle_nn::ParamsAdamW {
            lr: 1e-2,
            weight_decay: 0.0,
            ..Default::default()
        },
    )?;
    for _ in 0..5 {
        opt.backward_step(&loss(&one_tick.forward(&e, &s)?, &targets, &weights)?)?;
    }
    let after = compare()?;
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1e-3, "training did not change the logits ({moved})");
    Ok(())
}

#[test]
fn a_rounded_network_keeps_the_logits_within_its_rounding() -> anyhow::Result<()> {
    // Largest logit change allowed, as a share of the largest logit.
    let allowed = [
        (Precision::F32, 1e-5),
        (Precision::F16, 5e-3),
        (Precision::Int8, 5e-2),
    ];
    for attention_ticks in [None, Some(1)] {
        let (_, model) = seeded(BehaviorConfig {
            attention_ticks,
            ..small()
        })?;
        for (precision, share) in allowed {
            let rounded = model.rounded(precision)?;
            assert!(rounded.rounded(precision).is_err(), "rounded twice");
            let embedding: Vec<f32> = (0..8).map(|i| (i as f32 * 0.3).sin()).collect();
            let (mut trained, mut kernel) =
                (model.session(&embedding)?, rounded.session(&embedding)?);
            let (mut largest_logit, mut largest_gap) = (0f32, 0f32);
            for tick in 0..16 {
                let state: Vec<f32> = (0..5)
                    .map(|i| (i as f32 + tick as f32 * 0.4).cos())
                    .collect();
                let (a, b) = (trained.step_logits(&state)?, kernel.step_logits(&state)?);
                for (a, b) in [
                    (&a.x, &b.x),
                    (&a.y, &b.y),
                    (&a.turn, &b.turn),
                    (&a.stop, &b.stop),
                ] {
                    largest_logit = largest_logit.max(a.abs()?.max_all()?.to_scalar::<f32>()?);
                    largest_gap = largest_gap.max(a.sub(b)?.abs()?.max_all()?.to_scalar::<f32>()?);
                }
            }
            eprintln!(
                "{attention_ticks:?} {precision:?}: {}",
                largest_gap / largest_logit
            );
            if precision != Precision::F32 {
                assert!(largest_gap > 0.0, "{precision:?}: nothing was rounded");
            }
            assert!(
                largest_gap <= share * largest_logit,
                "{attention_ticks:?} {precision:?}: logits up to {largest_logit} moved by {largest_gap}"
            );
        }
    }
    Ok(())
}

#[test]
fn kv_cache_session_equals_full_causal_forward() -> anyhow::Result<()> {
    let (_, model) = seeded(small())?;
    let embedding: Vec<f32> = (0..8).map(|i| (i as f32 * 0.3).sin()).collect();
    let t = 10;
    let states: Vec<f32> = (0..t * 5).map(|i| (i as f32 * 0.17).cos()).collect();
    let (_, mut session) = session_equals_forward(&model, &embedding, &states)?;
    // Past the context the session slides: two sessions whose first ticks differ forget the
    // difference once every layer's cached keys postdate it (layers x context ticks).
    let mut other = model.session(&embedding)?;
    let context = small().context;
    let state_at = |tick: usize| &states[(tick % t) * 5..(tick % t) * 5 + 5];
    let mut gap_early = 0.0;
    let mut gap_late = 0.0;
    for tick in 0..(small().layers + 1) * context {
        let a = session.step_logits(state_at(tick + t))?;
        let b = if tick < 3 {
            other.step_logits(&[9.0; 5])?
        } else {
            other.step_logits(state_at(tick + t))?
        };
        let gap = a.x.sub(&b.x)?.abs()?.max_all()?.to_scalar::<f32>()?;
        if tick == context - 1 {
            gap_early = gap;
        }
        gap_late = gap;
    }
    assert!(
        gap_early > 1e-3,
        "within the context the first ticks matter"
    );
    assert!(gap_late < 1e-5, "past it they are forgotten: {gap_late}");
    assert_eq!(session.ticks(), t + 3 * context);
    assert!(
        model.session(&[0.0; 3]).is_err(),
        "a wrong embedding size is refused"
    );
    Ok(())
}

#[test]
fn the_paper_sizes_build_and_the_loss_falls_on_a_toy_task() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let paper = BehaviorConfig::paper(384, "sentence-transformers/all-MiniLM-L6-v2", 42);
    assert_eq!(paper.model_dim(), 384);
    let (varmap, model) = seeded(small())?;
    // Toy: the x-class is the sign of embedding[0]; the stop flag turns on at tick 5.
    let (b, t) = (8, 10);
    let embedding: Vec<f32> = (0..b * 8)
        .map(|i| if (i / 8) % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let states: Vec<f32> = (0..b * t * 5)
        .map(|i| ((i % (t * 5)) / 5) as f32 / t as f32)
        .collect();
    let x: Vec<u32> = (0..b * t)
        .map(|i| if (i / t) % 2 == 0 { 2 } else { 0 })
        .collect();
    let ones: Vec<u32> = vec![1; b * t];
    let stop: Vec<u32> = (0..b * t).map(|i| u32::from(i % t >= 5)).collect();
    let targets = [
        Tensor::from_vec(x, (b, t), &device)?,
        Tensor::from_vec(ones.clone(), (b, t), &device)?,
        Tensor::from_vec(ones, (b, t), &device)?,
        Tensor::from_vec(stop, (b, t), &device)?,
    ];
    let weights = Tensor::ones((b, t), DType::F32, &device)?;
    let e = Tensor::from_vec(embedding, (b, 8), &device)?;
    let s = Tensor::from_vec(states, (b, t, 5), &device)?;
    let mut opt = candle_nn::AdamW::new(
        sorted_vars(&varmap)?,
        candle_nn::ParamsAdamW {
            lr: 3e-3,
            weight_decay: 0.0,
            ..Default::default()
        },
    )?;
    let first = loss(&model.forward(&e, &s)?, &targets, &weights)?.to_scalar::<f32>()?;
    for _ in 0..300 {
        let l = loss(&model.forward(&e, &s)?, &targets, &weights)?;
        opt.backward_step(&l)?;
    }
    let logits = model.forward(&e, &s)?;
    let last = loss(&logits, &targets, &weights)?.to_scalar::<f32>()?;
    let accuracy = all_heads_correct(&logits, &targets)?
        .mean_all()?
        .to_scalar::<f32>()?;
    assert!(last < first * 0.2, "loss {first} -> {last}");
    assert!(accuracy > 0.95, "accuracy {accuracy}");
    Ok(())
}

/// The regression test of two silent cuts: candle-nn's fused layer norm and softmax record no
/// backward op, so a model that took them trained only its output heads.
#[test]
fn every_weight_learns_through_the_layer_norms_and_inference_equals_training() -> anyhow::Result<()>
{
    let device = Device::Cpu;
    assert!(small().layer_norm);
    let (varmap, model) = seeded(small())?;
    let (b, t) = (3, 4);
    let e = Tensor::from_vec(
        (0..b * 8).map(|i| (i as f32 * 0.7).sin()).collect(),
        (b, 8),
        &device,
    )?;
    let s = Tensor::from_vec(
        (0..b * t * 5).map(|i| (i as f32 * 0.3).cos()).collect(),
        (b, t, 5),
        &device,
    )?;
    let class =
        |n: u32| Tensor::from_vec((0..b * t).map(|i| i as u32 % n).collect(), (b, t), &device);
    let targets = [class(4)?, class(3)?, class(3)?, class(2)?];
    let weights = Tensor::ones((b, t), DType::F32, &device)?;
    let training = model.forward(&e, &s)?;
    let grads = loss(&training, &targets, &weights)?.backward()?;
    let vars = varmap
        .data()
        .lock()
        .map_err(|_| anyhow::anyhow!("poisoned"))?
        .clone();
    assert!(vars.keys().any(|name| name.contains("norm")));
    for (name, var) in &vars {
        let grad = grads
            .get(var)
            .ok_or_else(|| anyhow::anyhow!("{name} gets no gradient"))?;
        let size = grad.abs()?.sum_all()?.to_scalar::<f32>()?;
        assert!(size > 0.0, "{name}: zero gradient");
        if name.ends_with("qkv.weight") {
            // The query and key rows learn only through the attention's softmax.
            let d = small().model_dim();
            let queries_keys = grad.narrow(0, 0, 2 * d)?.abs()?.sum_all()?;
            assert!(
                queries_keys.to_scalar::<f32>()? > 0.0,
                "{name}: queries and keys get no gradient"
            );
        }
    }
    // The same weights without a graph (as loaded from a file) take the fused kernel.
    let loaded: std::collections::HashMap<String, Tensor> = vars
        .iter()
        .map(|(name, var)| (name.clone(), var.as_tensor().detach()))
        .collect();
    let inference = BehaviorTransformer::new(
        small(),
        candle_nn::VarBuilder::from_tensors(loaded, DType::F32, &device),
    )?
    .forward(&e, &s)?;
    for (a, b) in [
        (&training.x, &inference.x),
        (&training.y, &inference.y),
        (&training.turn, &inference.turn),
        (&training.stop, &inference.stop),
    ] {
        let diff = a.sub(b)?.abs()?.max_all()?.to_scalar::<f32>()?;
        assert!(
            diff < 1e-4,
            "training and inference forwards differ by {diff}"
        );
    }
    Ok(())
}

/// What happens to one lane at one tick of [`lanes_run`].
#[derive(Clone, Copy)]
enum LaneEvent {
    /// A new command whose embedding is made from this seed.
    Instruct(f32),
    /// No command any more.
    Clear,
}

fn embedding_of(seed: f32) -> Vec<f32> {
    (0..8).map(|i| (i as f32 * seed).sin()).collect()
}

fn state_of(lane_seed: f32, tick: usize) -> Vec<f32> {
    (0..5)
        .map(|i| (i as f32 * 0.37 + tick as f32 * lane_seed).cos())
        .collect()
}

/// Runs one lane per entry of `events` (its (tick, event) list; its states from
/// `state_seeds[lane]`) for `ticks` ticks; returns per tick per lane the four heads' logits
/// concatenated (`None` without a command).
fn lanes_run(
    model: &BehaviorTransformer,
    ticks: usize,
    events: &[Vec<(usize, LaneEvent)>],
    state_seeds: &[f32],
) -> anyhow::Result<Vec<Vec<Option<Vec<f32>>>>> {
    let lanes = events.len();
    let mut batch = model.lanes(lanes)?;
    let mut active = vec![false; lanes];
    let mut out = Vec::new();
    for tick in 0..ticks {
        for (lane, lane_events) in events.iter().enumerate() {
            for (_, event) in lane_events.iter().filter(|(t, _)| *t == tick) {
                match *event {
                    LaneEvent::Instruct(seed) => {
                        batch.set_instruction(lane, &embedding_of(seed))?;
                        active[lane] = true;
                    }
                    LaneEvent::Clear => {
                        batch.clear(lane);
                        active[lane] = false;
                    }
                }
            }
        }
        let states: Vec<f32> = state_seeds
            .iter()
            .flat_map(|&seed| state_of(seed, tick))
            .collect();
        let logits = batch.step_logits(&states)?;
        let heads = [&logits.x, &logits.y, &logits.turn, &logits.stop]
            .map(|l| l.squeeze(1).and_then(|l| l.to_vec2::<f32>()));
        let [x, y, turn, stop] = heads;
        let (x, y, turn, stop) = (x?, y?, turn?, stop?);
        out.push(
            (0..lanes)
                .map(|lane| {
                    active[lane].then(|| {
                        [&x[lane], &y[lane], &turn[lane], &stop[lane]]
                            .into_iter()
                            .flatten()
                            .copied()
                            .collect()
                    })
                })
                .collect(),
        );
    }
    Ok(out)
}

/// One [`BehaviorSession`] per command of `events`, fed the same states as [`lanes_run`]'s
/// lane with `state_seed`: the logits it should give at each tick.
fn sessions_run(
    model: &BehaviorTransformer,
    ticks: usize,
    events: &[(usize, LaneEvent)],
    state_seed: f32,
) -> anyhow::Result<Vec<Option<Vec<f32>>>> {
    let mut session = None;
    let mut out = Vec::new();
    for tick in 0..ticks {
        for (_, event) in events.iter().filter(|(t, _)| *t == tick) {
            session = match *event {
                LaneEvent::Instruct(seed) => Some(model.session(&embedding_of(seed))?),
                LaneEvent::Clear => None,
            };
        }
        out.push(match session.as_mut() {
            None => None,
            Some(s) => {
                let l = s.step_logits(&state_of(state_seed, tick))?;
                let mut row = Vec::new();
                for head in [&l.x, &l.y, &l.turn, &l.stop] {
                    row.extend(head.flatten_all()?.to_vec1::<f32>()?);
                }
                Some(row)
            }
        });
    }
    Ok(out)
}

#[test]
fn lanes_equal_one_session_per_lane_and_do_not_see_each_other() -> anyhow::Result<()> {
    use LaneEvent::{Clear, Instruct};
    let ticks = 30;
    // Lane 0 runs past the 12-tick context before its second command; lane 1 has no command
    // for 5 ticks; lane 2's command is removed at tick 20.
    let events = vec![
        vec![(0, Instruct(0.3)), (16, Instruct(0.9))],
        vec![(5, Instruct(1.7))],
        vec![(2, Instruct(2.3)), (20, Clear), (25, Instruct(0.3))],
    ];
    let seeds = [0.11, 0.23, 0.31];
    for attention_ticks in [None, Some(4), Some(1)] {
        let (_, model) = seeded(BehaviorConfig {
            attention_ticks,
            ..small()
        })?;
        let batched = lanes_run(&model, ticks, &events, &seeds)?;
        for (lane, lane_events) in events.iter().enumerate() {
            let expected = sessions_run(&model, ticks, lane_events, seeds[lane])?;
            for tick in 0..ticks {
                match (&expected[tick], &batched[tick][lane]) {
                    (None, None) => {}
                    (Some(e), Some(g)) => {
                        let diff = e
                            .iter()
                            .zip(g)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f32::max);
                        assert!(
                            diff < 1e-4,
                            "{attention_ticks:?} lane {lane} tick {tick}: {diff}"
                        );
                    }
                    _ => panic!("lane {lane} tick {tick}: a command where there is none"),
                }
            }
        }
        // Lane 0's episode moved to lane 2 beside other episodes gives bit-identical logits.
        let moved = vec![
            vec![(3, Instruct(1.1))],
            vec![(0, Instruct(0.5)), (7, Clear)],
            events[0].clone(),
        ];
        let beside_others = lanes_run(&model, ticks, &moved, &[0.7, 0.05, seeds[0]])?;
        for tick in 0..ticks {
            assert_eq!(batched[tick][0], beside_others[tick][2], "tick {tick}");
        }
    }
    let (_, model) = seeded(small())?;
    let mut batch = model.lanes(2)?;
    assert!(batch.step(&[0.0; 9]).is_err(), "9 values for 2 lanes of 5");
    assert!(batch.set_instruction(2, &embedding_of(0.3)).is_err());
    assert!(batch.set_instruction(0, &[0.0; 7]).is_err());
    assert!(model.lanes(0).is_err());
    Ok(())
}

//! The behavior transformer: incremental inference with the key/value cache equals the full
//! causal forward, shapes follow the paper, and the loss falls on a learnable toy problem.

use candle_core::{DType, Device, Tensor};
use candle_nn::{Optimizer, VarMap};
use ilc_behavior::transformer::{
    BehaviorConfig, BehaviorSession, BehaviorTransformer, HeadLogits, all_heads_correct, loss,
    tick_logits,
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

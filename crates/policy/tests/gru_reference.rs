//! The actor's GRU step against a plain-Rust f64 implementation of PyTorch's GRU equations
//! (gate order r, z, n; `n = tanh(W_in x + b_in + r * (W_hn h + b_hn))`,
//! `h' = (1 - z) * n + z * h`), on random weights.

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use ilc_policy::network::Actor;

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn matvec(w: &[Vec<f32>], x: &[f64], row0: usize, rows: usize) -> Vec<f64> {
    (row0..row0 + rows)
        .map(|r| w[r].iter().zip(x).map(|(a, b)| *a as f64 * b).sum())
        .collect()
}

fn reference_gru(
    w_ih: &[Vec<f32>],
    w_hh: &[Vec<f32>],
    b_ih: &[f32],
    b_hh: &[f32],
    x: &[f64],
    h: &[f64],
) -> Vec<f64> {
    let n = h.len();
    let gi: Vec<Vec<f64>> = (0..3).map(|g| matvec(w_ih, x, g * n, n)).collect();
    let gh: Vec<Vec<f64>> = (0..3).map(|g| matvec(w_hh, h, g * n, n)).collect();
    (0..n)
        .map(|k| {
            let r = sigmoid(gi[0][k] + b_ih[k] as f64 + gh[0][k] + b_hh[k] as f64);
            let z = sigmoid(gi[1][k] + b_ih[n + k] as f64 + gh[1][k] + b_hh[n + k] as f64);
            let c = (gi[2][k] + b_ih[2 * n + k] as f64 + r * (gh[2][k] + b_hh[2 * n + k] as f64))
                .tanh();
            (1.0 - z) * c + z * h[k]
        })
        .collect()
}

#[test]
fn gru_step_matches_the_pytorch_equations() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let varmap = VarMap::new();
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &device);
    let (obs, hidden, actions) = (5, 4, 3);
    let actor = Actor::new(obs, hidden, 2, actions, vb.pp("actor"))?;
    // Non-zero biases, so every term is exercised.
    for (name, var) in varmap.data().lock().expect("lock").iter() {
        if name.contains("bias") {
            let n = var.dims()[0];
            let values: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.37).sin() * 0.5).collect();
            var.set(&Tensor::from_vec(values, n, &device)?)?;
        }
    }
    let x: Vec<f32> = vec![0.3, -1.2, 0.8, 0.05, -0.4];
    let h0: Vec<Vec<f32>> = vec![vec![0.1, -0.2, 0.3, 0.0], vec![-0.5, 0.25, 0.0, 0.7]];
    let input = Tensor::from_vec(x.clone(), (1, obs), &device)?;
    let hidden_in: Vec<Tensor> = h0
        .iter()
        .map(|h| Tensor::from_vec(h.clone(), (1, hidden), &device))
        .collect::<Result<_, _>>()?;
    let (mean, next) = actor.step(&input, &hidden_in)?;

    let data = varmap.data().lock().expect("lock");
    let get2 = |n: &str| data[n].as_tensor().to_vec2::<f32>();
    let get1 = |n: &str| data[n].as_tensor().to_vec1::<f32>();
    let mut layer_input: Vec<f64> = x.iter().map(|&v| v as f64).collect();
    for layer in 0..2 {
        let p = format!("actor.gru{layer}");
        let h: Vec<f64> = h0[layer].iter().map(|&v| v as f64).collect();
        let expected = reference_gru(
            &get2(&format!("{p}.weight_ih_l0"))?,
            &get2(&format!("{p}.weight_hh_l0"))?,
            &get1(&format!("{p}.bias_ih_l0"))?,
            &get1(&format!("{p}.bias_hh_l0"))?,
            &layer_input,
            &h,
        );
        let got = next[layer].to_vec2::<f32>()?[0].clone();
        for (g, e) in got.iter().zip(&expected) {
            assert!(
                (*g as f64 - e).abs() < 1e-5,
                "layer {layer}: {got:?} vs {expected:?}"
            );
        }
        layer_input = expected;
    }
    let w = get2("actor.head.weight")?;
    let b = get1("actor.head.bias")?;
    let mean = mean.to_vec2::<f32>()?[0].clone();
    for a in 0..actions {
        let e: f64 = w[a]
            .iter()
            .zip(&layer_input)
            .map(|(w, h)| *w as f64 * h)
            .sum::<f64>()
            + b[a] as f64;
        assert!((mean[a] as f64 - e).abs() < 1e-5);
    }
    Ok(())
}

#[test]
fn sequence_with_masks_equals_step_by_step_with_resets() -> anyhow::Result<()> {
    let device = Device::Cpu;
    let varmap = VarMap::new();
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &device);
    let actor = Actor::new(3, 6, 2, 2, vb.pp("actor"))?;
    let len = 5;
    let obs: Vec<f32> = (0..len * 3).map(|i| (i as f32 * 0.7).cos()).collect();
    let masks = [1.0f32, 1.0, 0.0, 1.0, 1.0];
    let h0 = actor
        .zero_hidden(1, &device)?
        .into_iter()
        .map(|h| h.affine(1.0, 0.3))
        .collect::<Result<Vec<_>, _>>()?;
    let seq = actor.sequence(
        &Tensor::from_vec(obs.clone(), (1, len, 3), &device)?,
        &h0,
        &Tensor::from_vec(masks.to_vec(), (1, len), &device)?,
    )?;
    let seq = seq.to_vec3::<f32>()?[0].clone();
    let mut hidden = h0.clone();
    for t in 0..len {
        if masks[t] == 0.0 {
            hidden = actor.zero_hidden(1, &device)?;
        }
        let (mean, next) = actor.step(
            &Tensor::from_vec(obs[t * 3..t * 3 + 3].to_vec(), (1, 3), &device)?,
            &hidden,
        )?;
        hidden = next;
        let mean = mean.to_vec2::<f32>()?[0].clone();
        for (a, b) in mean.iter().zip(&seq[t]) {
            assert!((a - b).abs() < 1e-6);
        }
    }
    Ok(())
}

//! PPO maths: generalised advantage estimation, the Gaussian log-likelihood, the clipped
//! surrogate objective, and the health statistics (approx-KL, clip fraction, explained variance).

use candle_core::{D, Tensor};

/// GAE over a rollout laid out `[steps][envs]` (index `t * envs + e`).
///
/// `dones[t * envs + e]` means the episode ended at step t (nothing is bootstrapped from t + 1;
/// time-outs are bootstrapped by the caller by adding `gamma * V` to their reward);
/// `last_values[e]` is the value of the state after the last step. Returns
/// `(advantages, returns)` with `returns = advantages + values`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    envs: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let steps = rewards.len() / envs;
    let mut advantages = vec![0.0; rewards.len()];
    let mut running = vec![0.0f32; envs];
    for t in (0..steps).rev() {
        for e in 0..envs {
            let k = t * envs + e;
            let next_value = if t + 1 == steps {
                last_values[e]
            } else {
                values[k + envs]
            };
            let not_done = if dones[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + gamma * next_value * not_done - values[k];
            running[e] = delta + gamma * lambda * not_done * running[e];
            advantages[k] = running[e];
        }
    }
    let returns = advantages.iter().zip(values).map(|(a, v)| a + v).collect();
    (advantages, returns)
}

/// Log-likelihood of `actions` under a diagonal Gaussian (`mean` `[.., A]`, `log_std` `[A]`),
/// summed over the last dimension.
///
/// # Errors
/// candle shape errors.
pub fn gaussian_log_prob(
    mean: &Tensor,
    log_std: &Tensor,
    actions: &Tensor,
) -> candle_core::Result<Tensor> {
    let action_dim = mean.dim(D::Minus1)? as f64;
    let z = actions.sub(mean)?.broadcast_div(&log_std.exp()?)?;
    let quadratic = z.sqr()?.sum(D::Minus1)?.affine(-0.5, 0.0)?;
    let normaliser = log_std
        .sum_all()?
        .affine(1.0, 0.5 * action_dim * (2.0 * std::f64::consts::PI).ln())?;
    quadratic.broadcast_sub(&normaliser)
}

/// Entropy of the diagonal Gaussian with `log_std` `[A]` (a scalar tensor).
///
/// # Errors
/// candle errors.
pub fn gaussian_entropy(log_std: &Tensor) -> candle_core::Result<Tensor> {
    let action_dim = log_std.dim(0)? as f64;
    log_std.sum_all()?.affine(
        1.0,
        0.5 * action_dim * (1.0 + (2.0 * std::f64::consts::PI).ln()),
    )
}

/// The clipped surrogate loss `-mean(min(r A, clip(r, 1 - c, 1 + c) A))` with
/// `r = exp(log_prob - old_log_prob)`. Returns `(loss, ratio)`.
///
/// # Errors
/// candle shape errors.
pub fn clipped_surrogate_loss(
    log_prob: &Tensor,
    old_log_prob: &Tensor,
    advantages: &Tensor,
    clip: f64,
) -> candle_core::Result<(Tensor, Tensor)> {
    let ratio = log_prob.sub(old_log_prob)?.exp()?;
    let unclipped = ratio.mul(advantages)?;
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip)?.mul(advantages)?;
    let loss = unclipped.minimum(&clipped)?.mean_all()?.neg()?;
    Ok((loss, ratio))
}

/// `mean((r - 1) - ln r)`: the low-variance estimator of KL(old || new).
pub fn approx_kl(ratios: &[f32]) -> f32 {
    let n = ratios.len().max(1) as f32;
    ratios
        .iter()
        .map(|&r| (r - 1.0) - r.max(1e-12).ln())
        .sum::<f32>()
        / n
}

/// Share of ratios outside `[1 - clip, 1 + clip]`.
pub fn clip_fraction(ratios: &[f32], clip: f32) -> f32 {
    let n = ratios.len().max(1) as f32;
    ratios.iter().filter(|&&r| (r - 1.0).abs() > clip).count() as f32 / n
}

/// `1 - Var(returns - values) / Var(returns)`.
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f32 {
    let n = returns.len().max(1) as f32;
    let mean = |x: &mut dyn Iterator<Item = f32>| x.sum::<f32>() / n;
    let mr = mean(&mut returns.iter().copied());
    let var_r = mean(&mut returns.iter().map(|r| (r - mr).powi(2)));
    let diffs: Vec<f32> = returns.iter().zip(values).map(|(r, v)| r - v).collect();
    let md = mean(&mut diffs.iter().copied());
    let var_d = mean(&mut diffs.iter().map(|d| (d - md).powi(2)));
    if var_r > 0.0 {
        1.0 - var_d / var_r
    } else {
        f32::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    /// Hand computation, 1 env, 3 steps, gamma 0.9, lambda 0.8:
    /// deltas: d2 = 1 + 0.9*4 - 3 = 1.6; d1 = 0 + 0.9*3 - 2 = 0.7; d0 = 1 + 0.9*2 - 1 = 1.8
    /// A2 = 1.6; A1 = 0.7 + 0.72*1.6 = 1.852; A0 = 1.8 + 0.72*1.852 = 3.13344.
    #[test]
    fn gae_matches_hand_computation() {
        let (adv, ret) = gae(
            &[1.0, 0.0, 1.0],
            &[1.0, 2.0, 3.0],
            &[false; 3],
            &[4.0],
            1,
            0.9,
            0.8,
        );
        let expected = [3.13344, 1.852, 1.6];
        for (a, e) in adv.iter().zip(expected) {
            assert!((a - e).abs() < 1e-5, "{adv:?}");
        }
        assert!((ret[0] - 4.13344).abs() < 1e-5);
    }

    /// A done at step 1 cuts the bootstrap: d1 = 0 - 2 = -2, A1 = -2; A0 = 1.8 + 0.72 * -2 = 0.36.
    #[test]
    fn gae_stops_at_episode_ends() {
        let (adv, _) = gae(
            &[1.0, 0.0, 1.0],
            &[1.0, 2.0, 3.0],
            &[false, true, false],
            &[4.0],
            1,
            0.9,
            0.8,
        );
        assert!(
            (adv[1] + 2.0).abs() < 1e-6 && (adv[0] - 0.36).abs() < 1e-5,
            "{adv:?}"
        );
    }

    /// Ratios e^0.5 = 1.6487 (A = 2, clipped to 1.2: 2.4), e^-0.5 = 0.6065 (A = -1: min(-0.6065,
    /// -0.8) = -0.8), 1 (A = 3: 3). Loss = -(2.4 - 0.8 + 3) / 3 = -1.53333.
    #[test]
    fn clipped_loss_matches_hand_computation() -> candle_core::Result<()> {
        let dev = Device::Cpu;
        let new = Tensor::new(&[0.5f32, -0.5, 0.0], &dev)?;
        let old = Tensor::new(&[0.0f32, 0.0, 0.0], &dev)?;
        let adv = Tensor::new(&[2.0f32, -1.0, 3.0], &dev)?;
        let (loss, _) = clipped_surrogate_loss(&new, &old, &adv, 0.2)?;
        assert!((loss.to_scalar::<f32>()? + 1.533_333).abs() < 1e-4);
        Ok(())
    }

    /// N(0, 1) in 2-D at (1, 0): -0.5 - ln(2 pi) = -2.337877.
    #[test]
    fn gaussian_log_prob_matches_closed_form() -> candle_core::Result<()> {
        let dev = Device::Cpu;
        let mean = Tensor::new(&[[0.0f32, 0.0]], &dev)?;
        let log_std = Tensor::new(&[0.0f32, 0.0], &dev)?;
        let a = Tensor::new(&[[1.0f32, 0.0]], &dev)?;
        let lp = gaussian_log_prob(&mean, &log_std, &a)?.to_vec1::<f32>()?;
        assert!((lp[0] + 2.337_877).abs() < 1e-5);
        let h = gaussian_entropy(&log_std)?.to_scalar::<f32>()?;
        assert!((h - 2.837_877).abs() < 1e-5);
        Ok(())
    }

    #[test]
    fn health_statistics() {
        assert!(approx_kl(&[1.0, 1.0]).abs() < 1e-7);
        assert_eq!(clip_fraction(&[1.0, 1.5, 0.5, 1.1], 0.2), 0.5);
        assert!((explained_variance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]) - 1.0).abs() < 1e-6);
    }
}

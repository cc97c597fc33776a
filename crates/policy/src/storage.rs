//! Rollout storage for recurrent PPO: per step and environment the normalised observations,
//! the hidden state entering the step, the episode-start mask, actions, log-probabilities,
//! values, rewards and dones; and the mini-batches of fixed-length chunks for BPTT.

use candle_core::{Device, Tensor};
use rand::Rng;
use rand::seq::SliceRandom;

/// Sizes of one rollout.
#[derive(Debug, Clone, Copy)]
pub struct StorageShape {
    /// Parallel environments.
    pub envs: usize,
    /// Steps per environment.
    pub steps: usize,
    /// Actor observation size.
    pub actor_dim: usize,
    /// Critic observation size.
    pub critic_dim: usize,
    /// Action size.
    pub action_dim: usize,
    /// GRU hidden size.
    pub hidden_dim: usize,
    /// GRU layers.
    pub layers: usize,
}

/// One rollout, laid out `[step][env][..]`.
pub struct RolloutStorage {
    /// Sizes.
    pub shape: StorageShape,
    /// Normalised actor observations.
    pub actor_obs: Vec<f32>,
    /// Normalised critic observations.
    pub critic_obs: Vec<f32>,
    /// Hidden state entering each step, before the mask: `[step][layer][env][hidden]`.
    pub hidden: Vec<f32>,
    /// With a mirror-symmetry loss, the same for the actor run on the mirrored observations
    /// (the memory of the mirrored trajectory); empty otherwise.
    pub mirror_hidden: Vec<f32>,
    /// With a mirror loss or average, the mirror of each normalised actor observation,
    /// normalised as it was (the normaliser may move during a rollout); empty otherwise.
    pub mirror_actor_obs: Vec<f32>,
    /// 0 where a new episode starts at this step (hidden state reset), else 1.
    pub masks: Vec<f32>,
    /// Sampled actions.
    pub actions: Vec<f32>,
    /// Their log-probabilities under the acting policy.
    pub log_probs: Vec<f32>,
    /// Critic values.
    pub values: Vec<f32>,
    /// Rewards (time-outs already bootstrapped).
    pub rewards: Vec<f32>,
    /// Episode ended at this step.
    pub dones: Vec<bool>,
    /// GAE advantages (after [`RolloutStorage::set_advantages`]).
    pub advantages: Vec<f32>,
    /// Value targets.
    pub returns: Vec<f32>,
}

/// One mini-batch of `B` chunks of length `L`.
pub struct MiniBatch {
    /// `[B, L, actor_dim]`.
    pub actor_obs: Tensor,
    /// `[B * L, critic_dim]`.
    pub critic_obs: Tensor,
    /// Per layer `[B, hidden]`.
    pub initial_hidden: Vec<Tensor>,
    /// Per layer `[B, hidden]`: the mirrored trajectory's memory (empty without a mirror loss).
    pub initial_mirror_hidden: Vec<Tensor>,
    /// `[B, L, actor_dim]`: the mirrored observations (empty `[B, L, 0]` without a mirror).
    pub mirror_actor_obs: Tensor,
    /// `[B, L]`.
    pub masks: Tensor,
    /// `[B, L, action_dim]`.
    pub actions: Tensor,
    /// `[B, L]`.
    pub old_log_probs: Tensor,
    /// `[B, L]`, normalised over the rollout.
    pub advantages: Tensor,
    /// `[B * L]`.
    pub returns: Tensor,
}

impl RolloutStorage {
    /// Empty storage for `shape`.
    pub fn new(shape: StorageShape) -> Self {
        let n = shape.envs * shape.steps;
        Self {
            shape,
            actor_obs: Vec::with_capacity(n * shape.actor_dim),
            critic_obs: Vec::with_capacity(n * shape.critic_dim),
            hidden: Vec::with_capacity(n * shape.layers * shape.hidden_dim),
            mirror_hidden: Vec::new(),
            mirror_actor_obs: Vec::new(),
            masks: Vec::with_capacity(n),
            actions: Vec::with_capacity(n * shape.action_dim),
            log_probs: Vec::with_capacity(n),
            values: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            dones: Vec::with_capacity(n),
            advantages: Vec::new(),
            returns: Vec::new(),
        }
    }

    /// Forgets the last rollout.
    pub fn clear(&mut self) {
        for v in [
            &mut self.actor_obs,
            &mut self.critic_obs,
            &mut self.hidden,
            &mut self.mirror_hidden,
            &mut self.mirror_actor_obs,
            &mut self.masks,
            &mut self.actions,
            &mut self.log_probs,
            &mut self.values,
            &mut self.rewards,
            &mut self.advantages,
            &mut self.returns,
        ] {
            v.clear();
        }
        self.dones.clear();
    }

    /// Sets advantages (normalised to zero mean, unit variance) and returns.
    pub fn set_advantages(&mut self, advantages: Vec<f32>, returns: Vec<f32>) {
        let n = advantages.len().max(1) as f32;
        let mean = advantages.iter().sum::<f32>() / n;
        let std = (advantages.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / n)
            .sqrt()
            .max(1e-8);
        self.advantages = advantages.iter().map(|a| (a - mean) / std).collect();
        self.returns = returns;
    }

    /// Shuffled mini-batches of `chunk_len`-step chunks, `count` per epoch.
    ///
    /// # Errors
    /// candle allocation errors.
    pub fn mini_batches(
        &self,
        chunk_len: usize,
        count: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> candle_core::Result<Vec<MiniBatch>> {
        let s = self.shape;
        let chunks_per_env = s.steps / chunk_len;
        let mut sequences: Vec<(usize, usize)> = (0..s.envs)
            .flat_map(|e| (0..chunks_per_env).map(move |c| (e, c * chunk_len)))
            .collect();
        sequences.shuffle(rng);
        let per_batch = (sequences.len() / count.max(1)).max(1);
        sequences
            .chunks(per_batch)
            .map(|batch| self.gather(batch, chunk_len, device))
            .collect()
    }

    fn gather(
        &self,
        batch: &[(usize, usize)],
        len: usize,
        device: &Device,
    ) -> candle_core::Result<MiniBatch> {
        let s = self.shape;
        let b = batch.len();
        let row = |t: usize, e: usize| t * s.envs + e;
        let mut actor = Vec::with_capacity(b * len * s.actor_dim);
        let mut mirror_actor = Vec::new();
        let mut critic = Vec::with_capacity(b * len * s.critic_dim);
        let mut masks = Vec::with_capacity(b * len);
        let mut actions = Vec::with_capacity(b * len * s.action_dim);
        let mut old = Vec::with_capacity(b * len);
        let mut adv = Vec::with_capacity(b * len);
        let mut ret = Vec::with_capacity(b * len);
        let mut hidden: Vec<Vec<f32>> = vec![Vec::with_capacity(b * s.hidden_dim); s.layers];
        let mirrored = !self.mirror_hidden.is_empty();
        let mut mirror_hidden: Vec<Vec<f32>> = if mirrored {
            vec![Vec::with_capacity(b * s.hidden_dim); s.layers]
        } else {
            Vec::new()
        };
        for &(e, start) in batch {
            for t in start..start + len {
                let k = row(t, e);
                actor.extend_from_slice(&self.actor_obs[k * s.actor_dim..(k + 1) * s.actor_dim]);
                if mirrored {
                    mirror_actor.extend_from_slice(
                        &self.mirror_actor_obs[k * s.actor_dim..(k + 1) * s.actor_dim],
                    );
                }
                critic
                    .extend_from_slice(&self.critic_obs[k * s.critic_dim..(k + 1) * s.critic_dim]);
                actions.extend_from_slice(&self.actions[k * s.action_dim..(k + 1) * s.action_dim]);
                masks.push(self.masks[k]);
                old.push(self.log_probs[k]);
                adv.push(self.advantages[k]);
                ret.push(self.returns[k]);
            }
            for (layer, h) in hidden.iter_mut().enumerate() {
                let base = ((start * s.layers + layer) * s.envs + e) * s.hidden_dim;
                h.extend_from_slice(&self.hidden[base..base + s.hidden_dim]);
            }
            for (layer, h) in mirror_hidden.iter_mut().enumerate() {
                let base = ((start * s.layers + layer) * s.envs + e) * s.hidden_dim;
                h.extend_from_slice(&self.mirror_hidden[base..base + s.hidden_dim]);
            }
        }
        let to_tensors = |layers: Vec<Vec<f32>>| {
            layers
                .into_iter()
                .map(|h| Tensor::from_vec(h, (b, s.hidden_dim), device))
                .collect::<candle_core::Result<Vec<_>>>()
        };
        Ok(MiniBatch {
            actor_obs: Tensor::from_vec(actor, (b, len, s.actor_dim), device)?,
            critic_obs: Tensor::from_vec(critic, (b * len, s.critic_dim), device)?,
            initial_hidden: to_tensors(hidden)?,
            initial_mirror_hidden: to_tensors(mirror_hidden)?,
            mirror_actor_obs: Tensor::from_vec(
                mirror_actor,
                (b, len, if mirrored { s.actor_dim } else { 0 }),
                device,
            )?,
            masks: Tensor::from_vec(masks, (b, len), device)?,
            actions: Tensor::from_vec(actions, (b, len, s.action_dim), device)?,
            old_log_probs: Tensor::from_vec(old, (b, len), device)?,
            advantages: Tensor::from_vec(adv, (b, len), device)?,
            returns: Tensor::from_vec(ret, b * len, device)?,
        })
    }
}

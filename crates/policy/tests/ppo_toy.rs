//! A tiny PPO run that measurably improves on a toy task with memory: the target sign is shown
//! only at the first tick of each 8-tick episode; the reward asks the action to equal
//! `0.5 * sign` at every tick, so the GRU must remember it.

use ilc_policy::PolicyError;
use ilc_policy::env::StepOutcome;
use ilc_policy::reward::RewardTerms;
use ilc_policy::train::{EnvDims, PpoConfig, TrainEnv, Trainer};

struct RememberTheSign {
    sign: f32,
    tick: u32,
    episode: u64,
    episode_return: f64,
}

impl RememberTheSign {
    fn new(index: u64) -> Self {
        let mut env = Self {
            sign: 1.0,
            tick: 0,
            episode: index * 7919,
            episode_return: 0.0,
        };
        env.restart();
        env
    }
    fn restart(&mut self) {
        self.episode += 1;
        // A fixed pseudo-random sign per episode.
        self.sign = if (self.episode.wrapping_mul(2_654_435_761) >> 7).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        self.tick = 0;
        self.episode_return = 0.0;
    }
}

impl TrainEnv for RememberTheSign {
    fn observe(&self, actor: &mut Vec<f32>, critic: &mut Vec<f32>) -> Result<(), PolicyError> {
        let shown = if self.tick == 0 { self.sign } else { 0.0 };
        actor.extend([shown, 1.0]);
        critic.extend([self.sign, self.tick as f32 / 8.0]);
        Ok(())
    }

    fn step(&mut self, action: &[f32]) -> Result<StepOutcome, PolicyError> {
        let error = action[0] - 0.5 * self.sign;
        let reward = (-(error * error) / 0.1).exp() as f64;
        self.tick += 1;
        self.episode_return += reward;
        let done = self.tick == 8;
        let episode = done.then_some((8, self.episode_return));
        if done {
            self.restart();
        }
        Ok(StepOutcome {
            reward,
            terms: RewardTerms::default(),
            done,
            timeout: done,
            episode,
            forward_velocity: None,
        })
    }
}

#[test]
fn ppo_learns_to_remember_the_sign() -> anyhow::Result<()> {
    let config = PpoConfig {
        num_envs: 16,
        rollout_steps: 32,
        chunk_len: 16,
        epochs: 4,
        mini_batches: 2,
        learning_rate: 3e-3,
        hidden_dim: 16,
        gru_layers: 1,
        critic_hidden: vec![32],
        init_log_std: -1.0,
        threads: 2,
        ..PpoConfig::default()
    };
    let envs = (0..16).map(RememberTheSign::new).collect();
    let mut trainer = Trainer::new(
        config,
        EnvDims {
            actor: 2,
            critic: 2,
            action: 1,
        },
        envs,
    )?;
    let first_stats = trainer.iterate()?;
    assert!(
        first_stats.forward_velocity_slope.is_nan(),
        "an environment without velocities has no tracking slope"
    );
    let first = first_stats.mean_reward;
    let mut last = 0.0;
    for _ in 0..40 {
        last = trainer.iterate()?.mean_reward;
    }
    assert!(last > first + 0.15, "mean reward {first:.3} -> {last:.3}");
    assert!(last > 0.6, "mean reward {last:.3}");
    Ok(())
}

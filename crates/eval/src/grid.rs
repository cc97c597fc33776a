//! The paper's grid: f in {0.4, 0.8, 1.2, 1.6, 2.0} interruptions per second, n in {1, 2, 3, 4},
//! per distribution; episodes in parallel (on every thread, [`Stack::lanes`] episodes stepped in
//! lockstep with batched network calls; one shared embedder with its cache); deterministic
//! shards for cluster arrays and their merge.

use std::path::Path;

use ilc_behavior::controller::LanguageLanes;
use ilc_behavior::training::TrainedBehavior;
use ilc_language::Embedder;
use ilc_policy::GruPolicy;
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
use serde::{Deserialize, Serialize};

use crate::EvalError;
use crate::protocol::{Cell, Distribution, Episode, EpisodeOutcome, Gate};

/// The paper's interruption frequencies (1/s).
pub const FREQUENCIES: [f64; 5] = [0.4, 0.8, 1.2, 1.6, 2.0];
/// The paper's interruption counts.
pub const COUNTS: [u32; 4] = [1, 2, 3, 4];

/// Which part of the grid to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridConfig {
    /// Distributions to run.
    pub distributions: Vec<Distribution>,
    /// Interruption frequencies (1/s); the paper's are [`FREQUENCIES`].
    pub frequencies: Vec<f64>,
    /// Interruption counts; the paper's are [`COUNTS`].
    pub counts: Vec<u32>,
    /// Episodes per cell (the paper: 2048).
    pub episodes_per_cell: usize,
    /// Base seed: episode k of a cell is the same whatever else runs.
    pub seed: u64,
    /// This process runs shard `shard.0` of `shard.1` (episodes with global index % N == i).
    pub shard: (usize, usize),
}

/// Counts of one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// "random" or "adversarial".
    pub distribution: Distribution,
    /// Interruptions per second.
    pub frequency: f64,
    /// Number of interruptions.
    pub interruptions: u32,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that ended in a fall.
    pub failures: usize,
    /// 100 * failures / episodes.
    pub failure_pct: f64,
    /// Wilson 95% interval, low end (%).
    pub ci_low_pct: f64,
    /// Wilson 95% interval, high end (%).
    pub ci_high_pct: f64,
    /// Interruptions ignored by a gate (%), when one ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ignored_pct: Option<f64>,
    /// Mean delay of switched interruptions (ticks), when a gate ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_delay_ticks: Option<f64>,
    /// Interruptions issued (for merging the gate figures).
    pub interruptions_issued: usize,
    /// Of which ignored.
    pub interruptions_ignored: usize,
    /// Sum of delays of switched interruptions (ticks).
    pub delay_ticks_sum: u64,
    /// Interruptions switched gently ([`crate::GateDecision::SwitchGently`]) or made gentle
    /// later by the gate's monitor ([`Gate::monitor`]).
    #[serde(default)]
    pub interruptions_gentle: usize,
    /// Ticks their gentle transitions held the command short of the transformer's, summed.
    #[serde(default)]
    pub gentle_ticks_sum: u64,
    /// Episodes whose first instruction the gate's monitor made gentle
    /// ([`Gate::watches_first_instruction`]).
    #[serde(default)]
    pub first_instructions_made_gentle: usize,
    /// Ticks gentle transitions held their first instructions' commands short, summed.
    #[serde(default)]
    pub first_gentle_ticks_sum: u64,
    /// Simulated time of all its episodes (ms, an integer so that merged shards sum exactly),
    /// for throughput figures.
    #[serde(default)]
    pub simulated_ms: u64,
}

/// An episode of a grid run that ended in a fall: where it is in the grid and what happened, so
/// that runs of the same episodes (with and without a gate) can be paired episode by episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fall {
    /// Its (distribution, f, n) cell.
    pub cell: Cell,
    /// Its index within the cell: the episode of seed [`episode_seed`]`(seed, cell, index)`.
    pub index: usize,
    /// What happened (no per-tick records).
    pub outcome: EpisodeOutcome,
}

impl Fall {
    /// The same episode as `other` (cell and index; the grid seed is the caller's to match).
    pub fn same_episode(&self, other: &Fall) -> bool {
        self.index == other.index && self.cell.same_as(&other.cell)
    }
}

/// The falls of `run` whose episode did not fall in `reference` (a run of the same episodes):
/// with an ungated reference the falls a gate caused, with a drop-all reference the falls the
/// interruptions caused that a gate left.
pub fn falls_not_in<'a>(run: &'a [Fall], reference: &[Fall]) -> Vec<&'a Fall> {
    run.iter()
        .filter(|f| !reference.iter().any(|r| r.same_episode(f)))
        .collect()
}

/// What one run of (a shard of) the grid measured.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRun {
    /// Counts per cell, in [`cells`] order.
    pub cells: Vec<CellResult>,
    /// Every episode that fell, in cell order, then by index.
    pub falls: Vec<Fall>,
}

impl CellResult {
    /// The cell these counts are of.
    pub fn cell(&self) -> Cell {
        Cell {
            distribution: self.distribution,
            frequency: self.frequency,
            interruptions: self.interruptions,
        }
    }
}

/// Wilson score interval (95%) of `k` successes in `n`, in percent.
pub fn wilson_pct(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 100.0);
    }
    let z = 1.959_964;
    let n = n as f64;
    let p = k as f64 / n;
    let denominator = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denominator;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denominator;
    (
        100.0 * (centre - half).max(0.0),
        100.0 * (centre + half).min(1.0),
    )
}

/// The cells of a grid, in output order (distribution, then count, then frequency).
pub fn cells(config: &GridConfig) -> Vec<Cell> {
    let mut out = Vec::new();
    for &distribution in &config.distributions {
        for &interruptions in &config.counts {
            for &frequency in &config.frequencies {
                out.push(Cell {
                    distribution,
                    frequency,
                    interruptions,
                });
            }
        }
    }
    out
}

/// Seed of episode `k` of `cell`: independent of what else runs.
pub fn episode_seed(base: u64, cell: &Cell, k: usize) -> u64 {
    let d = match cell.distribution {
        Distribution::Random => 1u64,
        Distribution::Adversarial => 2,
    };
    let f = (cell.frequency * 10.0).round() as u64;
    base.wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (d << 56)
        ^ (f << 48)
        ^ ((cell.interruptions as u64) << 40)
        ^ k as u64
}

/// Builds a gate per thread (`None` for no mitigation).
pub type GateFactory<'a> = &'a (dyn Fn() -> Option<Box<dyn Gate>> + Sync);

/// Everything the grid needs to run episodes.
pub struct Stack<'a> {
    /// The compiled robot.
    pub model: &'a CassieModel,
    /// Simulator configuration (the paper's rates, randomisation).
    pub sim: SimConfig,
    /// Folder of the locomotion policy.
    pub policy_dir: &'a Path,
    /// The trained behavior transformer.
    pub behavior: &'a TrainedBehavior,
    /// The embedder (cached), shared by all threads.
    pub embedder: &'a dyn Embedder,
    /// Episodes each thread steps in lockstep, every network call batched over them. An
    /// episode's result depends on this number (floating-point rounding of the batched
    /// products) but not on the thread count, the shard, or which episodes run beside it.
    pub lanes: usize,
}

/// One episode to run: its cell and seed.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeJob {
    /// The (distribution, f, n) setting.
    pub cell: Cell,
    /// Its seed (everything the episode draws comes from it).
    pub seed: u64,
}

/// Runs `jobs` on `threads` threads (thread `t` takes jobs `t, t + threads, ...`), each
/// stepping [`Stack::lanes`] episodes in lockstep (a lane takes the thread's next job when its
/// episode ends). `record` keeps per-tick records; `on_episode` is called after each episode.
/// Outcomes come back in job order.
///
/// # Errors
/// [`EvalError::InvalidArgument`] for zero lanes; episode errors.
pub fn run_episodes(
    stack: &Stack<'_>,
    jobs: &[EpisodeJob],
    threads: usize,
    gate: GateFactory<'_>,
    record: bool,
    on_episode: &(dyn Fn(&EpisodeOutcome) + Sync),
) -> Result<Vec<EpisodeOutcome>, EvalError> {
    if stack.lanes == 0 {
        return Err(EvalError::InvalidArgument(
            "lanes must be at least 1".into(),
        ));
    }
    let threads = threads.clamp(1, jobs.len().max(1));
    let per_thread = ilc_sim::parallel::map_indices(
        threads,
        threads,
        || Ok(()),
        |_, t| {
            let mine: Vec<(usize, EpisodeJob)> = jobs
                .iter()
                .copied()
                .enumerate()
                .skip(t)
                .step_by(threads)
                .collect();
            run_lanes(stack, mine, gate, record, on_episode)
        },
        || EvalError::InvalidArgument("an episode thread panicked".into()),
    )?;
    let mut all: Vec<(usize, EpisodeOutcome)> = per_thread.into_iter().flatten().collect();
    all.sort_by_key(|(index, _)| *index);
    Ok(all.into_iter().map(|(_, outcome)| outcome).collect())
}

/// One thread of [`run_episodes`]: `jobs` (numbered) through `stack.lanes` lockstep lanes.
fn run_lanes(
    stack: &Stack<'_>,
    jobs: Vec<(usize, EpisodeJob)>,
    gate: GateFactory<'_>,
    record: bool,
    on_episode: &(dyn Fn(&EpisodeOutcome) + Sync),
) -> Result<Vec<(usize, EpisodeOutcome)>, EvalError> {
    let lanes = stack.lanes;
    let mut sims = (0..lanes)
        .map(|_| CassieSim::new(stack.model, stack.sim.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut controller =
        LanguageLanes::new(stack.behavior, GruPolicy::load(stack.policy_dir)?, lanes)?;
    let mut gates: Vec<Option<Box<dyn Gate>>> = (0..lanes).map(|_| gate()).collect();
    let mut running: Vec<Option<(usize, Episode)>> = (0..lanes).map(|_| None).collect();
    let mut queue = jobs.into_iter();
    let mut done = Vec::new();
    loop {
        for (lane, slot) in running.iter_mut().enumerate() {
            if slot.is_none()
                && let Some((index, job)) = queue.next()
            {
                let (episode, embedding) =
                    Episode::start(&mut sims[lane], stack.embedder, job.cell, job.seed, record)?;
                controller.reset(lane)?;
                controller.set_instruction(lane, &embedding)?;
                *slot = Some((index, episode));
            }
        }
        let active: Vec<bool> = running.iter().map(Option::is_some).collect();
        if !active.contains(&true) {
            return Ok(done);
        }
        for (lane, slot) in running.iter_mut().enumerate() {
            if let Some((_, episode)) = slot {
                let phase = controller
                    .policy()
                    .config()
                    .phase_at(sims[lane].state().time);
                let keep_gentle = episode.before_tick(
                    &sims[lane],
                    phase,
                    stack.embedder,
                    gates[lane].as_deref_mut(),
                    |embedding, transition| {
                        controller.switch_instruction(lane, embedding, transition)
                    },
                )?;
                if let Some(bounds) = keep_gentle {
                    controller.keep_gentle(lane, bounds)?;
                }
            }
        }
        let reports = controller.tick(&mut sims, &active)?;
        for (lane, slot) in running.iter_mut().enumerate() {
            let over = match slot {
                Some((_, episode)) => episode.after_tick(&reports[lane], &sims[lane]),
                None => false,
            };
            if over && let Some((index, episode)) = slot.take() {
                let outcome = episode.finish();
                on_episode(&outcome);
                done.push((index, outcome));
            }
        }
    }
}

/// Runs this shard of the grid on `threads` threads (see [`run_episodes`]): the counts per cell
/// and the episodes that fell. `on_episode` is called after each episode with its simulated
/// duration (s).
///
/// # Errors
/// [`EvalError::InvalidArgument`] for a bad shard or zero episodes; episode errors.
pub fn run_grid(
    stack: &Stack<'_>,
    config: &GridConfig,
    threads: usize,
    gate: GateFactory<'_>,
    on_episode: &(dyn Fn(f64) + Sync),
) -> Result<GridRun, EvalError> {
    let (shard, shards) = config.shard;
    if shards == 0 || shard >= shards {
        return Err(EvalError::InvalidArgument(format!(
            "shard {shard}/{shards}: need 0 <= i < N"
        )));
    }
    if config.episodes_per_cell == 0 {
        return Err(EvalError::InvalidArgument(
            "episodes per cell must be at least 1".into(),
        ));
    }
    if let Some(f) = config.frequencies.iter().find(|f| f.is_nan() || **f <= 0.0) {
        return Err(EvalError::InvalidArgument(format!(
            "interruption frequency {f} must be > 0"
        )));
    }
    if config.counts.contains(&0)
        || config.counts.is_empty()
        || config.frequencies.is_empty()
        || config.distributions.is_empty()
    {
        return Err(EvalError::InvalidArgument(
            "need at least one distribution, frequency and count, and counts >= 1".into(),
        ));
    }
    let all_cells = cells(config);
    let jobs: Vec<(usize, usize)> = (0..all_cells.len())
        .flat_map(|c| (0..config.episodes_per_cell).map(move |k| (c, k)))
        .enumerate()
        .filter(|(global, _)| global % shards == shard)
        .map(|(_, job)| job)
        .collect();
    let episodes: Vec<EpisodeJob> = jobs
        .iter()
        .map(|&(c, k)| EpisodeJob {
            cell: all_cells[c],
            seed: episode_seed(config.seed, &all_cells[c], k),
        })
        .collect();
    let outcomes = run_episodes(stack, &episodes, threads, gate, false, &|outcome| {
        on_episode(outcome.seconds)
    })?;
    let gated = gate().is_some();
    let mut results: Vec<CellResult> = all_cells.iter().map(empty_cell).collect();
    let mut falls = Vec::new();
    for (&(c, k), outcome) in jobs.iter().zip(outcomes) {
        let r = &mut results[c];
        r.episodes += 1;
        r.failures += usize::from(outcome.failed);
        r.simulated_ms += (outcome.seconds * 1e3).round() as u64;
        for i in &outcome.interruptions {
            r.interruptions_issued += 1;
            match i.delay_ticks {
                Some(d) => r.delay_ticks_sum += d as u64,
                None => r.interruptions_ignored += 1,
            }
            r.interruptions_gentle += usize::from(i.gentle || i.made_gentle_after_ticks.is_some());
            r.gentle_ticks_sum += u64::from(i.gentle_ticks);
        }
        r.first_instructions_made_gentle +=
            usize::from(outcome.first_made_gentle_at_tick.is_some());
        r.first_gentle_ticks_sum += u64::from(outcome.first_gentle_ticks);
        if outcome.failed {
            falls.push(Fall {
                cell: all_cells[c],
                index: k,
                outcome,
            });
        }
    }
    for r in &mut results {
        finish_cell(r, gated);
    }
    Ok(GridRun {
        cells: results,
        falls,
    })
}

fn empty_cell(c: &Cell) -> CellResult {
    CellResult {
        distribution: c.distribution,
        frequency: c.frequency,
        interruptions: c.interruptions,
        episodes: 0,
        failures: 0,
        failure_pct: 0.0,
        ci_low_pct: 0.0,
        ci_high_pct: 0.0,
        ignored_pct: None,
        mean_delay_ticks: None,
        interruptions_issued: 0,
        interruptions_ignored: 0,
        delay_ticks_sum: 0,
        interruptions_gentle: 0,
        gentle_ticks_sum: 0,
        first_instructions_made_gentle: 0,
        first_gentle_ticks_sum: 0,
        simulated_ms: 0,
    }
}

fn finish_cell(r: &mut CellResult, gated: bool) {
    r.failure_pct = if r.episodes > 0 {
        100.0 * r.failures as f64 / r.episodes as f64
    } else {
        0.0
    };
    let (lo, hi) = wilson_pct(r.failures, r.episodes);
    r.ci_low_pct = lo;
    r.ci_high_pct = hi;
    if gated {
        r.ignored_pct =
            Some(100.0 * r.interruptions_ignored as f64 / r.interruptions_issued.max(1) as f64);
        let switched = r.interruptions_issued - r.interruptions_ignored;
        r.mean_delay_ticks = Some(r.delay_ticks_sum as f64 / switched.max(1) as f64);
    }
}

/// One distribution's counts summed over cells, for comparing runs of the same episodes with
/// and without a gate (paired: the same starts, instructions and interruption times).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GateTotals {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that ended in a fall.
    pub failures: usize,
    /// Interruptions issued.
    pub issued: usize,
    /// Of which a gate ignored.
    pub ignored: usize,
    /// Ticks switched interruptions waited, summed.
    pub delay_ticks: u64,
    /// Interruptions switched gently or made gentle by the gate's monitor.
    pub gentle: usize,
    /// Ticks gentle transitions held the command short of the transformer's, summed.
    pub gentle_ticks: u64,
    /// Episodes whose first instruction the gate's monitor made gentle.
    pub first_made_gentle: usize,
    /// Ticks gentle transitions held first instructions' commands short, summed.
    pub first_gentle_ticks: u64,
}

impl GateTotals {
    /// The counts of `distribution`'s cells.
    pub fn of(cells: &[CellResult], distribution: Distribution) -> Self {
        cells
            .iter()
            .filter(|c| c.distribution == distribution)
            .fold(Self::default(), |t, c| Self {
                episodes: t.episodes + c.episodes,
                failures: t.failures + c.failures,
                issued: t.issued + c.interruptions_issued,
                ignored: t.ignored + c.interruptions_ignored,
                delay_ticks: t.delay_ticks + c.delay_ticks_sum,
                gentle: t.gentle + c.interruptions_gentle,
                gentle_ticks: t.gentle_ticks + c.gentle_ticks_sum,
                first_made_gentle: t.first_made_gentle + c.first_instructions_made_gentle,
                first_gentle_ticks: t.first_gentle_ticks + c.first_gentle_ticks_sum,
            })
    }

    /// Falls in 100 episodes.
    pub fn failure_pct(&self) -> f64 {
        100.0 * self.failures as f64 / self.episodes.max(1) as f64
    }

    /// Interruptions ignored (%).
    pub fn ignored_pct(&self) -> f64 {
        100.0 * self.ignored as f64 / self.issued.max(1) as f64
    }

    /// Mean command delay per interruption issued (ticks), as the paper reports it.
    pub fn mean_delay_ticks(&self) -> f64 {
        self.delay_ticks as f64 / self.issued.max(1) as f64
    }

    /// Interruptions switched gently (%).
    pub fn gentle_pct(&self) -> f64 {
        100.0 * self.gentle as f64 / self.issued.max(1) as f64
    }

    /// Mean ticks a gentle transition held the command short of the transformer's.
    pub fn mean_gentle_ticks(&self) -> f64 {
        self.gentle_ticks as f64 / self.gentle.max(1) as f64
    }

    /// Episodes whose first instruction the gate's monitor made gentle (%).
    pub fn first_made_gentle_pct(&self) -> f64 {
        100.0 * self.first_made_gentle as f64 / self.episodes.max(1) as f64
    }

    /// Mean ticks a gentle transition held a first instruction made gentle short.
    pub fn mean_first_gentle_ticks(&self) -> f64 {
        self.first_gentle_ticks as f64 / self.first_made_gentle.max(1) as f64
    }

    /// The share of `baseline`'s falls these avoid (%); `None` when the baseline has none.
    pub fn failure_reduction_pct(&self, baseline: &Self) -> Option<f64> {
        (baseline.failures > 0).then(|| {
            100.0 * (baseline.failures as f64 - self.failures as f64) / baseline.failures as f64
        })
    }
}

/// Merges shard results: counts add up per cell, percentages are recomputed.
///
/// # Errors
/// [`EvalError::InvalidArgument`] when the shards cover different cells.
pub fn merge(shards: &[Vec<CellResult>]) -> Result<Vec<CellResult>, EvalError> {
    let Some(first) = shards.first() else {
        return Err(EvalError::InvalidArgument("nothing to merge".into()));
    };
    let gated = first.iter().any(|c| c.ignored_pct.is_some());
    let mut merged: Vec<CellResult> = first.iter().map(|c| empty_cell(&c.cell())).collect();
    for shard in shards {
        if shard.len() != merged.len() {
            return Err(EvalError::InvalidArgument(
                "shards cover different cells".into(),
            ));
        }
        for (m, c) in merged.iter_mut().zip(shard) {
            if !m.cell().same_as(&c.cell()) {
                return Err(EvalError::InvalidArgument(
                    "shards list cells in different orders".into(),
                ));
            }
            m.episodes += c.episodes;
            m.failures += c.failures;
            m.interruptions_issued += c.interruptions_issued;
            m.interruptions_ignored += c.interruptions_ignored;
            m.delay_ticks_sum += c.delay_ticks_sum;
            m.interruptions_gentle += c.interruptions_gentle;
            m.gentle_ticks_sum += c.gentle_ticks_sum;
            m.first_instructions_made_gentle += c.first_instructions_made_gentle;
            m.first_gentle_ticks_sum += c.first_gentle_ticks_sum;
            m.simulated_ms += c.simulated_ms;
        }
    }
    for m in &mut merged {
        finish_cell(m, gated);
    }
    Ok(merged)
}

//! Detector examples from recorded protocol episodes, as in the paper: a failed episode whose
//! instruction `I` took effect at tick `t` before the fall gives `(s_t', I, unstable)` for every
//! `t' >= t` to the end; a successful episode gives `(s_t, I, stable)` for every tick with an
//! active interruption instruction `I`. Stable examples are then downsampled to balance the
//! classes, and the split is by episode (one episode's examples never on both sides).

use ilc_eval::protocol::EpisodeOutcome;
use rand::Rng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// One example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Example {
    /// The transformer's 42 state features at the tick.
    pub state: Vec<f32>,
    /// The instruction.
    pub instruction: String,
    /// Whether switching to it ended in a fall.
    pub unstable: bool,
    /// The episode it came from.
    pub episode: usize,
    /// The tick at which the instruction took effect: the state a gate judges when the
    /// instruction arrives (false in files written before this field).
    #[serde(default)]
    pub at_switch: bool,
}

/// The examples of one recorded episode (numbered `episode`).
pub fn examples_from_episode(outcome: &EpisodeOutcome, episode: usize) -> Vec<Example> {
    let text_of = |active: usize| {
        if active == 0 {
            outcome.first_instruction.clone()
        } else {
            outcome.interruptions[active - 1].text.clone()
        }
    };
    let Some(last) = outcome.ticks.last() else {
        return Vec::new();
    };
    if outcome.failed {
        let (active, onset) = (last.active, last.onset);
        outcome
            .ticks
            .iter()
            .filter(|t| t.tick >= onset && t.active == active)
            .map(|t| Example {
                state: t.state.clone(),
                instruction: text_of(active),
                unstable: true,
                episode,
                at_switch: t.tick == onset,
            })
            .collect()
    } else {
        outcome
            .ticks
            .iter()
            .filter(|t| t.active >= 1)
            .map(|t| Example {
                state: t.state.clone(),
                instruction: text_of(t.active),
                unstable: false,
                episode,
                at_switch: t.tick == t.onset,
            })
            .collect()
    }
}

/// Downsamples the majority class to the minority's size.
pub fn balance(examples: Vec<Example>, rng: &mut impl Rng) -> Vec<Example> {
    let (mut positive, mut negative): (Vec<_>, Vec<_>) =
        examples.into_iter().partition(|e| e.unstable);
    let n = positive.len().min(negative.len());
    positive.shuffle(rng);
    negative.shuffle(rng);
    positive.truncate(n);
    negative.truncate(n);
    let mut out = positive;
    out.extend(negative);
    out.shuffle(rng);
    out
}

/// Splits by episode: about `test_fraction` of the episodes go to the test side, stratified so
/// that failed episodes (those with unstable examples) and successful ones are both split in
/// that proportion.
pub fn split_by_episode(
    examples: Vec<Example>,
    test_fraction: f64,
    rng: &mut impl Rng,
) -> (Vec<Example>, Vec<Example>) {
    let mut test = std::collections::HashSet::new();
    for unstable in [true, false] {
        let mut episodes: Vec<usize> = examples
            .iter()
            .filter(|e| e.unstable == unstable)
            .map(|e| e.episode)
            .collect();
        episodes.sort_unstable();
        episodes.dedup();
        episodes.retain(|e| !test.contains(e));
        episodes.shuffle(rng);
        let n_test = ((episodes.len() as f64) * test_fraction).round() as usize;
        test.extend(episodes.into_iter().take(n_test));
    }
    examples
        .into_iter()
        .partition(|e| !test.contains(&e.episode))
}

/// Generates examples from the recorded protocol episodes numbered `episodes` of
/// `distribution`, at uniformly drawn `f` and `n` of the paper's grid, on `threads` threads.
/// Episode `k` draws everything from `(seed, k)`, so consecutive ranges generated separately
/// (and saved, for a resumable generation) concatenate to the same examples as one range.
/// Returns all (unbalanced) examples.
///
/// # Errors
/// Protocol errors.
pub fn generate(
    stack: &ilc_eval::grid::Stack<'_>,
    distribution: ilc_eval::Distribution,
    episodes: std::ops::Range<usize>,
    seed: u64,
    threads: usize,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<Example>, ilc_eval::EvalError> {
    use ilc_eval::grid::{COUNTS, EpisodeJob, FREQUENCIES, run_episodes};
    use ilc_eval::protocol::Cell;
    use rand::SeedableRng;
    let jobs: Vec<EpisodeJob> = episodes
        .clone()
        .map(|k| {
            let seed = seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ k as u64;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let cell = Cell {
                distribution,
                frequency: FREQUENCIES[rng.random_range(0..FREQUENCIES.len())],
                interruptions: COUNTS[rng.random_range(0..COUNTS.len())],
            };
            EpisodeJob { cell, seed }
        })
        .collect();
    let outcomes = run_episodes(stack, &jobs, threads, &|| None, true, &|_| on_episode())?;
    let per_episode = episodes
        .zip(&outcomes)
        .map(|(k, outcome)| examples_from_episode(outcome, k));
    Ok(per_episode.into_iter().flatten().collect())
}

/// Errors of a resumable dataset generation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// A protocol episode failed.
    #[error(transparent)]
    Protocol(#[from] ilc_eval::EvalError),
    /// A chunk file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The folder holds chunks generated by another stack or seed.
    #[error(
        "{dir} holds dataset chunks of another run ({found}, now {expected}): delete the folder or choose another output folder"
    )]
    StaleChunks {
        /// The chunk folder.
        dir: String,
        /// What made the chunks there.
        found: String,
        /// What this run would make.
        expected: String,
    },
}

/// [`generate`] in chunks of `chunk` episodes, each saved in `dir` as
/// `<distribution>_<first>_<end>.json` (atomically: temp file + rename) and loaded instead of
/// regenerated when present, so an interrupted generation resumes where it stopped. `run_id`
/// names everything that determines the examples (policy, transformer, embedder, seed); a
/// folder made by another run is refused rather than silently mixed in. `on_episode` is called
/// per episode, also for loaded chunks.
///
/// # Errors
/// [`DatasetError`].
#[allow(clippy::too_many_arguments)]
pub fn generate_resumable(
    stack: &ilc_eval::grid::Stack<'_>,
    distribution: ilc_eval::Distribution,
    episodes: usize,
    seed: u64,
    threads: usize,
    dir: &std::path::Path,
    chunk: usize,
    run_id: &str,
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<Example>, DatasetError> {
    let io = |path: &std::path::Path, e: &dyn std::fmt::Display| DatasetError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
    let id_path = dir.join("run_id.txt");
    match std::fs::read_to_string(&id_path) {
        Ok(found) if found != run_id => {
            return Err(DatasetError::StaleChunks {
                dir: dir.display().to_string(),
                found,
                expected: run_id.to_string(),
            });
        }
        Ok(_) => {}
        Err(_) => std::fs::write(&id_path, run_id).map_err(|e| io(&id_path, &e))?,
    }
    let name = distribution.name();
    let mut all = Vec::new();
    for start in (0..episodes).step_by(chunk.max(1)) {
        let end = (start + chunk.max(1)).min(episodes);
        let path = dir.join(format!("{name}_{start:06}_{end:06}.json"));
        let examples: Vec<Example> = match std::fs::read(&path) {
            Ok(bytes) => {
                let examples = serde_json::from_slice(&bytes).map_err(|e| io(&path, &e))?;
                (start..end).for_each(|_| on_episode());
                examples
            }
            Err(_) => {
                let examples =
                    generate(stack, distribution, start..end, seed, threads, on_episode)?;
                let tmp = path.with_extension("json.tmp");
                let bytes = serde_json::to_vec(&examples).map_err(|e| io(&path, &e))?;
                std::fs::write(&tmp, bytes).map_err(|e| io(&tmp, &e))?;
                std::fs::rename(&tmp, &path).map_err(|e| io(&path, &e))?;
                examples
            }
        };
        all.extend(examples);
    }
    Ok(all)
}

//! Generates annotated demonstrations for the behavior transformer (a third per category).
//!
//! `cargo run --release --example generate_demos -- --count 3000 --out runs/demos [--policy assets/policy]`
//!
//! More of one category for a set already made with the same seed (demonstration `k` depends
//! only on the seed and `k`; its category is the `k % 3`-th): e.g. 4,000 new compositions
//! beside `--count 4000 --seed 8`:
//! `generate_demos --seed 8 --first 4000 --count 16000 --category composition --out runs/comp8`;
//! `train_behavior --demos A --demos B` trains on both.
//!
//! `--executed-by DIR`: a trained transformer executes the instructions (its commands drive the
//! policy) and the oracle only labels each tick with the command it should have given (DAgger):
//! `generate_demos --executed-by assets/behavior/ppo_finetune_averaged --seed 9 --category composition --count 9000 --out runs/dagger9`.
//!
//! `--parallel`: every demonstration a parallel composition, which a uniform draw of
//! compositions rarely gives (`generate_demos --parallel --seed 38 --count 1500 --out runs/parallel38`);
//! `--unconstrained-parallel`: only those whose translation has no constraint.

use std::collections::HashMap;
use std::path::PathBuf;

use clap::Parser;
use ilc::stack::{DEFAULT_POLICY, LoadedStack};
use ilc_behavior::demonstrations::{
    InstructionDraw, TransformerExecutor, generate, instruction_of,
};
use ilc_behavior::grammar::Category;
use ilc_language::Embedder;
use ilc_policy::PolicyConfig;
use ilc_sim::CassieModel;
use indicatif::{ProgressBar, ProgressStyle};

/// Annotated demonstrations for the behavior transformer, executed by a locomotion policy.
#[derive(Parser)]
struct Args {
    /// Folder with the locomotion policy.
    #[arg(long, default_value = DEFAULT_POLICY)]
    policy: PathBuf,
    /// Generate the demonstrations numbered below this (numbers `k % 3` = 0, 1, 2 are a
    /// primitive, a constrained primitive and a composition).
    #[arg(long, default_value_t = 3000)]
    count: usize,
    /// First demonstration number to generate.
    #[arg(long, default_value_t = 0)]
    first: usize,
    /// Only the numbers of this category (primitive, constrained or composition).
    #[arg(long)]
    category: Option<Category>,
    /// Every demonstration a parallel composition ("T while G", drawn uniformly among them)
    /// instead of a third per category: a uniform draw of compositions is parallel 1.3 % of
    /// the time.
    #[arg(long, conflicts_with = "category")]
    parallel: bool,
    /// Every demonstration an unconstrained parallel composition ("walk forward while turning
    /// left"), which runs for the whole context: 1 in 13 parallel compositions.
    #[arg(long, conflicts_with_all = ["category", "parallel"])]
    unconstrained_parallel: bool,
    /// Output folder (states.bin, targets.bin, index.json).
    #[arg(long, default_value = "runs/demos")]
    out: PathBuf,
    /// Seed.
    #[arg(long, default_value_t = 5)]
    seed: u64,
    /// Let this behavior transformer execute the instructions, the oracle only labelling the
    /// ticks (DAgger: the states its own commands lead to).
    #[arg(long)]
    executed_by: Option<PathBuf>,
    /// Embedder of `--executed-by` (default: the installed all-MiniLM-L6-v2).
    #[arg(long, requires = "executed_by")]
    model: Option<String>,
    /// Threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let draw = match (args.parallel, args.unconstrained_parallel) {
        (true, _) => InstructionDraw::Parallel,
        (_, true) => InstructionDraw::UnconstrainedParallel,
        _ => InstructionDraw::Grammar,
    };
    let numbers: Vec<usize> = (args.first..args.count)
        .filter(|&k| args.category.is_none_or(|c| Category::ALL[k % 3] == c))
        .collect();
    anyhow::ensure!(
        !numbers.is_empty(),
        "no demonstration numbered from --first {} below --count {} (of --category {:?}): raise --count",
        args.first,
        args.count,
        args.category
            .map_or("any".to_string(), |c| format!("{c:?}"))
    );
    let mut sim = PolicyConfig::load(&args.policy.join("policy.json"))?.sim;
    sim.physics_rate_hz = 2000.0;
    let model = CassieModel::embedded()?;
    let stack = args
        .executed_by
        .as_ref()
        .map(|dir| LoadedStack::load(&args.policy, dir, args.model.as_deref()))
        .transpose()?;
    let mut embeddings = HashMap::new();
    if let Some(stack) = &stack {
        let mut instructions: Vec<String> = numbers
            .iter()
            .map(|&k| instruction_of(k, args.seed, draw))
            .collect();
        instructions.sort();
        instructions.dedup();
        for chunk in instructions.chunks(256) {
            let texts: Vec<&str> = chunk.iter().map(String::as_str).collect();
            for (text, embedding) in chunk.iter().zip(stack.embedder.embed_batch(&texts)?) {
                embeddings.insert(text.clone(), embedding);
            }
        }
    }
    let executor = stack
        .as_ref()
        .zip(args.executed_by.as_ref())
        .map(|(stack, dir)| TransformerExecutor {
            behavior: &stack.behavior,
            embeddings: &embeddings,
            name: dir.display().to_string(),
        });
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let bar = ProgressBar::new(numbers.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} demonstrations ({eta})",
    )?);
    let dataset = generate(
        &model,
        &sim,
        &args.policy,
        executor.as_ref(),
        &numbers,
        args.seed,
        draw,
        threads,
        &|| bar.inc(1),
    )?;
    bar.finish();
    dataset.save(&args.out)?;
    let ticks = dataset.targets.len() / 4;
    let fell = dataset.index.demos.iter().filter(|d| d.fell).count();
    println!(
        "{} demonstrations, {ticks} ticks ({:.1} MB), {fell} ended in a fall, {:.0} s on {threads} threads -> {}",
        dataset.index.demos.len(),
        (dataset.states.len() * 4 + dataset.targets.len()) as f64 / 1e6,
        dataset.index.wall_seconds,
        args.out.display()
    );
    Ok(())
}

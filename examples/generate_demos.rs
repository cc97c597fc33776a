//! Generates annotated demonstrations for the behavior transformer (a third per category).
//!
//! `cargo run --release --example generate_demos -- --count 3000 --out runs/demos [--policy assets/policy]`

use std::path::PathBuf;

use clap::Parser;
use ilc_behavior::demonstrations::generate;
use ilc_policy::PolicyConfig;
use ilc_sim::CassieModel;
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
struct Args {
    /// Folder with the locomotion policy.
    #[arg(long, default_value = "assets/policy")]
    policy: PathBuf,
    /// Number of demonstrations (rounded to a multiple of 3 categories by the sampler's order).
    #[arg(long, default_value_t = 3000)]
    count: usize,
    /// Output folder (states.bin, targets.bin, index.json).
    #[arg(long, default_value = "runs/demos")]
    out: PathBuf,
    /// Seed.
    #[arg(long, default_value_t = 5)]
    seed: u64,
    /// Threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(args.count > 0, "--count must be at least 1");
    let mut sim = PolicyConfig::load(&args.policy.join("policy.json"))?.sim;
    sim.physics_rate_hz = 2000.0;
    let model = CassieModel::embedded()?;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let bar = ProgressBar::new(args.count as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} demonstrations ({eta})",
    )?);
    let dataset = generate(
        &model,
        &sim,
        &args.policy,
        args.count,
        args.seed,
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

//! Interpolates two behavior transformers of one lineage in weight space:
//! `(1 - fraction) * FROM + fraction * TO` ([`ilc_behavior::interpolation::interpolate`]), e.g.
//! the default transformer and a DAgger continuation of it.
//!
//! ```text
//! cargo run --release --example interpolate_behavior -- --from assets/behavior/ppo_finetune_averaged \
//!     --to assets/behavior/dagger23 --fraction 0.5 --out runs/soup23_50
//! ```

use std::path::PathBuf;

use clap::Parser;
use ilc_behavior::interpolation::interpolate;

/// Interpolate two behavior transformers of one lineage (one continued from the other).
#[derive(Parser)]
struct Args {
    /// Folder with the first transformer (behavior.{safetensors,json}): fraction 0.
    #[arg(long)]
    from: PathBuf,
    /// Folder with the second, continued from the first (train_behavior --init): fraction 1.
    #[arg(long)]
    to: PathBuf,
    /// Share of the second model, 0 to 1.
    #[arg(long, default_value_t = 0.5)]
    fraction: f64,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    interpolate(&args.from, &args.to, args.fraction, &args.out)?;
    println!(
        "{:.3} x {} + {:.3} x {} -> {}",
        1.0 - args.fraction,
        args.from.display(),
        args.fraction,
        args.to.display(),
        args.out.display()
    );
    Ok(())
}

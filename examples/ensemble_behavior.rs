//! Joins students distilled from one teacher (`distill_instructions` with different seeds) into
//! one transformer whose instruction encoder is their ensemble
//! ([`ilc_behavior::ensemble::join`]): the members' language parts are averaged, everything
//! after them is the teacher's.
//!
//! ```text
//! cargo run --release --example ensemble_behavior -- --member runs/distill9 \
//!     --member runs/distill25s3 --member runs/distill25s4 --out runs/ensemble3
//! ```

use std::path::PathBuf;

use clap::Parser;
use ilc_behavior::ensemble::join;

/// Join distilled students of one teacher into an ensemble of instruction encoders.
#[derive(Parser)]
struct Args {
    /// Folder of one member (behavior.{safetensors,json}); give at least two.
    #[arg(long, required = true)]
    member: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = join(&args.member, &args.out)?;
    println!(
        "{} instruction encoders -> {}",
        config.model.instruction_encoders,
        args.out.display()
    );
    Ok(())
}

//! Prints the wordings `ilc_behavior::paraphrase` gives grammar instructions, the ones the
//! instruction distillation (`distill_instructions`) is taught, as JSON Lines
//! `{"text": wording, "canonical": instruction}`: the format `eval_generalization --commands`
//! reads, so a sample can be run through the stack, and the input of `embed`.
//!
//! `cargo run --release --example paraphrase -- --instruction "step right while turning left" --wordings 20`
//!
//! Each instruction's wordings come first with the instruction itself (`--broad`: only in the
//! broad verbs, without it), fewer when the generator runs out of distinct ones.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use ilc_behavior::paraphrase;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Print the paraphrase generator's wordings of grammar instructions.
#[derive(Parser)]
struct Args {
    /// A grammar instruction (repeatable).
    #[arg(long)]
    instruction: Vec<String>,
    /// A file of grammar instructions, one per line (blank lines skipped).
    #[arg(long)]
    instructions: Option<PathBuf>,
    /// Wordings per instruction.
    #[arg(long, default_value_t = 12)]
    wordings: usize,
    /// Say every part in the broad verbs ("pivot", "scoot", ...) instead of the wide banks.
    #[arg(long)]
    broad: bool,
    /// Seed of the draws.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut instructions = args.instruction.clone();
    if let Some(path) = &args.instructions {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading instructions from {}", path.display()))?;
        instructions.extend(
            text.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .map(str::to_string),
        );
    }
    anyhow::ensure!(
        !instructions.is_empty(),
        "give at least one grammar instruction with --instruction or --instructions"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
    for instruction in &instructions {
        let wordings = if args.broad {
            paraphrase::broad_wordings(instruction, args.wordings, &mut rng)
        } else {
            paraphrase::wide_wordings(instruction, args.wordings, 0.0, &mut rng)
        }
        .with_context(|| format!("'{instruction}' is not an instruction of the grammar"))?;
        for text in wordings {
            let line = serde_json::json!({"text": text, "canonical": instruction});
            writeln!(stdout, "{line}")?;
        }
    }
    stdout.flush()?;
    Ok(())
}

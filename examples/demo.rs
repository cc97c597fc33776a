//! The main job: language control of the simulated Cassie, interruptible at any moment.
//!
//! `cargo run --release --example demo` runs the default scenario (`configs/demo.script`: an
//! adversarial interruption at a bad moment) twice, without and with the detector gate, and
//! prints where the timelines, plots and recordings are.
//!
//! `cargo run --release --example demo -- --live` reads instructions typed on stdin while the
//! robot moves (50 Hz wall-clock pacing; Ctrl-D or Ctrl-C ends and writes the timeline).
//!
//! `cargo run --release --example demo -- --script FILE` runs lines `<seconds> <instruction>` as
//! fast as it can, reproducibly. `--no-gate` turns the detector's mitigation off.
//!
//! Every run writes into `--out`: `timeline.json`, `plot.png` and `robot.gif` (headless
//! tracking-camera recording; `--no-record` skips it).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::Parser;
use ilc::live::{
    Decision, InstructionCheck, LiveOptions, LiveSession, ScriptLine, Timeline, parse_script,
    plot_timeline, run_live, run_script,
};
use ilc::render::write_gif;
use ilc::stack::{ClauseReadingEmbedder, GateArgs, LoadedStack, StackArgs};
use ilc_language::Embedder;
use ilc_sim::RobotSim;
use indicatif::{ProgressBar, ProgressStyle};

/// The default scenario.
const DEFAULT_SCRIPT: &str = include_str!("../configs/demo.script");
/// The gate's threshold on P(unstable) in the default scenario unless `--threshold` is given.
/// The detector's stored threshold (TPR 99 % on its test set, FPR 52 %) defers nearly every
/// interruption; at 0.5 the scenario's reversal is deferred until the state allows it.
const DEFAULT_SCENARIO_THRESHOLD: f32 = 0.5;

/// Language control of the simulated Cassie, interruptible at any moment: the default scenario
/// without and with the detector gate, a script, or live typed instructions.
#[derive(Parser)]
struct Args {
    /// Read instructions from stdin while the robot moves.
    #[arg(long, conflicts_with = "script")]
    live: bool,
    /// Run a script of `<seconds> <instruction>` lines instead.
    #[arg(long)]
    script: Option<PathBuf>,
    /// Simulated seconds of a scripted run (default: 6 s after the last line); the longest a
    /// live run lasts (default: until the input ends).
    #[arg(long)]
    seconds: Option<f64>,
    /// Turn the detector's mitigation off.
    #[arg(long)]
    no_gate: bool,
    /// Skip the robot recording.
    #[arg(long)]
    no_record: bool,
    /// Output folder.
    #[arg(long, default_value = "runs/demo")]
    out: PathBuf,
    /// Seed of the robot's randomised start and dynamics.
    #[arg(long, default_value_t = 3)]
    seed: u64,
    /// Embed every instruction as it was typed, as one sentence, instead of in its reading form
    /// (`ilc_behavior::lexicon::reading_form`: tidy, untaught motion words in taught ones) with
    /// a composition outside the grammar read clause by clause
    /// (`ilc::stack::ClauseReadingEmbedder`).
    #[arg(long)]
    whole_sentences: bool,
    #[command(flatten)]
    stack: StackArgs,
    #[command(flatten)]
    gate: GateArgs,
}

/// What one run needs besides its instructions.
struct Run<'a> {
    stack: &'a LoadedStack,
    /// Reads compositions clause by clause before embedding (`None`: `--whole-sentences`).
    clause_reader: Option<&'a ClauseReadingEmbedder<'a>>,
    check: &'a InstructionCheck,
    args: &'a Args,
    gate: GateArgs,
}

type Frames = Vec<(Vec<ilc_sim::Shape>, [f64; 3], String)>;

impl Run<'_> {
    /// Embeds the instructions: the clause reader, or the stack's embedder.
    fn embedder(&self) -> &dyn Embedder {
        match self.clause_reader {
            Some(reader) => reader,
            None => &self.stack.embedder,
        }
    }

    fn session(&self, gate: bool) -> anyhow::Result<LiveSession<'_>> {
        let gate = if gate {
            let g = self.gate.gate(&self.stack.embedder)?;
            let name = format!("detector {}", self.gate.detector.display());
            Some((name, Box::new(g) as Box<dyn ilc_eval::Gate>))
        } else {
            None
        };
        Ok(LiveSession::new(
            self.stack,
            self.check,
            gate,
            self.args.seed,
        )?)
    }

    /// Records every second tick (25 frames/s) unless `--no-record`.
    fn record(&self, frames: &mut Frames, session: &LiveSession<'_>) {
        let state = session.sim().state();
        if !self.args.no_record && state.tick.is_multiple_of(2) {
            let status = session.status();
            let caption = format!(
                "t = {:.1} s  {}  vx = {:+.2} m/s",
                status.time,
                status.instruction.as_deref().unwrap_or("-"),
                status.speed[0]
            );
            frames.push((session.sim().shapes(), state.pelvis_position_world, caption));
        }
    }

    fn scripted(&self, script: &[ScriptLine], gate: bool, out: &Path) -> anyhow::Result<Timeline> {
        let seconds = self
            .args
            .seconds
            .unwrap_or_else(|| script.last().map_or(0.0, |l| l.time) + 6.0);
        let mut session = self.session(gate)?;
        let bar = ProgressBar::new((seconds * 50.0).round() as u64);
        bar.set_style(ProgressStyle::with_template(
            "{bar:30} {pos}/{len} ticks {msg}",
        )?);
        let mut frames = Frames::new();
        run_script(
            &mut session,
            self.embedder(),
            script,
            seconds,
            |s| {
                bar.inc(1);
                bar.set_message(s.status().to_string());
                self.record(&mut frames, s);
            },
            |message| bar.println(message),
        )?;
        bar.finish_and_clear();
        self.write(session.finish(), &frames, out)
    }

    fn live(&self, out: &Path) -> anyhow::Result<Timeline> {
        let mut session = self.session(!self.args.no_gate)?;
        let stop = Arc::new(AtomicBool::new(false));
        let handler_stop = Arc::clone(&stop);
        ctrlc::set_handler(move || handler_stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
        let bar = ProgressBar::new_spinner();
        bar.println(
            "Type an instruction and press Enter (e.g. \"walk forward\", \"turn left for 3 steps\"); Ctrl-D or Ctrl-C ends.",
        );
        let mut frames = Frames::new();
        run_live(
            &mut session,
            self.embedder(),
            std::io::BufReader::new(std::io::stdin()),
            LiveOptions {
                realtime: true,
                max_seconds: self.args.seconds,
            },
            &stop,
            |s| {
                if s.sim().state().tick.is_multiple_of(5) {
                    bar.set_message(s.status().to_string());
                    bar.tick();
                }
                self.record(&mut frames, s);
            },
            |message| bar.println(message),
        )?;
        bar.finish_and_clear();
        self.write(session.finish(), &frames, out)
    }

    fn write(
        &self,
        mut timeline: Timeline,
        frames: &Frames,
        out: &Path,
    ) -> anyhow::Result<Timeline> {
        let readings = self.clause_reader.map(|r| r.readings()).unwrap_or_default();
        for record in &mut timeline.interruptions {
            record.read_as = readings
                .iter()
                .find(|(text, _)| text == record.text.trim())
                .map(|(_, canonical)| canonical.clone());
        }
        std::fs::create_dir_all(out)?;
        std::fs::write(
            out.join("timeline.json"),
            serde_json::to_string_pretty(&timeline)?,
        )?;
        let title = match &timeline.gate {
            Some(_) => "Cassie, detector gate",
            None => "Cassie, no gate",
        };
        plot_timeline(&timeline, title, &out.join("plot.png"))?;
        if !frames.is_empty() {
            write_gif(&out.join("robot.gif"), frames, 40)?;
        }
        summarize(&timeline, out);
        Ok(timeline)
    }
}

/// Prints what happened to each instruction (and what it was read as, when it was read clause
/// by clause or in other words) and whether the robot fell.
fn summarize(timeline: &Timeline, out: &Path) {
    println!(
        "{} ({}):",
        out.display(),
        timeline.gate.as_deref().unwrap_or("no gate")
    );
    for r in &timeline.interruptions {
        let what = match r.decision {
            Decision::Switched if r.deferred_ticks > 0 => format!(
                "deferred {} ticks, switched at {:.2} s",
                r.deferred_ticks,
                r.switch_time.unwrap_or(r.time)
            ),
            Decision::Switched if r.gentle => format!(
                "switched gently at {:.2} s",
                r.switch_time.unwrap_or(r.time)
            ),
            Decision::Switched => format!("switched at {:.2} s", r.switch_time.unwrap_or(r.time)),
            other => {
                format!("{other:?} {}", r.message.as_deref().unwrap_or_default()).to_lowercase()
            }
        };
        let made_gentle = r
            .made_gentle_time
            .map(|t| format!(", made gentle at {t:.2} s"))
            .unwrap_or_default();
        let read_as = r
            .read_as
            .as_ref()
            .map(|canonical| format!(" (read as \"{canonical}\")"))
            .unwrap_or_default();
        println!(
            "  {:6.2} s  {:<40} {what}{made_gentle}{read_as}",
            r.time,
            format!("\"{}\"", r.text)
        );
    }
    let falls: Vec<String> = timeline
        .events
        .iter()
        .filter(|e| e.kind == ilc::live::EventKind::Fell)
        .map(|e| format!("{:.2} s", e.time))
        .collect();
    if falls.is_empty() {
        println!("  stayed up");
    } else {
        println!("  FELL at {}", falls.join(", "));
    }
    println!(
        "  timeline {0}/timeline.json, plot {0}/plot.png, robot {0}/robot.gif",
        out.display()
    );
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let stack = args.stack.load()?;
    let check = InstructionCheck::new(&stack.embedder)?;
    let clause_reader = if args.whole_sentences {
        None
    } else {
        Some(ClauseReadingEmbedder::new(&stack)?)
    };
    let mut run = Run {
        stack: &stack,
        clause_reader: clause_reader.as_ref(),
        check: &check,
        args: &args,
        gate: args.gate.clone(),
    };
    if args.live {
        run.live(&args.out)?;
        return Ok(());
    }
    if let Some(path) = &args.script {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the script {}", path.display()))?;
        run.scripted(&parse_script(&text)?, !args.no_gate, &args.out)?;
        return Ok(());
    }
    let script = parse_script(DEFAULT_SCRIPT)?;
    let threshold = *run.gate.threshold.get_or_insert(DEFAULT_SCENARIO_THRESHOLD);
    println!(
        "default scenario (configs/demo.script), first without the gate, then with it (threshold {threshold})"
    );
    let without = run.scripted(&script, false, &args.out.join("without_gate"))?;
    if args.no_gate {
        return Ok(());
    }
    let with = run.scripted(&script, true, &args.out.join("with_gate"))?;
    println!(
        "without the gate the robot {}; with it the robot {}",
        if without.fell { "fell" } else { "stayed up" },
        if with.fell { "fell" } else { "stayed up" }
    );
    Ok(())
}

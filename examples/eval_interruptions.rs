//! The interruption protocol over the paper's grid.
//!
//! `cargo run --release --example eval_interruptions -- --distribution both --episodes-per-cell 16 --json out.json --plot out/ [--shard 0/4] [--seed 1]`
//! `cargo run --release --example eval_interruptions -- --distribution adversarial --frequencies 1.5,1.75 --counts 4 --episodes-per-cell 256 --json cells.json` (other cells)
//! `cargo run --release --example eval_interruptions -- merge --json all.json --plot out/ shard0.json shard1.json ...`
//! `cargo run --release --example eval_interruptions -- compare --baseline none.json --plot tradeoff.png [--plot-gentle gentle.png] paper:0.5=gated.json ...` (paired gate figures)

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Parser, Subcommand, ValueEnum};
use ilc::plot::heatmap;
use ilc::stack::{GateArgs, StackArgs};
use ilc_eval::Distribution;
use ilc_eval::grid::{
    COUNTS, CellResult, FREQUENCIES, Fall, GateTotals, GridConfig, falls_not_in, merge, run_grid,
};
use ilc_language::Embedder;
use indicatif::{ProgressBar, ProgressStyle};

/// The interruption protocol: random or adversarial interruptions at frequency f, n times, over
/// the paper's grid (sharded, mergeable), optionally behind the detector gate.
#[derive(Parser)]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Combine shard outputs into one result.
    Merge {
        /// Where to write the merged JSON.
        #[arg(long)]
        json: PathBuf,
        /// Folder for the heatmaps.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Shard JSON files.
        inputs: Vec<PathBuf>,
    },
    /// Paired gate figures: runs of the same episodes (grid, seed and shards) with a gate
    /// against the run without one. Prints per run and distribution the falls, the falls new
    /// against the baseline (episodes that fell here and not there; against a `--gate
    /// drop-all` baseline, the falls the interruptions caused), the failure reduction, the
    /// interruptions ignored and the mean delay per interruption; the JSON lists the new falls.
    Compare {
        /// The run without a gate (or any reference run of the same episodes): result files,
        /// comma-separated (shards are summed).
        #[arg(long)]
        baseline: String,
        /// Where to write the figures (JSON).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Where to draw failure reduction against interruptions ignored (PNG), one line per
        /// series, beside the paper's figures.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Where to draw failure reduction against the share of interruptions switched gently
        /// (PNG; for `--gentle-acceleration` runs, which ignore none), one line per series.
        #[arg(long)]
        plot_gentle: Option<PathBuf>,
        /// A `--gate drop-all` run of the same episodes (result files, comma-separated): the
        /// baseline's falls that do not happen with every interruption dropped are the falls
        /// the interruptions caused. Adds per distribution their share of all falls (what a
        /// mitigation avoids at most, unless a switch saves a robot that its earlier
        /// instruction would have felled), and per run the caused falls it keeps (its falls not
        /// in this run) and the share of them it avoids; the gentle plot draws that share.
        #[arg(long)]
        floor: Option<String>,
        /// Gated runs as `SERIES:POINT=FILE[,FILE...]` (the points of one series, e.g. a
        /// threshold sweep, are drawn as one line in the order given; `NAME=FILE` is a series
        /// of one point).
        runs: Vec<String>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Which {
    Random,
    Adversarial,
    Both,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Interruption distribution(s).
    #[arg(long, value_enum, default_value = "both")]
    distribution: Which,
    /// Episodes per (distribution, f, n) cell; the paper used 2048.
    #[arg(long, default_value_t = 16)]
    episodes_per_cell: usize,
    /// Where to write the results.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Folder for the heatmaps (PNG and SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Run shard i of N ("i/N").
    #[arg(long, default_value = "0/1")]
    shard: String,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Interruption frequencies f (1/s), comma-separated; default: the paper's. An episode's
    /// seed reads f rounded to 0.1, so frequencies that round alike run the same episodes.
    #[arg(long, value_delimiter = ',', default_values_t = FREQUENCIES)]
    frequencies: Vec<f64>,
    /// Interruption counts n, comma-separated; default: the paper's.
    #[arg(long, value_delimiter = ',', default_values_t = COUNTS)]
    counts: Vec<u32>,
    #[command(flatten)]
    stack: StackArgs,
    /// Mitigation: none, the learned detector, or drop-all (a reference, not a mitigation:
    /// every interruption dropped, so the falls left are those the interruptions did not cause).
    #[arg(long, value_enum, default_value = "none")]
    gate: GateKind,
    /// The detector (with `--gate detector`).
    #[command(flatten)]
    detector: GateArgs,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum GateKind {
    None,
    Detector,
    DropAll,
}

fn parse_shard(text: &str) -> anyhow::Result<(usize, usize)> {
    let (i, n) = text
        .split_once('/')
        .context("--shard must look like i/N, e.g. 0/4")?;
    let (i, n): (usize, usize) = (i.parse()?, n.parse()?);
    if n == 0 || i >= n {
        bail!("--shard {text}: need 0 <= i < N");
    }
    Ok((i, n))
}

/// An interruption frequency (1/s) as a label: at most three decimals ("0.4", "1.667").
fn frequency_label(frequency: f64) -> String {
    format!("{}", (frequency * 1e3).round() / 1e3)
}

fn plot_cells(dir: &Path, cells: &[CellResult]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    for distribution in [Distribution::Random, Distribution::Adversarial] {
        let mine: Vec<&CellResult> = cells
            .iter()
            .filter(|c| c.distribution == distribution)
            .collect();
        if mine.is_empty() {
            continue;
        }
        let mut freqs: Vec<f64> = mine.iter().map(|c| c.frequency).collect();
        freqs.sort_by(f64::total_cmp);
        freqs.dedup();
        let mut counts: Vec<u32> = mine.iter().map(|c| c.interruptions).collect();
        counts.sort();
        counts.dedup();
        let values: Vec<Vec<f64>> = counts
            .iter()
            .map(|&n| {
                freqs
                    .iter()
                    .map(|&f| {
                        mine.iter()
                            .find(|c| c.interruptions == n && c.frequency == f)
                            .map_or(f64::NAN, |c| c.failure_pct)
                    })
                    .collect()
            })
            .collect();
        let name = distribution.name();
        for ext in ["png", "svg"] {
            heatmap(
                &dir.join(format!("failure_{name}.{ext}")),
                &format!("Failure rate (%), {name} interruptions"),
                "interruption frequency f (1/s)",
                "interruptions n",
                &counts.iter().map(|n| n.to_string()).collect::<Vec<_>>(),
                &freqs
                    .iter()
                    .map(|f| frequency_label(*f))
                    .collect::<Vec<_>>(),
                &values,
            )?;
        }
    }
    Ok(())
}

fn code_version() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map_or_else(
            || env!("CARGO_PKG_VERSION").to_string(),
            |o| String::from_utf8_lossy(&o.stdout).trim().to_string(),
        )
}

/// Writes `text` to `path` through a temporary file and a rename, so that a run killed while
/// writing never leaves a partial result where a complete one is expected.
fn write_atomically(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// What made a run's results, apart from its shard and code version: shards merge only when
/// these agree (policy, transformer and its weights' precision, embedder, lanes, gate, grid and seed).
fn run_identity(report: &serde_json::Value) -> serde_json::Value {
    let mut config = report["config"].clone();
    if let Some(c) = config.as_object_mut() {
        c.remove("shard");
    }
    serde_json::json!({
        "policy": report["policy"],
        "behavior": report["behavior"],
        // Shards written before the option ran the transformer as trained (null).
        "transformer_weights": report["transformer_weights"],
        "embedder": report["embedder"],
        "lanes": report["lanes"],
        "gate": report["gate"],
        "config": config,
    })
}

/// Merges shard outputs of one run into `json` (and heatmaps in `plot`). Refuses shards of
/// different runs and a shard given twice; a merge of some of the shards is allowed (each
/// shard is a uniform sample of every cell) and says how many it holds.
fn merge_shards(json: &Path, plot: Option<&Path>, inputs: &[PathBuf]) -> anyhow::Result<()> {
    let mut shards = Vec::new();
    let mut falls: Option<Vec<Fall>> = Some(Vec::new());
    let mut identity = None;
    let mut seen = std::collections::BTreeSet::new();
    let mut total_shards = None;
    let mut code_versions = std::collections::BTreeSet::new();
    let mut wall_seconds = 0.0;
    for path in inputs {
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?,
        )?;
        let this = run_identity(&report);
        match &identity {
            None => identity = Some(this),
            Some(first) if *first != this => {
                let differing: Vec<&str> = [
                    "policy",
                    "behavior",
                    "transformer_weights",
                    "embedder",
                    "lanes",
                    "gate",
                    "config",
                ]
                .into_iter()
                .filter(|key| first[*key] != this[*key])
                .collect();
                bail!(
                    "{} comes from another run than {} (they differ in: {})",
                    path.display(),
                    inputs[0].display(),
                    differing.join(", ")
                )
            }
            Some(_) => {}
        }
        let shard: (usize, usize) = serde_json::from_value(report["config"]["shard"].clone())
            .with_context(|| format!("{} has no config.shard", path.display()))?;
        if *total_shards.get_or_insert(shard.1) != shard.1 {
            bail!(
                "{} splits the grid into {} shards, not {total_shards:?}",
                path.display(),
                shard.1
            );
        }
        if !seen.insert(shard.0) {
            bail!(
                "shard {}/{} is given twice ({})",
                shard.0,
                shard.1,
                path.display()
            );
        }
        if let Some(v) = report["code_version"].as_str() {
            code_versions.insert(v.to_string());
        }
        wall_seconds += report["wall_seconds"].as_f64().unwrap_or(0.0);
        falls = with_falls(falls, shard_falls(&report, path)?);
        shards.push(
            serde_json::from_value::<Vec<CellResult>>(report["cells"].clone())
                .with_context(|| format!("{} has no valid 'cells'", path.display()))?,
        );
    }
    let cells = merge(&shards)?;
    if let Some(falls) = &mut falls {
        let position = |fall: &Fall| cells.iter().position(|c| c.cell().same_as(&fall.cell));
        falls.sort_by_key(|f| (position(f), f.index));
    }
    let total_shards = total_shards.unwrap_or(0);
    if seen.len() < total_shards {
        eprintln!(
            "warning: {} of {total_shards} shards merged; every cell holds a uniform part of its episodes",
            seen.len()
        );
    }
    write_atomically(
        json,
        &serde_json::to_string_pretty(&serde_json::json!({
            "cells": cells,
            "falls": falls,
            "run": identity,
            "shards_merged": seen,
            "shards_total": total_shards,
            "code_versions": code_versions,
            "wall_seconds_summed": wall_seconds,
            "merged_from": inputs,
        }))?,
    )?;
    if let Some(dir) = plot {
        plot_cells(dir, &cells)?;
    }
    Ok(())
}

/// The episodes that fell in a result file (shard or merge); `None` for files written before
/// they were recorded (session 36), or merged from such files.
fn shard_falls(report: &serde_json::Value, path: &Path) -> anyhow::Result<Option<Vec<Fall>>> {
    match &report["falls"] {
        serde_json::Value::Null => Ok(None),
        falls => serde_json::from_value(falls.clone())
            .map(Some)
            .with_context(|| format!("{} has 'falls' that are not fall records", path.display())),
    }
}

/// The falls gathered so far with one more shard's; `None` once a shard lacks them.
fn with_falls(gathered: Option<Vec<Fall>>, shard: Option<Vec<Fall>>) -> Option<Vec<Fall>> {
    let (mut gathered, shard) = (gathered?, shard?);
    gathered.extend(shard);
    Some(gathered)
}

/// Result files of one run (comma-separated shards), read.
struct LoadedRun {
    /// Every shard's cells.
    cells: Vec<CellResult>,
    /// Every shard's falls, when all of them recorded theirs.
    falls: Option<Vec<Fall>>,
    /// The grid they ran: its configuration without the shard, and the shards.
    grid: serde_json::Value,
}

fn load_run(files: &str) -> anyhow::Result<LoadedRun> {
    let mut cells = Vec::new();
    let mut falls: Option<Vec<Fall>> = Some(Vec::new());
    let mut grid: Option<serde_json::Value> = None;
    let mut shards = Vec::new();
    for path in files.split(',') {
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(path).with_context(|| format!("reading {path}"))?,
        )
        .with_context(|| format!("{path} is not JSON"))?;
        let mut config = report["config"].clone();
        let shard = config
            .as_object_mut()
            .and_then(|c| c.remove("shard"))
            .with_context(|| {
                format!("{path} has no config.shard: not an eval_interruptions result")
            })?;
        match &grid {
            None => grid = Some(config),
            Some(first) if *first != config => {
                bail!("{path}: another grid configuration than the other files of its run")
            }
            Some(_) => {}
        }
        shards.push(shard);
        falls = with_falls(falls, shard_falls(&report, Path::new(path))?);
        cells.extend(
            serde_json::from_value::<Vec<CellResult>>(report["cells"].clone())
                .with_context(|| format!("{path} has no valid 'cells'"))?,
        );
    }
    shards.sort_by_key(|s| s.to_string());
    Ok(LoadedRun {
        cells,
        falls,
        grid: serde_json::json!({ "config": grid, "shards": shards }),
    })
}

/// The paper's gate figures (failure reduction, and the bound it gives for interruptions
/// ignored, %) per distribution.
fn paper_gate(distribution: Distribution) -> (f64, f64) {
    match distribution {
        Distribution::Random => (73.5, 1.0),
        Distribution::Adversarial => (80.1, 3.0),
    }
}

/// What a gate gives up for the falls it avoids: the x axis of a `compare` plot.
#[derive(Clone, Copy)]
enum Cost {
    /// Interruptions ignored (%), beside the paper's point and the goal.
    Ignored,
    /// Interruptions switched gently (%), beside the goal's 90 % avoided.
    SwitchedGently,
}

/// The falls of `distribution` among `falls`.
fn falls_of(falls: &[Fall], distribution: Distribution) -> Vec<Fall> {
    falls
        .iter()
        .filter(|f| f.cell.distribution == distribution)
        .cloned()
        .collect()
}

/// The falls of a run with every interruption dropped, and per distribution the baseline's
/// falls the interruptions caused (random, adversarial).
struct Floor {
    falls: Vec<Fall>,
    /// The baseline's falls that are not among them: those the interruptions caused.
    caused: [usize; 2],
    /// Their share of the baseline's falls (%).
    caused_pct: [f64; 2],
}

impl Floor {
    /// The floor run in `files`, for `baseline_falls` of the episodes of `grid`.
    fn load(
        files: &str,
        grid: &serde_json::Value,
        baseline_falls: &[Fall],
    ) -> anyhow::Result<Self> {
        let run = load_run(files)?;
        anyhow::ensure!(
            run.grid == *grid,
            "--floor: not the baseline's episodes (grid, seed or shards differ)"
        );
        let falls = run
            .falls
            .context("--floor: its result files do not list their falls (rerun them)")?;
        let distributions = [Distribution::Random, Distribution::Adversarial];
        let baseline_falls = distributions.map(|d| falls_of(baseline_falls, d));
        let caused = [0, 1].map(|k| falls_not_in(&baseline_falls[k], &falls).len());
        let caused_pct =
            [0, 1].map(|k| 100.0 * caused[k] as f64 / baseline_falls[k].len().max(1) as f64);
        Ok(Self {
            falls,
            caused,
            caused_pct,
        })
    }
}

/// `eval_interruptions compare`: the table, the JSON and each plot of `plots` that has a path;
/// with a `floor` run, the falls the interruptions caused.
fn compare(
    baseline: &str,
    floor: Option<&str>,
    json: Option<&Path>,
    plots: &[(Cost, Option<PathBuf>)],
    runs: &[String],
) -> anyhow::Result<()> {
    let distributions = [Distribution::Random, Distribution::Adversarial];
    let LoadedRun {
        cells: base_cells,
        falls: base_falls,
        grid,
    } = load_run(baseline)?;
    let base = distributions.map(|d| GateTotals::of(&base_cells, d));
    let floor = floor
        .map(|files| {
            let base_falls = base_falls
                .as_deref()
                .context("--floor: the baseline's result files do not list their falls")?;
            Floor::load(files, &grid, base_falls)
        })
        .transpose()?;
    let mut caused_rows = Vec::new();
    println!(
        "| run | distribution | episodes | falls | new falls | reduction | ignored | mean delay (ticks) | switched gently | gentle ticks per gentle switch |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (d, t) in distributions.iter().zip(&base) {
        println!(
            "| baseline | {} | {} | {} ({:.2} %) | | | | | | |",
            d.name(),
            t.episodes,
            t.failures,
            t.failure_pct()
        );
    }
    let mut series: SeriesPoints = Vec::new();
    let mut figures = Vec::new();
    for run in runs {
        let (name, files) = run
            .split_once('=')
            .with_context(|| format!("{run}: give a gated run as SERIES:POINT=FILE[,FILE...]"))?;
        let LoadedRun {
            cells,
            falls,
            grid: this_grid,
        } = load_run(files)?;
        anyhow::ensure!(
            this_grid == grid,
            "{name}: not the baseline's episodes (grid, seed or shards differ)"
        );
        let totals = distributions.map(|d| GateTotals::of(&cells, d));
        for ((d, t), b) in distributions.iter().zip(&totals).zip(&base) {
            let reduction = t.failure_reduction_pct(b);
            let new_falls: Option<Vec<Fall>> = match (&falls, &base_falls) {
                (Some(run), Some(reference)) => Some(
                    falls_not_in(&falls_of(run, *d), reference)
                        .into_iter()
                        .cloned()
                        .collect(),
                ),
                _ => None,
            };
            println!(
                "| {name} | {} | {} | {} ({:.2} %) | {} | {} | {:.2} % | {:.2} | {:.2} % | {:.1} |",
                d.name(),
                t.episodes,
                t.failures,
                t.failure_pct(),
                new_falls
                    .as_ref()
                    .map_or("n/a".into(), |n| n.len().to_string()),
                reduction.map_or("n/a".into(), |r| format!("{r:.1} %")),
                t.ignored_pct(),
                t.mean_delay_ticks(),
                t.gentle_pct(),
                t.mean_gentle_ticks()
            );
            let mut figure = serde_json::json!({
                "run": name, "distribution": d.name(), "episodes": t.episodes,
                "failures": t.failures, "baseline_failures": b.failures,
                "failure_reduction_pct": reduction, "ignored_pct": t.ignored_pct(),
                "mean_delay_ticks": t.mean_delay_ticks(), "gentle_pct": t.gentle_pct(),
                "mean_gentle_ticks": t.mean_gentle_ticks(),
                "first_made_gentle_pct": t.first_made_gentle_pct(),
                "mean_first_gentle_ticks": t.mean_first_gentle_ticks(), "new_falls": new_falls,
            });
            if let Some(floor) = &floor {
                let run = falls.as_deref().with_context(|| {
                    format!("{name}: its result files do not list their falls, which --floor needs")
                })?;
                let k = usize::from(*d == Distribution::Adversarial);
                let kept = falls_not_in(&falls_of(run, *d), &floor.falls).len();
                let avoided = 100.0 * (1.0 - kept as f64 / floor.caused[k].max(1) as f64);
                caused_rows.push(format!(
                    "| {name} | {} | {kept} of {} | {avoided:.1} % |",
                    d.name(),
                    floor.caused[k]
                ));
                figure["caused_falls_kept"] = kept.into();
                figure["caused_falls_avoided_pct"] = avoided.into();
            }
            figures.push(figure);
        }
        let (series_name, point) = name.split_once(':').unwrap_or((name, ""));
        match series.iter_mut().find(|(s, _)| s == series_name) {
            Some((_, points)) => points.push((point.to_string(), totals)),
            None => series.push((series_name.to_string(), vec![(point.to_string(), totals)])),
        }
    }
    let caused_shares = floor.as_ref().map(|f| f.caused_pct);
    if let Some(floor) = &floor {
        println!();
        println!(
            "| run | distribution | falls the interruptions caused, kept | of those, avoided |"
        );
        println!("|---|---|---|---|");
        for ((d, caused), share) in distributions.iter().zip(floor.caused).zip(floor.caused_pct) {
            println!(
                "| baseline (the others fall with every interruption dropped too) | {} | {caused} | {share:.1} % of all its falls |",
                d.name()
            );
        }
        for row in &caused_rows {
            println!("{row}");
        }
    }
    if let Some(path) = json {
        let mut report = serde_json::json!({
            "baseline": baseline, "grid": grid, "runs": figures,
        });
        if let Some(floor) = &floor {
            report["floor"] = serde_json::json!({
                "caused_falls": { "random": floor.caused[0], "adversarial": floor.caused[1] },
                "caused_pct": { "random": floor.caused_pct[0], "adversarial": floor.caused_pct[1] },
            });
        }
        write_atomically(path, &serde_json::to_string_pretty(&report)?)?;
    }
    for (cost, path) in plots {
        if let Some(path) = path {
            plot_tradeoff(path, *cost, &base, caused_shares, &series)?;
        }
    }
    Ok(())
}

/// Per series its points: (label, the totals per distribution, random then adversarial).
type SeriesPoints = Vec<(String, Vec<(String, [GateTotals; 2])>)>;

/// Draws falls avoided against `cost`, a panel per distribution, a line per series; on the
/// gentle plot, the share of the falls the interruptions caused (%) when given.
fn plot_tradeoff(
    path: &Path,
    cost: Cost,
    base: &[GateTotals; 2],
    caused_shares: Option<[f64; 2]>,
    series: &SeriesPoints,
) -> anyhow::Result<()> {
    use ilc::plot::{LabelledPoint, PointSeries, labelled_points};
    let distributions = [Distribution::Random, Distribution::Adversarial];
    let panels: Vec<(String, Vec<PointSeries>)> = distributions
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let mut lines: Vec<PointSeries> = series
                .iter()
                .map(|(name, points)| PointSeries {
                    label: name.clone(),
                    points: points
                        .iter()
                        .filter_map(|(label, totals)| {
                            Some(LabelledPoint {
                                label: label.clone(),
                                x: match cost {
                                    Cost::Ignored => totals[k].ignored_pct(),
                                    Cost::SwitchedGently => totals[k].gentle_pct(),
                                },
                                y: totals[k].failure_reduction_pct(&base[k])?,
                            })
                        })
                        .collect(),
                })
                .collect();
            match cost {
                Cost::Ignored => {
                    let (paper_reduction, paper_ignored) = paper_gate(*d);
                    lines.push(PointSeries {
                        label: format!("paper (ignored under {paper_ignored} %)"),
                        points: vec![LabelledPoint {
                            label: "paper".into(),
                            x: paper_ignored,
                            y: paper_reduction,
                        }],
                    });
                    lines.push(PointSeries {
                        label: "goal (90 % avoided, under 1 % ignored)".into(),
                        points: vec![LabelledPoint {
                            label: "goal".into(),
                            x: 1.0,
                            y: 90.0,
                        }],
                    });
                }
                Cost::SwitchedGently => {
                    let level = |label: String, y: f64| PointSeries {
                        label,
                        points: [0.0, 100.0]
                            .map(|x| LabelledPoint {
                                label: String::new(),
                                x,
                                y,
                            })
                            .into(),
                    };
                    lines.push(level("goal (90 % avoided)".into(), 90.0));
                    if let Some(caused) = caused_shares {
                        lines.push(level(
                            format!(
                                "falls the interruptions caused ({:.1} %; the others fall with every interruption dropped)",
                                caused[k]
                            ),
                            caused[k],
                        ));
                    }
                }
            }
            let title = format!(
                "{} interruptions ({} falls without a gate)",
                d.name(),
                base[k].failures
            );
            (title, lines)
        })
        .collect();
    let (title, x_label) = match cost {
        Cost::Ignored => (
            "Gate: falls avoided against commands ignored (paired episodes)",
            "interruptions ignored (%)",
        ),
        Cost::SwitchedGently => (
            "Gentle switch: falls avoided against switches made gently (paired episodes)",
            "interruptions switched gently (%)",
        ),
    };
    labelled_points(path, title, x_label, "falls avoided (%)", &panels)
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Merge { json, plot, inputs }) => {
            return merge_shards(&json, plot.as_deref(), &inputs);
        }
        Some(Command::Compare {
            baseline,
            json,
            plot,
            plot_gentle,
            floor,
            runs,
        }) => {
            let plots = [(Cost::Ignored, plot), (Cost::SwitchedGently, plot_gentle)];
            return compare(&baseline, floor.as_deref(), json.as_deref(), &plots, &runs);
        }
        None => {}
    }
    let args = cli.run;
    let json = args.json.context("--json OUT is required")?;
    anyhow::ensure!(
        args.episodes_per_cell > 0,
        "--episodes-per-cell must be at least 1"
    );
    let shard = parse_shard(&args.shard)?;
    let distributions = match args.distribution {
        Which::Random => vec![Distribution::Random],
        Which::Adversarial => vec![Distribution::Adversarial],
        Which::Both => vec![Distribution::Random, Distribution::Adversarial],
    };
    let loaded = args.stack.load()?;
    let stack = loaded.stack(args.stack.lanes);
    let (policy_config, behavior, embedder) = (&loaded.policy, &loaded.behavior, &loaded.embedder);
    let config = GridConfig {
        distributions,
        frequencies: args.frequencies,
        counts: args.counts,
        episodes_per_cell: args.episodes_per_cell,
        seed: args.seed,
        shard,
    };
    let total = ilc_eval::grid::cells(&config).len() * config.episodes_per_cell / shard.1;
    let threads = args.stack.threads();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} episodes ({per_sec}, eta {eta}) {msg}",
    )?);
    let started = std::time::Instant::now();
    let detector = match args.gate {
        GateKind::None | GateKind::DropAll => None,
        GateKind::Detector => {
            // Every error of building the lanes' gates, found once here.
            args.detector.gate(embedder)?;
            Some(args.detector.config(embedder)?)
        }
    };
    let make_gate = || -> Option<Box<dyn ilc_eval::Gate>> {
        match args.gate {
            GateKind::None => None,
            GateKind::DropAll => Some(Box::new(ilc_eval::DropEveryInterruption)),
            GateKind::Detector => args
                .detector
                .gate(embedder)
                .ok()
                .map(|g| Box::new(g) as Box<dyn ilc_eval::Gate>),
        }
    };
    let bare = loaded.model.bare_physics_realtime_factor(1.0)?;
    let bound = bare * threads as f64;
    // Simulated milliseconds so far, for the live throughput figure.
    let simulated_ms = std::sync::atomic::AtomicU64::new(0);
    let on_episode = |seconds: f64| {
        let ms = simulated_ms
            .fetch_add((seconds * 1e3) as u64, std::sync::atomic::Ordering::Relaxed)
            as f64
            + seconds * 1e3;
        bar.inc(1);
        bar.set_message(format!(
            "{:.1} sim-s/s, bare physics bound {bound:.0}",
            ms / 1e3 / started.elapsed().as_secs_f64()
        ));
    };
    let ilc_eval::grid::GridRun { cells, falls } =
        run_grid(&stack, &config, threads, &make_gate, &on_episode)?;
    bar.finish();
    let wall = started.elapsed().as_secs_f64();
    let simulated = cells.iter().map(|c| c.simulated_ms).sum::<u64>() as f64 / 1e3;
    let realtime_factor = simulated / wall;
    let report = serde_json::json!({
        "cells": cells,
        "falls": falls,
        "config": config,
        "policy": policy_config.provenance,
        "behavior": behavior.config.provenance,
        "transformer_weights": args.stack.transformer_weights,
        "embedder": embedder.model_id(),
        "code_version": code_version(),
        "threads": threads,
        "lanes": stack.lanes,
        "gate": match detector {
            Some((c, threshold)) => serde_json::json!({ "detector": args.detector.detector.display().to_string(), "threshold": threshold, "release_ticks": args.detector.release_ticks, "detour": args.detector.detour, "gentle_acceleration": args.detector.gentle_acceleration, "gentle_deceleration": args.detector.gentle_deceleration.map(|d| d.to_string()), "monitor_threshold": args.detector.monitor_threshold, "monitor_first_instruction": args.detector.monitor_first_instruction, "provenance": c.provenance }),
            None if args.gate == GateKind::DropAll => serde_json::json!("drop-all"),
            None => serde_json::Value::Null,
        },
        "wall_seconds": wall,
        "episodes_per_second": cells.iter().map(|c| c.episodes).sum::<usize>() as f64 / wall,
        "simulated_seconds_per_wall_second": realtime_factor,
        "bare_physics_bound_per_wall_second": bound,
    });
    write_atomically(&json, &serde_json::to_string_pretty(&report)?)?;
    if let Some(dir) = &args.plot {
        plot_cells(dir, &cells)?;
    }
    for c in &cells {
        println!(
            "{:?} f={} n={} failures {}/{} = {:.2}% [{:.2}, {:.2}]",
            c.distribution,
            frequency_label(c.frequency),
            c.interruptions,
            c.failures,
            c.episodes,
            c.failure_pct,
            c.ci_low_pct,
            c.ci_high_pct
        );
    }
    println!(
        "{wall:.0} s wall; {realtime_factor:.1} simulated s per wall s against a bare-physics bound of {bound:.0} ({bare:.0} per thread x {threads}: the stack costs {:.1}x the physics); results in {}",
        bound / realtime_factor,
        json.display()
    );
    Ok(())
}

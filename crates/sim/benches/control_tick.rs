//! One 50 Hz control tick of `CassieSim` (40 PD-controlled physics steps plus state extraction)
//! against the bare cost of 40 `mj_step` calls on the same model; and throughput in simulated
//! seconds per wall second on one thread and on all cores.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};
use mujoco_rs::prelude::MjData;

fn tick_overhead(c: &mut Criterion) {
    let model = CassieModel::embedded().expect("embedded model compiles");
    let config = SimConfig::nominal();
    let substeps = config.substeps().expect("valid rates");
    let neutral = model.neutral_motor_positions();

    let mut group = c.benchmark_group("control_tick");
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("cassie_sim_tick", |b| {
        let mut sim = CassieSim::new(&model, config.clone()).expect("sim");
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for k in 0..iters {
                if k % 25 == 0 {
                    sim.reset(k).expect("reset");
                }
                let start = Instant::now();
                black_box(sim.step(black_box(&neutral)).expect("step"));
                total += start.elapsed();
            }
            total
        });
    });
    group.bench_function("bare_mj_step_x40", |b| {
        let mut data = MjData::new(Box::new(model.mujoco().clone()));
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for k in 0..iters {
                if k % 25 == 0 {
                    data.reset_keyframe(0).expect("keyframe");
                }
                let start = Instant::now();
                for _ in 0..substeps {
                    data.step();
                }
                black_box(data.qpos());
                total += start.elapsed();
            }
            total
        });
    });
    group.finish();
}

/// Simulated seconds per wall second with 1 thread and with every core, neutral setpoints.
fn throughput(c: &mut Criterion) {
    let model = CassieModel::embedded().expect("embedded model compiles");
    let neutral = model.neutral_motor_positions();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut group = c.benchmark_group("throughput_1s_simulated");
    group.sample_size(10);
    for threads in [1, cores] {
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                std::thread::scope(|scope| {
                    for t in 0..threads {
                        let model = &model;
                        scope.spawn(move || {
                            let mut sim = CassieSim::new(model, SimConfig::nominal()).expect("sim");
                            sim.reset(t as u64).expect("reset");
                            for _ in 0..50 {
                                if sim.step(&neutral).is_err() {
                                    sim.reset(t as u64).expect("reset");
                                }
                            }
                        });
                    }
                });
            });
        });
    }
    group.finish();
}

criterion_group!(benches, tick_overhead, throughput);
criterion_main!(benches);

//! Demonstrations with the shipped policy: equal categories, labels that follow the
//! oracle, a footstep count that follows the touchdowns and a clock since the instruction,
//! reproducibility, and a save/load round trip that detects inconsistent files.

use ilc_behavior::demonstrations::{
    Dataset, DemoEntry, InstructionDraw, STATE_DIM, generate, instruction_of,
};
use ilc_behavior::grammar::Category;
use ilc_sim::{CassieModel, SimConfig};

/// The shipped locomotion policy.
fn shipped_policy() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/policy")
}

#[test]
fn demonstrations_are_balanced_labelled_and_reproducible() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let dir = std::env::temp_dir().join(format!("ilc-demos-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sim = SimConfig {
        physics_rate_hz: 1000.0,
        ..SimConfig::default()
    };
    let by_oracle = |numbers: &[usize], threads| {
        generate(
            &model,
            &sim,
            &shipped_policy(),
            None,
            numbers,
            11,
            InstructionDraw::Grammar,
            threads,
            &|| {},
        )
    };
    let numbers: Vec<usize> = (0..6).collect();
    let a = by_oracle(&numbers, 2)?;
    let b = by_oracle(&numbers, 1)?;
    assert_eq!(a.states, b.states, "same seed, any thread count, same data");
    assert_eq!(a.targets, b.targets);
    let later = by_oracle(&[5, 2], 1)?;
    let joined = Dataset::concat(vec![
        a.subset(|d| d.category == Category::Primitive),
        later.clone(),
    ])?;
    let ticks = |d: &Dataset, e: &DemoEntry| {
        (
            d.targets[e.offset * 4..(e.offset + e.length) * 4].to_vec(),
            d.states[e.offset * STATE_DIM..(e.offset + e.length) * STATE_DIM].to_vec(),
        )
    };
    assert_eq!(joined.index.demos.len(), 4);
    for (demo, k) in joined.index.demos.iter().zip([0, 3, 5, 2]) {
        let original = &a.index.demos[k];
        assert_eq!(
            (&demo.instruction, demo.seed),
            (&original.instruction, original.seed),
            "demonstration {k} is the same in any run of the seed"
        );
        assert_eq!(
            ticks(&joined, demo),
            ticks(&a, original),
            "demonstration {k}"
        );
    }
    let mut other_policy = later;
    other_policy.index.policy.push_str(" (another)");
    assert!(Dataset::concat(vec![a.clone(), other_policy]).is_err());
    assert!(Dataset::concat(vec![]).is_err());
    let per_category = |c: Category| a.index.demos.iter().filter(|d| d.category == c).count();
    assert_eq!(
        [
            per_category(Category::Primitive),
            per_category(Category::Constrained),
            per_category(Category::Composition)
        ],
        [2, 2, 2]
    );
    let recorded: Vec<_> = a.index.demos.iter().filter(|d| d.length > 0).collect();
    assert!(
        recorded.len() >= 4,
        "the shipped policy survives the 2 s warm-up"
    );
    for demo in recorded {
        let program = ilc_behavior::parse(&demo.instruction)?;
        let first = &a.targets[demo.offset * 4..demo.offset * 4 + 4];
        assert_eq!(
            &first[..3],
            &program.segments[0].classes,
            "{}",
            demo.instruction
        );
        assert_eq!(first[3], 0, "the stop flag starts off");
        let column = |c: usize| -> Vec<f32> {
            (0..demo.length)
                .map(|t| a.states[(demo.offset + t) * STATE_DIM + c])
                .collect()
        };
        let footsteps = column(STATE_DIM - 2);
        let seconds = column(STATE_DIM - 1);
        assert!(
            seconds
                .iter()
                .enumerate()
                .all(|(t, &s)| (s - t as f32 / 50.0).abs() < 1e-6),
            "the clock counts seconds since the instruction"
        );
        assert_eq!(footsteps[0], 0.0, "no footsteps at the instruction");
        assert!(
            footsteps
                .windows(2)
                .all(|w| w[1] == w[0] || w[1] == w[0] + 1.0),
            "the footstep count rises by touchdowns: {footsteps:?}"
        );
        if demo.length >= 100 {
            assert!(
                footsteps[demo.length - 1] >= 2.0,
                "a robot that walks 2 s makes footsteps: {}",
                demo.instruction
            );
        }
        let last = &a.targets[(demo.offset + demo.length - 1) * 4..(demo.offset + demo.length) * 4];
        if program.is_finite() && !demo.fell {
            assert_eq!(
                last,
                &[1, 1, 1, 1],
                "a finished program ends stepping in place with the stop flag"
            );
        }
    }
    assert_eq!(a.states.len(), a.targets.len() / 4 * STATE_DIM);

    a.save(&dir.join("data"))?;
    let loaded = Dataset::load(&dir.join("data"))?;
    assert_eq!(loaded.states, a.states);
    std::fs::write(dir.join("data/targets.bin"), [0u8; 3])?;
    assert!(
        Dataset::load(&dir.join("data")).is_err(),
        "inconsistent files are detected"
    );
    Ok(())
}

#[test]
fn a_parallel_draw_demonstrates_parallel_compositions_with_both_targets() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let sim = SimConfig {
        physics_rate_hz: 1000.0,
        ..SimConfig::default()
    };
    let numbers = [0, 1, 2];
    let data = generate(
        &model,
        &sim,
        &shipped_policy(),
        None,
        &numbers,
        11,
        InstructionDraw::Parallel,
        2,
        &|| {},
    )?;
    for (demo, k) in data.index.demos.iter().zip(numbers) {
        assert_eq!(
            demo.instruction,
            instruction_of(k, 11, InstructionDraw::Parallel)
        );
        assert!(demo.instruction.contains(" while "), "{}", demo.instruction);
        assert_eq!(demo.category, Category::Composition);
        if demo.length > 0 {
            let first = &data.targets[demo.offset * 4..demo.offset * 4 + 4];
            let zero = 1;
            assert!(
                first[0] != zero || first[1] != zero,
                "a translation: {first:?}"
            );
            assert_ne!(first[2], zero, "and a turn: {first:?}");
        }
    }
    assert_ne!(
        instruction_of(2, 11, InstructionDraw::Parallel),
        instruction_of(2, 11, InstructionDraw::Grammar)
    );
    for k in 0..20 {
        let free = instruction_of(k, 11, InstructionDraw::UnconstrainedParallel);
        assert!(
            free.contains(" while ") && !free.contains(" for "),
            "{free}"
        );
    }
    Ok(())
}

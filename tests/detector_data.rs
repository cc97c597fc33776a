//! The detector's dataset generation on the shipped stack is resumable: chunks saved by one run
//! are loaded by the next, which gives the same examples as a fresh generation, and a folder
//! made by another run is refused.

use std::path::Path;

use ilc::stack::{DEFAULT_BEHAVIOR, DEFAULT_POLICY, LoadedStack};
use ilc_eval::Distribution;
use ilc_interrupt::dataset::{DatasetError, generate, generate_resumable};

#[test]
fn generation_resumes_from_saved_chunks() -> anyhow::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = LoadedStack::load(
        &root.join(DEFAULT_POLICY),
        &root.join(DEFAULT_BEHAVIOR),
        None,
    )?;
    let stack = loaded.stack(4);
    let dir = std::env::temp_dir().join(format!("ilc-dataset-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |episodes, id: &str| {
        generate_resumable(
            &stack,
            Distribution::Adversarial,
            episodes,
            9,
            2,
            &dir,
            1,
            id,
            &|| {},
        )
    };
    let first = run(1, "test stack")?;
    assert!(dir.join("adversarial_000000_000001.json").exists());
    // The second run loads episode 0 and generates only episode 1.
    let resumed = run(2, "test stack")?;
    let fresh = generate(&stack, Distribution::Adversarial, 0..2, 9, 1, &|| {})?;
    assert_eq!(resumed, fresh, "chunks concatenate to one whole generation");
    assert!(resumed.starts_with(&first));
    assert!(!first.is_empty());
    assert!(matches!(
        run(2, "another stack"),
        Err(DatasetError::StaleChunks { .. })
    ));
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

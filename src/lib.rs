//! Helpers shared by the example binaries in `examples/` (output folders, JSON, plots), so no
//! example copies another's code. The libraries proper live in `crates/`.

pub mod live;
pub mod plot;
pub mod render;
pub mod stack;

/// The configuration of type `T` read from the JSON file at `path` (absent fields keep their
/// defaults when `T` says so), or `T::default()` without a path. `what` names the config in
/// the error message.
///
/// # Errors
/// An unreadable file or JSON that does not parse as `T`, naming the file.
pub fn config_or_default<T: serde::de::DeserializeOwned + Default>(
    path: Option<&std::path::Path>,
    what: &str,
) -> anyhow::Result<T> {
    use anyhow::Context;
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {} as {what}", path.display()))
}

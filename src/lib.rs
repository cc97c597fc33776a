//! Helpers shared by the example binaries in `examples/` (output folders, JSON, plots), so no
//! example copies another's code. The libraries proper live in `crates/`.

pub mod live;
pub mod plot;
pub mod render;
pub mod stack;

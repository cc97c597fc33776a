//! Helpers shared by the integration tests (and, by path, the bench).

pub mod tiny_mistral;

//! The command language (primitives, constrained primitives, compositions), its parser and oracle,
//! annotated demonstrations, and the behavior transformer that turns a language embedding and the
//! state history since the command into the velocity command at 50 Hz. Filled by the behavior issue.

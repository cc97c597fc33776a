//! The interruption evaluation protocol: episodes with random or adversarial interruptions at
//! frequency f for n times over the paper's grid, in parallel, with JSON results and heatmaps.
//! Filled by the interruption-protocol issue.

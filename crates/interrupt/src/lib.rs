//! The learned detector of unstable interruptions and the mitigation strategy that defers a risky
//! command until switching is predicted safe. Filled by the detector issue.

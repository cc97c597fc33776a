//! The locomotion control policy: a GRU network that maps Cassie's proprioceptive state, a
//! periodic clock and a velocity command (x, y, turn-rate) to 10 PD setpoints at 50 Hz, and its
//! recurrent-PPO training. Filled by the locomotion-policy issue.

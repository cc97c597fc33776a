//! Forward kinematics from the encoders against the simulation's own foot positions.

use ilc_sim::encoder_kinematics::EncoderKinematics;
use ilc_sim::math::{mat_t_vec, quat_to_matrix};
use ilc_sim::{CassieModel, CassieSim, RobotSim, SimConfig};

/// Over half a second of swinging hip setpoints (the springs deflect, the pelvis pitches and rolls), the
/// feet computed from the true joint angles alone sit where the simulation has them, relative
/// to the pelvis and in its frame, to 1 mm; with the passive (shin and tarsus) angles left at
/// zero, they do not.
#[test]
fn encoder_kinematics_put_the_feet_where_the_simulation_has_them() -> Result<(), ilc_sim::SimError>
{
    let model = CassieModel::embedded()?;
    let mut sim = CassieSim::new(&model, SimConfig::nominal())?;
    sim.reset(0)?;
    let neutral = model.neutral_motor_positions();
    let mut kinematics = EncoderKinematics::new(&model);
    let mut worst = 0.0f64;
    let mut worst_rigid = 0.0f64;
    for tick in 0..25 {
        let swing = 0.05 * (tick as f64 * 0.5).sin();
        let mut targets = neutral;
        targets[2] += swing;
        targets[7] -= swing;
        let state = sim.step(&targets)?.clone();
        let rotation = quat_to_matrix(state.pelvis_orientation);
        let feet =
            kinematics.feet_in_pelvis_frame(&state.motor_positions, &state.passive_positions);
        let rigid = kinematics.feet_in_pelvis_frame(&state.motor_positions, &[0.0; 4]);
        for side in 0..2 {
            let offset: [f64; 3] = std::array::from_fn(|k| {
                state.foot_position_world[side][k] - state.pelvis_position_world[k]
            });
            let expected = mat_t_vec(&rotation, offset);
            for k in 0..3 {
                worst = worst.max((feet[side][k] - expected[k]).abs());
                worst_rigid = worst_rigid.max((rigid[side][k] - expected[k]).abs());
            }
        }
    }
    assert!(worst < 1e-3, "largest foot position error {worst} m");
    assert!(
        worst_rigid > 1e-3,
        "passive joints at zero: largest error {worst_rigid} m"
    );
    Ok(())
}

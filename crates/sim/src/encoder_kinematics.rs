//! Forward kinematics from joint encoders alone, as a robot computes it on board: where each foot
//! is relative to the pelvis for given motor and passive joint angles, through the model's own
//! serial chain (hip roll, yaw, pitch, knee, shin spring, tarsus, foot), springs' deflection
//! included.

use mujoco_rs::prelude::{MjData, MjModel};

use crate::constants::{NUM_MOTORS, NUM_PASSIVE};
use crate::{CassieIds, CassieModel};

/// A scratch MuJoCo data for forward kinematics with the pelvis held at the origin.
pub struct EncoderKinematics {
    data: MjData<Box<MjModel>>,
    ids: CassieIds,
}

impl EncoderKinematics {
    /// Kinematics of `model` (nominal geometry: randomisation changes masses, not lengths).
    pub fn new(model: &CassieModel) -> Self {
        let mut data = MjData::new(Box::new(model.model.clone()));
        let pelvis = model.ids.pelvis_qpos;
        data.qpos_mut()[pelvis..pelvis + 7].copy_from_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        Self {
            data,
            ids: model.ids.clone(),
        }
    }

    /// Centre of each foot (left, right; m) relative to the pelvis, in the pelvis frame.
    pub fn feet_in_pelvis_frame(
        &mut self,
        motor_positions: &[f64; NUM_MOTORS],
        passive_positions: &[f64; NUM_PASSIVE],
    ) -> [[f64; 3]; 2] {
        let qpos = self.data.qpos_mut();
        for (&address, &angle) in self.ids.motor_qpos.iter().zip(motor_positions) {
            qpos[address] = angle;
        }
        for (&address, &angle) in self.ids.passive_qpos.iter().zip(passive_positions) {
            qpos[address] = angle;
        }
        self.data.kinematics();
        let positions = self.data.geom_xpos();
        self.ids.foot_geoms.map(|g| positions[g])
    }
}

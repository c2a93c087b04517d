//! Hand-built snapshots for unit tests of rewards and observations.

use super::{BaseState, ContactForces, KeyLinks, NUM_JOINTS, Pose, Snapshot};
use physhsi_math::{Quat, Vec3};

/// A robot standing still at the origin (pelvis 0.8 m up, facing +x), every joint at zero,
/// no actions, no torques, no objects. Tests change the fields they are about.
pub fn resting_snapshot() -> Snapshot {
    let pelvis = Vec3::new(0.0, 0.0, 0.8);
    let at = |dx: f32, dy: f32, dz: f32| Pose::new(pelvis + Vec3::new(dx, dy, dz), Quat::identity());
    Snapshot {
        step: 0,
        stage: 0,
        task_state: Vec::new(),
        dt: 0.02,
        base: BaseState::at_rest(pelvis, Quat::identity()),
        q: [0.0; NUM_JOINTS],
        qd: [0.0; NUM_JOINTS],
        qd_prev: [0.0; NUM_JOINTS],
        tau: [0.0; NUM_JOINTS],
        tau_raw: [0.0; NUM_JOINTS],
        q_default: [0.0; NUM_JOINTS],
        action: [0.0; NUM_JOINTS],
        prev_action: [0.0; NUM_JOINTS],
        prev_prev_action: [0.0; NUM_JOINTS],
        links: KeyLinks {
            left_palm: at(0.2, 0.2, 0.1),
            right_palm: at(0.2, -0.2, 0.1),
            left_foot: at(0.0, 0.12, -0.7),
            right_foot: at(0.0, -0.12, -0.7),
            head: at(0.0, 0.0, 0.45),
            pelvis_contact: at(0.0, 0.0, -0.15),
            camera: at(0.08, 0.0, 0.4),
            torso: at(0.0, 0.0, 0.05),
        },
        contacts: ContactForces::default(),
        objects: Vec::new(),
        reference: None,
    }
}

//! The G1's motor slots (the Unitree SDK's `G1JointIndex` order) against the project's joint
//! order ([`physhsi_assets::G1_JOINT_NAMES`]).
//!
//! Both orders are the URDF's depth-first order for the 29-DoF G1 in PR ankle mode, so the map
//! is the identity on slots 0–28; slots 29–34 are unused on this robot and commanded disabled.
//! The map is still built by name, so a model with another joint order maps correctly or fails
//! loudly.

use crate::msg::MOTOR_SLOTS;
use physhsi_assets::joints::{G1_JOINT_NAMES, NUM_JOINTS};

/// The SDK's motor slot names for the 29-DoF G1 (PR mode), by slot.
pub const G1_MOTOR_SLOTS: [&str; NUM_JOINTS] = [
    "LeftHipPitch",
    "LeftHipRoll",
    "LeftHipYaw",
    "LeftKnee",
    "LeftAnklePitch",
    "LeftAnkleRoll",
    "RightHipPitch",
    "RightHipRoll",
    "RightHipYaw",
    "RightKnee",
    "RightAnklePitch",
    "RightAnkleRoll",
    "WaistYaw",
    "WaistRoll",
    "WaistPitch",
    "LeftShoulderPitch",
    "LeftShoulderRoll",
    "LeftShoulderYaw",
    "LeftElbow",
    "LeftWristRoll",
    "LeftWristPitch",
    "LeftWristYaw",
    "RightShoulderPitch",
    "RightShoulderRoll",
    "RightShoulderYaw",
    "RightElbow",
    "RightWristRoll",
    "RightWristPitch",
    "RightWristYaw",
];

/// `LeftHipPitch` → `left_hip_pitch_joint`.
fn urdf_name(slot: &str) -> String {
    let mut out = String::new();
    for (i, c) in slot.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out + "_joint"
}

/// Which motor slot drives each joint of a joint order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MotorMap {
    slot_of_joint: [usize; NUM_JOINTS],
}

/// A joint name that no motor slot drives.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("joint `{0}` has no motor slot on the G1 (slots: LeftHipPitch … RightWristYaw)")]
pub struct UnknownJoint(pub String);

impl MotorMap {
    /// The map for joints named `joints` (in the project's order: [`MotorMap::g1`]).
    pub fn for_joints(joints: &[&str; NUM_JOINTS]) -> Result<Self, UnknownJoint> {
        let mut slot_of_joint = [0; NUM_JOINTS];
        for (j, name) in joints.iter().enumerate() {
            slot_of_joint[j] = G1_MOTOR_SLOTS
                .iter()
                .position(|s| urdf_name(s) == *name)
                .ok_or_else(|| UnknownJoint(name.to_string()))?;
        }
        Ok(Self { slot_of_joint })
    }

    /// The map of the project's joint order.
    pub fn g1() -> Self {
        Self::for_joints(&G1_JOINT_NAMES).expect("every G1 joint has a motor slot")
    }

    /// The motor slot of joint `j`.
    pub fn slot(&self, joint: usize) -> usize {
        self.slot_of_joint[joint]
    }

    /// Per-joint values read from per-slot values.
    pub fn joints_from_slots<T: Copy + Default>(&self, slots: &[T; MOTOR_SLOTS]) -> [T; NUM_JOINTS] {
        std::array::from_fn(|j| slots[self.slot_of_joint[j]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sdk_slots_are_the_project_joint_order() {
        let map = MotorMap::g1();
        for (j, name) in G1_JOINT_NAMES.iter().enumerate() {
            assert_eq!(map.slot(j), j, "{name}");
        }
        assert_eq!(urdf_name("RightAnkleRoll"), "right_ankle_roll_joint");
    }

    #[test]
    fn a_permuted_order_maps_by_name_and_an_unknown_joint_is_refused() {
        let mut names = G1_JOINT_NAMES;
        names.swap(0, 28);
        let map = MotorMap::for_joints(&names).unwrap();
        assert_eq!((map.slot(0), map.slot(28)), (28, 0));
        let slots: [usize; MOTOR_SLOTS] = std::array::from_fn(|i| i);
        assert_eq!(map.joints_from_slots(&slots)[0], 28);
        names[3] = "tail_joint";
        assert_eq!(MotorMap::for_joints(&names), Err(UnknownJoint("tail_joint".into())));
    }
}

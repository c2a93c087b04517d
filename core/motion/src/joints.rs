//! The release data's body list and the check that a clip's joints are in the project's order
//! (the order itself, [`NUM_JOINTS`] and the `joint_id.txt` reader live in
//! [`physhsi_assets::joints`]).

pub use physhsi_assets::joints::{G1_JOINT_NAMES, NUM_JOINTS, g1_joint_names};

/// The bodies of the release's `link_position` key, in its order: the five end effectors the
/// discriminator sees, then the pelvis itself (always zero offset).
pub const DATA_BODY_NAMES: [&str; 6] = [
    "left_palm_link",
    "right_palm_link",
    "left_ankle_pitch_link",
    "right_ankle_pitch_link",
    "mid360_link",
    "pelvis",
];

/// Number of end effectors in the discriminator features (the first five data bodies).
pub const NUM_END_EFFECTORS: usize = 5;

/// Checks that `found` is exactly `expected` (same names, same order); the error names the first
/// difference.
pub fn check_joint_order(found: &[String], expected: &[String]) -> Result<(), String> {
    if found.len() != expected.len() {
        return Err(format!("{} joints, expected {}", found.len(), expected.len()));
    }
    match found.iter().zip(expected).position(|(a, b)| a != b) {
        Some(i) => Err(format!("joint {i} is {:?}, expected {:?}", found[i], expected[i])),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_check_names_the_first_difference() {
        let a = vec!["x".to_owned(), "y".to_owned()];
        let b = vec!["x".to_owned(), "z".to_owned()];
        assert!(check_joint_order(&a, &a).is_ok());
        let e = check_joint_order(&a, &b).unwrap_err();
        assert!(e.contains("joint 1") && e.contains("\"y\""), "{e}");
    }
}

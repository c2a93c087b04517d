//! PD gains and default poses of the release (spec `official_implementation.md` §1.2).

/// `(substring, kp N·m/rad, kd N·m·s/rad)`; a joint takes the last key its name contains.
pub(crate) const GAIN_TABLE: [(&str, f32, f32); 11] = [
    ("hip_yaw", 150.0, 2.0),
    ("hip_roll", 150.0, 2.0),
    ("hip_pitch", 150.0, 2.0),
    ("knee", 300.0, 4.0),
    ("ankle", 40.0, 1.0),
    ("waist_yaw", 300.0, 4.0),
    ("waist_roll", 300.0, 4.0),
    ("waist_pitch", 300.0, 4.0),
    ("shoulder", 200.0, 3.0),
    ("elbow", 100.0, 1.0),
    ("wrist", 20.0, 0.5),
];

/// kp and kd of a joint by the release's substring rule, `None` if no key matches.
pub(crate) fn gains_for(joint: &str) -> Option<(f32, f32)> {
    GAIN_TABLE.iter().rfind(|(key, _, _)| joint.contains(key)).map(|&(_, kp, kd)| (kp, kd))
}

/// The standing default pose (carrybox, sitdown, liedown, styleloco), by joint name.
pub(crate) fn standing_default(joint: &str) -> f32 {
    let left = joint.starts_with("left");
    match joint.trim_start_matches("left_").trim_start_matches("right_") {
        "hip_pitch_joint" => -0.1,
        "knee_joint" => 0.3,
        "ankle_pitch_joint" => -0.2,
        "shoulder_roll_joint" => {
            if left {
                0.1
            } else {
                -0.1
            }
        }
        "elbow_joint" => 1.2,
        _ => 0.0,
    }
}

/// The standup task's seated default pose, by joint name (the code's values: right hip roll −0.2,
/// where the paper's table has a typo naming it right hip yaw).
pub(crate) fn seated_default(joint: &str) -> f32 {
    let side = if joint.starts_with("left") { 1.0 } else { -1.0 };
    match joint.trim_start_matches("left_").trim_start_matches("right_") {
        "hip_pitch_joint" => -1.2,
        "hip_roll_joint" => 0.2 * side,
        "knee_joint" => 1.2,
        "waist_pitch_joint" => 0.6,
        "shoulder_pitch_joint" => 0.2,
        "shoulder_roll_joint" => 0.8 * side,
        "shoulder_yaw_joint" => -0.7 * side,
        "elbow_joint" => -0.3,
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_follow_the_release_table() {
        assert_eq!(gains_for("left_hip_pitch_joint"), Some((150.0, 2.0)));
        assert_eq!(gains_for("right_knee_joint"), Some((300.0, 4.0)));
        assert_eq!(gains_for("left_ankle_roll_joint"), Some((40.0, 1.0)));
        assert_eq!(gains_for("waist_pitch_joint"), Some((300.0, 4.0)));
        assert_eq!(gains_for("right_shoulder_yaw_joint"), Some((200.0, 3.0)));
        assert_eq!(gains_for("left_elbow_joint"), Some((100.0, 1.0)));
        assert_eq!(gains_for("right_wrist_pitch_joint"), Some((20.0, 0.5)));
        assert_eq!(gains_for("neck_joint"), None);
    }

    #[test]
    fn default_poses_match_the_spec() {
        assert_eq!(standing_default("left_shoulder_roll_joint"), 0.1);
        assert_eq!(standing_default("right_shoulder_roll_joint"), -0.1);
        assert_eq!(standing_default("right_ankle_pitch_joint"), -0.2);
        assert_eq!(standing_default("waist_yaw_joint"), 0.0);
        assert_eq!(seated_default("right_hip_roll_joint"), -0.2);
        assert_eq!(seated_default("right_hip_yaw_joint"), 0.0);
        assert_eq!(seated_default("left_shoulder_yaw_joint"), -0.7);
        assert_eq!(seated_default("right_shoulder_yaw_joint"), 0.7);
        assert_eq!(seated_default("waist_pitch_joint"), 0.6);
    }
}

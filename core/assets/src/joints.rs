//! The G1's 29 joint names in the project's one joint order (`config/joint_id.txt`, the URDF
//! depth-first order, the Unitree SDK motor order) and the one parser of `joint_id.txt`, which
//! the simulator, the motion data and the task API all use.

/// Number of actuated joints of the 29-DoF G1.
pub const NUM_JOINTS: usize = 29;

/// The joint order of the released data and of every vector in the project.
pub const G1_JOINT_NAMES: [&str; NUM_JOINTS] = [
    "left_hip_pitch_joint",
    "left_hip_roll_joint",
    "left_hip_yaw_joint",
    "left_knee_joint",
    "left_ankle_pitch_joint",
    "left_ankle_roll_joint",
    "right_hip_pitch_joint",
    "right_hip_roll_joint",
    "right_hip_yaw_joint",
    "right_knee_joint",
    "right_ankle_pitch_joint",
    "right_ankle_roll_joint",
    "waist_yaw_joint",
    "waist_roll_joint",
    "waist_pitch_joint",
    "left_shoulder_pitch_joint",
    "left_shoulder_roll_joint",
    "left_shoulder_yaw_joint",
    "left_elbow_joint",
    "left_wrist_roll_joint",
    "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint",
    "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint",
    "right_elbow_joint",
    "right_wrist_roll_joint",
    "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
];

/// The G1 joint order as owned strings.
pub fn g1_joint_names() -> Vec<String> {
    G1_JOINT_NAMES.iter().map(|s| (*s).to_owned()).collect()
}

/// Parses the text of a `joint_id.txt` file; the error is (1-based line, reason).
pub fn parse_joint_ids(text: &str) -> Result<Vec<String>, (usize, String)> {
    let mut names = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        let mut parts = t.split_whitespace();
        let (Some(idx), Some(name), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err((line_no, format!("expected `<index> <joint name>`, found {t:?}")));
        };
        match idx.parse::<usize>() {
            Ok(k) if k == names.len() => names.push(name.to_owned()),
            _ => return Err((line_no, format!("expected index {}, found {idx:?}", names.len()))),
        }
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_id_file_matches_the_built_in_order() {
        let assets = crate::assets_or_skip!();
        let text = std::fs::read_to_string(assets.joint_id_file()).expect("joint_id.txt is readable");
        let names = parse_joint_ids(&text).expect("joint_id.txt parses");
        assert_eq!(names, g1_joint_names());
    }

    #[test]
    fn parse_rejects_skipped_indices_and_names_the_line() {
        let err = parse_joint_ids("0 a\n2 b\n").unwrap_err();
        assert_eq!(err.0, 2);
        assert!(err.1.contains("expected index 1"), "{}", err.1);
    }
}

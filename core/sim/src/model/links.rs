//! Named frames and contact bodies of the G1, by URDF link name.

/// A named frame of the G1 whose world pose the tasks read (end effectors, sensors, references).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Link {
    /// `pelvis`: the base frame.
    Pelvis,
    /// `pelvis_contact_link`: pelvis + (0, 0, −0.15), the sitting reference point.
    PelvisContact,
    /// `torso_link`.
    Torso,
    /// `mid360_link`: the head LiDAR, the "head" end effector.
    Mid360,
    /// `d455_link`: the head camera (optical frame).
    D455,
    /// `left_palm_link`: left hand end effector and carry reference.
    LeftPalm,
    /// `right_palm_link`.
    RightPalm,
    /// `left_rubber_hand`: the left hand-contact body.
    LeftRubberHand,
    /// `right_rubber_hand`.
    RightRubberHand,
    /// `left_ankle_pitch_link`: the release's "foot" for bookkeeping.
    LeftAnklePitch,
    /// `right_ankle_pitch_link`.
    RightAnklePitch,
    /// `left_ankle_roll_link`: carries the left sole.
    LeftAnkleRoll,
    /// `right_ankle_roll_link`.
    RightAnkleRoll,
    /// `left_hip_yaw_link` (carrybox termination checks its height).
    LeftHipYaw,
    /// `right_hip_yaw_link`.
    RightHipYaw,
}

impl Link {
    /// Every named link, in declaration order.
    pub const ALL: [Link; 15] = [
        Link::Pelvis,
        Link::PelvisContact,
        Link::Torso,
        Link::Mid360,
        Link::D455,
        Link::LeftPalm,
        Link::RightPalm,
        Link::LeftRubberHand,
        Link::RightRubberHand,
        Link::LeftAnklePitch,
        Link::RightAnklePitch,
        Link::LeftAnkleRoll,
        Link::RightAnkleRoll,
        Link::LeftHipYaw,
        Link::RightHipYaw,
    ];

    /// The URDF link name.
    pub fn urdf_name(self) -> &'static str {
        match self {
            Link::Pelvis => "pelvis",
            Link::PelvisContact => "pelvis_contact_link",
            Link::Torso => "torso_link",
            Link::Mid360 => "mid360_link",
            Link::D455 => "d455_link",
            Link::LeftPalm => "left_palm_link",
            Link::RightPalm => "right_palm_link",
            Link::LeftRubberHand => "left_rubber_hand",
            Link::RightRubberHand => "right_rubber_hand",
            Link::LeftAnklePitch => "left_ankle_pitch_link",
            Link::RightAnklePitch => "right_ankle_pitch_link",
            Link::LeftAnkleRoll => "left_ankle_roll_link",
            Link::RightAnkleRoll => "right_ankle_roll_link",
            Link::LeftHipYaw => "left_hip_yaw_link",
            Link::RightHipYaw => "right_hip_yaw_link",
        }
    }
}

/// A part of the robot that carries colliders; contact forces are reported per body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Body {
    /// The pelvis contour (what the robot sits on).
    Pelvis,
    /// The torso.
    Torso,
    /// Left thigh (`left_hip_yaw_link`).
    LeftThigh,
    /// Right thigh.
    RightThigh,
    /// Left shin (`left_knee_link`).
    LeftShin,
    /// Right shin.
    RightShin,
    /// Left foot (`left_ankle_roll_link`).
    LeftFoot,
    /// Right foot.
    RightFoot,
    /// Left upper arm (`left_shoulder_yaw_link`).
    LeftUpperArm,
    /// Right upper arm.
    RightUpperArm,
    /// Left forearm (`left_elbow_link`).
    LeftForearm,
    /// Right forearm.
    RightForearm,
    /// Left hand (`left_rubber_hand`).
    LeftHand,
    /// Right hand.
    RightHand,
}

impl Body {
    /// Every contact body, in declaration order.
    pub const ALL: [Body; 14] = [
        Body::Pelvis,
        Body::Torso,
        Body::LeftThigh,
        Body::RightThigh,
        Body::LeftShin,
        Body::RightShin,
        Body::LeftFoot,
        Body::RightFoot,
        Body::LeftUpperArm,
        Body::RightUpperArm,
        Body::LeftForearm,
        Body::RightForearm,
        Body::LeftHand,
        Body::RightHand,
    ];

    /// How the link's collision mesh becomes a box: the oriented bounding box for the thighs
    /// (their mesh runs diagonally through the link frame, so the axis-aligned box is ~0.2 m
    /// deep and lifts a seated robot off the seat) and the pelvis contour (same seated share,
    /// smaller drift, `docs/simulation.md`); the link-frame AABB for the rest (exact for the
    /// flat sole).
    pub fn mesh_converter(self) -> rapier3d::prelude::MeshConverter {
        use rapier3d::prelude::MeshConverter;
        match self {
            Body::LeftThigh | Body::RightThigh | Body::Pelvis => MeshConverter::Obb,
            _ => MeshConverter::Aabb,
        }
    }

    /// The URDF link whose colliders make up this body.
    pub fn urdf_link(self) -> &'static str {
        match self {
            Body::Pelvis => "pelvis_contour_link",
            Body::Torso => "torso_link",
            Body::LeftThigh => "left_hip_yaw_link",
            Body::RightThigh => "right_hip_yaw_link",
            Body::LeftShin => "left_knee_link",
            Body::RightShin => "right_knee_link",
            Body::LeftFoot => "left_ankle_roll_link",
            Body::RightFoot => "right_ankle_roll_link",
            Body::LeftUpperArm => "left_shoulder_yaw_link",
            Body::RightUpperArm => "right_shoulder_yaw_link",
            Body::LeftForearm => "left_elbow_link",
            Body::RightForearm => "right_elbow_link",
            Body::LeftHand => "left_rubber_hand",
            Body::RightHand => "right_rubber_hand",
        }
    }
}

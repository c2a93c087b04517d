//! The G1's collision model: which links collide, with which primitive, and with whom.
//!
//! Every robot collider is a box. Mesh links get the axis-aligned bounding box of their collision
//! STL in the link frame (exact for the flat sole of the foot, which matters most), the thighs
//! their oriented bounding box ([`Body::mesh_converter`]); the knees keep
//! the two boxes of the URDF. Links whose contacts do not matter for the tasks (hip pitch/roll
//! housings, ankle-pitch spacers, shoulder pitch/roll, wrists, fingers, head) get none.
//!
//! Self-collision is limited to pairs that can really touch in the tasks, through rapier
//! interaction groups: left leg vs right leg, forearms/hands vs trunk and the other hand.
//! Overlapping neighbours (thigh vs pelvis, upper arm vs torso) never generate contacts, and
//! neither do hands vs thighs: the hand boxes touch the thighs in the standing default pose.

use super::links::Body;
use super::tree::Tree;
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::{Group, InteractionGroups, InteractionTestMode, MeshConverter};
use rapier3d_urdf::UrdfRobot;

/// The interaction groups of the robot's colliders and of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum CollisionGroup {
    /// Ground and scene objects: collide with every robot collider.
    Scene,
    /// Pelvis and torso.
    Trunk,
    /// Left thigh, shin and foot: collide with the scene and the right leg.
    LeftLeg,
    /// Right thigh, shin and foot.
    RightLeg,
    /// Upper arms: collide with the scene only.
    UpperArm,
    /// Left forearm and hand: collide with the scene, the trunk and the other hand.
    LeftHand,
    /// Right forearm and hand.
    RightHand,
}

impl CollisionGroup {
    fn bit(self) -> Group {
        match self {
            CollisionGroup::Scene => Group::GROUP_1,
            CollisionGroup::Trunk => Group::GROUP_2,
            CollisionGroup::LeftLeg => Group::GROUP_3,
            CollisionGroup::RightLeg => Group::GROUP_4,
            CollisionGroup::UpperArm => Group::GROUP_5,
            CollisionGroup::LeftHand => Group::GROUP_6,
            CollisionGroup::RightHand => Group::GROUP_7,
        }
    }

    /// The rapier interaction groups; with `self_collision` off every robot group sees the scene
    /// only.
    pub(crate) fn interaction(self, self_collision: bool) -> InteractionGroups {
        use CollisionGroup::*;
        let partners: &[CollisionGroup] = match self {
            Scene => &[Scene, Trunk, LeftLeg, RightLeg, UpperArm, LeftHand, RightHand],
            Trunk => &[Scene, LeftHand, RightHand],
            LeftLeg => &[Scene, RightLeg],
            RightLeg => &[Scene, LeftLeg],
            UpperArm => &[Scene],
            LeftHand => &[Scene, Trunk, RightHand],
            RightHand => &[Scene, Trunk, LeftHand],
        };
        let filter = partners
            .iter()
            .filter(|g| self_collision || **g == Scene || self == Scene)
            .fold(Group::empty(), |acc, g| acc | g.bit());
        InteractionGroups::new(self.bit(), filter, InteractionTestMode::And)
    }
}

/// The interaction group of a contact body.
pub(crate) fn group_of(body: Body) -> CollisionGroup {
    match body {
        Body::Pelvis | Body::Torso => CollisionGroup::Trunk,
        Body::LeftThigh | Body::LeftShin | Body::LeftFoot => CollisionGroup::LeftLeg,
        Body::RightThigh | Body::RightShin | Body::RightFoot => CollisionGroup::RightLeg,
        Body::LeftUpperArm | Body::RightUpperArm => CollisionGroup::UpperArm,
        Body::LeftForearm | Body::LeftHand => CollisionGroup::LeftHand,
        Body::RightForearm | Body::RightHand => CollisionGroup::RightHand,
    }
}

/// One box collider of the robot.
#[derive(Debug, Clone)]
pub struct RobotCollider {
    /// The contact body the box belongs to.
    pub part: Body,
    /// Index of the moving body that carries it.
    pub(crate) body: usize,
    /// Half extents of the box (m).
    pub(crate) half_extents: Vector,
    /// Pose of the box in the body frame.
    pub(crate) pose: Pose,
    /// Interaction group.
    pub group: CollisionGroup,
}

/// Picks the colliders from the loader's outputs, one per mesh converter (`loaded[0]` with
/// [`MeshConverter::Aabb`], `loaded[1]` with [`MeshConverter::Obb`]); each body takes its boxes
/// from the output of its [`Body::mesh_converter`]. The foot's tiny sole spheres are dropped, only
/// boxes are kept. The error names a listed link that is missing from the URDF or has no box.
pub(crate) fn select(
    tree: &Tree,
    loaded: &[&UrdfRobot; 2],
    urdf: &rapier3d_urdf::urdf_rs::Robot,
) -> Result<Vec<RobotCollider>, String> {
    let mut out = Vec::new();
    for part in Body::ALL {
        let name = part.urdf_link();
        let loaded = match part.mesh_converter() {
            MeshConverter::Obb => loaded[1],
            _ => loaded[0],
        };
        let frame =
            tree.frames.get(name).ok_or_else(|| format!("link `{name}` (needed for collision) not found"))?;
        let Some(link) = loaded.links.iter().find(|l| urdf.links[l.urdf_link_index].name == name) else {
            return Err(format!("link `{name}` was not loaded"));
        };
        let before = out.len();
        for c in &link.colliders {
            if let Some(cuboid) = c.collider.shape().as_cuboid() {
                out.push(RobotCollider {
                    part,
                    body: frame.body,
                    half_extents: cuboid.half_extents,
                    pose: frame.pose * *c.collider.position(),
                    group: group_of(part),
                });
            }
        }
        if out.len() == before {
            return Err(format!("link `{name}` has no collision shape"));
        }
    }
    Ok(out)
}

//! Turns the parsed URDF into the simulator's kinematic tree: moving bodies, revolute joints and
//! named frames, with fixed-joint links merged into the body that carries them.
//!
//! The release keeps fixed-joint links (palms, camera, head) as separate rigid bodies. Physically a
//! link welded to its parent is part of the parent, so here every fixed-joint link is merged: its
//! mass properties are added to the moving body that carries it and its pose relative to that body
//! is kept as a named frame. The multibody then has 30 links (pelvis + 29 joints) instead of 44,
//! which is cheaper to simulate and has the same dynamics.

use rapier3d::glamx::EulerRot;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::MassProperties;
use rapier3d_urdf::urdf_rs;
use std::collections::HashMap;

/// One moving rigid body of the multibody (the pelvis or the child of a revolute joint).
#[derive(Debug, Clone)]
pub(crate) struct BodyNode {
    /// URDF name of the link whose frame is this body's frame.
    pub name: String,
    /// Mass properties of the link and every fixed-joint link merged into it, in the body frame.
    pub mass: MassProperties,
}

/// One revolute joint of the URDF.
#[derive(Debug, Clone)]
pub(crate) struct JointNode {
    /// URDF joint name.
    pub name: String,
    /// Index of the parent body.
    pub parent_body: usize,
    /// Index of the child body.
    pub child_body: usize,
    /// Joint frame in the parent body frame (URDF origin composed with merged fixed joints).
    pub origin: Pose,
    /// Unit rotation axis in the joint (= child body) frame.
    pub axis: Vector,
    /// Lower position limit (rad).
    pub lower: f32,
    /// Upper position limit (rad).
    pub upper: f32,
    /// Effort limit (N·m).
    pub effort: f32,
    /// Velocity limit (rad/s).
    pub velocity: f32,
}

/// Where a URDF link sits: on which body and at which pose in that body's frame.
#[derive(Debug, Clone)]
pub(crate) struct FrameNode {
    /// Index of the moving body carrying the link.
    pub body: usize,
    /// Pose of the link frame in the body frame.
    pub pose: Pose,
}

/// The kinematic tree read from a URDF.
#[derive(Debug, Clone)]
pub(crate) struct Tree {
    /// Moving bodies, parents before children; index 0 is the root (pelvis) and body `b > 0` is
    /// the child of joint `b − 1`.
    pub bodies: Vec<BodyNode>,
    /// Revolute joints in URDF depth-first order.
    pub joints: Vec<JointNode>,
    /// Every URDF link by name.
    pub frames: HashMap<String, FrameNode>,
}

/// A rapier pose from a URDF origin (`rpy` = roll about x, then pitch about y, then yaw about z,
/// fixed axes, i.e. R = Rz·Ry·Rx).
pub(crate) fn urdf_pose(p: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Vector::new(p.xyz[0] as Real, p.xyz[1] as Real, p.xyz[2] as Real),
        Rotation::from_euler(EulerRot::ZYX, p.rpy[2] as Real, p.rpy[1] as Real, p.rpy[0] as Real),
    )
}

fn link_mass(link: &urdf_rs::Link) -> Option<MassProperties> {
    let i = &link.inertial;
    if i.mass.value <= 0.0 {
        return None;
    }
    let inertia = rapier3d::math::Matrix::from_cols_array(&[
        i.inertia.ixx as Real,
        i.inertia.ixy as Real,
        i.inertia.ixz as Real,
        i.inertia.ixy as Real,
        i.inertia.iyy as Real,
        i.inertia.iyz as Real,
        i.inertia.ixz as Real,
        i.inertia.iyz as Real,
        i.inertia.izz as Real,
    ]);
    let at_com = MassProperties::with_inertia_matrix(Vector::ZERO, i.mass.value as Real, inertia);
    Some(at_com.transform_by(&urdf_pose(&i.origin)))
}

/// Builds the tree; the error names the offending link or joint.
pub(crate) fn build(robot: &urdf_rs::Robot) -> Result<Tree, String> {
    let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let children: Vec<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let roots: Vec<&str> =
        robot.links.iter().map(|l| l.name.as_str()).filter(|n| !children.contains(n)).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        _ => return Err(format!("expected exactly one root link, found {roots:?}")),
    };
    let mut tree = Tree {
        bodies: vec![BodyNode { name: root.to_string(), mass: MassProperties::default() }],
        joints: Vec::new(),
        frames: HashMap::new(),
    };
    tree.frames.insert(root.to_string(), FrameNode { body: 0, pose: Pose::IDENTITY });
    // Depth-first walk in URDF joint order (the order of `joint_id.txt`).
    let mut stack = vec![root];
    let mut order = Vec::new();
    while let Some(link) = stack.pop() {
        order.push(link);
        let below: Vec<&urdf_rs::Joint> = robot.joints.iter().filter(|j| j.parent.link == link).collect();
        for joint in below.iter().rev() {
            stack.push(joint.child.link.as_str());
        }
    }
    for link in order.iter().skip(1) {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == *link)
            .ok_or_else(|| format!("link `{link}` has no parent joint"))?;
        let parent =
            tree.frames.get(joint.parent.link.as_str()).cloned().ok_or_else(|| {
                format!("joint `{}`: unknown parent link `{}`", joint.name, joint.parent.link)
            })?;
        let origin = parent.pose * urdf_pose(&joint.origin);
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                tree.frames.insert(link.to_string(), FrameNode { body: parent.body, pose: origin });
            }
            urdf_rs::JointType::Revolute => {
                let axis = Vector::new(
                    joint.axis.xyz[0] as Real,
                    joint.axis.xyz[1] as Real,
                    joint.axis.xyz[2] as Real,
                );
                if axis.length() < 1e-6 {
                    return Err(format!("joint `{}` has a zero axis", joint.name));
                }
                let body = tree.bodies.len();
                tree.bodies.push(BodyNode { name: link.to_string(), mass: MassProperties::default() });
                tree.joints.push(JointNode {
                    name: joint.name.clone(),
                    parent_body: parent.body,
                    child_body: body,
                    origin,
                    axis: axis.normalize(),
                    lower: joint.limit.lower as f32,
                    upper: joint.limit.upper as f32,
                    effort: joint.limit.effort as f32,
                    velocity: joint.limit.velocity as f32,
                });
                tree.frames.insert(link.to_string(), FrameNode { body, pose: Pose::IDENTITY });
            }
            ref other => {
                return Err(format!(
                    "joint `{}` has type {other:?}; only revolute and fixed joints are supported",
                    joint.name
                ));
            }
        }
    }
    // Summed in walk order, not hash order, so the masses are bit-identical from run to run.
    for name in &order {
        let frame = &tree.frames[*name];
        if let Some(m) = links.get(name).and_then(|l| link_mass(l)) {
            let body = &mut tree.bodies[frame.body];
            body.mass += m.transform_by(&frame.pose);
        }
    }
    if let Some(b) = tree.bodies.iter().find(|b| b.mass.mass() <= 0.0) {
        return Err(format!("moving link `{}` has no mass", b.name));
    }
    Ok(tree)
}

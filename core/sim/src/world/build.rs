//! Builds the rapier side of one world: ground, the G1 multibody with its colliders, solver
//! settings.

use crate::config::{FrictionModel, SimConfig};
use crate::model::{Body, CollisionGroup, G1Model, JointArray, NUM_JOINTS};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::*;

/// Handles of the robot inside a [`PhysicsWorld`].
#[derive(Debug, Clone)]
pub(crate) struct RobotHandles {
    /// Rigid body of each moving body (pelvis first).
    pub bodies: Vec<RigidBodyHandle>,
    /// The multibody holding the robot.
    pub multibody: MultibodyIndex,
    /// Multibody link id of each moving body.
    pub link_ids: Vec<usize>,
    /// Generalized-velocity index of each of the 29 joints.
    pub dofs: [usize; NUM_JOINTS],
    /// Every robot collider with the contact body it belongs to.
    pub colliders: Vec<(ColliderHandle, Body)>,
    /// Whether the pelvis is currently fixed (no root DoFs).
    pub root_fixed: bool,
    /// rapier's own damping of each joint (N·m·s/rad), kept under the implicit PD law's.
    pub passive_damping: JointArray,
}

/// Solver settings from the config.
pub(crate) fn integration_parameters(cfg: &SimConfig) -> IntegrationParameters {
    let mut p = IntegrationParameters { dt: cfg.dt, ..IntegrationParameters::default() };
    p.num_solver_iterations = cfg.solver_iterations;
    p.num_internal_pgs_iterations = cfg.internal_pgs_iterations;
    p.friction_model = match cfg.friction_model {
        FrictionModel::Simplified => rapier3d::dynamics::FrictionModel::Simplified,
        FrictionModel::Coulomb => rapier3d::dynamics::FrictionModel::Coulomb,
    };
    p.friction_in_bias_pass = cfg.friction_in_bias_pass;
    p
}

/// An empty world with gravity and the solver settings of `cfg`.
pub(crate) fn empty_world(cfg: &SimConfig) -> PhysicsWorld {
    PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -cfg.gravity),
        integration_parameters: integration_parameters(cfg),
        ..PhysicsWorld::default()
    }
}

/// Adds the infinite ground plane z = 0.
pub(crate) fn add_ground(world: &mut PhysicsWorld, cfg: &SimConfig) -> ColliderHandle {
    let body = world.bodies.insert(RigidBodyBuilder::fixed().build());
    let collider = ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
        .friction(cfg.ground_friction)
        .restitution(0.0)
        .collision_groups(CollisionGroup::Scene.interaction(true))
        .build();
    world.colliders.insert_with_parent(collider, body, &mut world.bodies)
}

/// Inserts rough ground: a parry height field (heights along its local y, samples on its local
/// x–z grid) turned a quarter about x so its heights point up (local z becomes world −y, so
/// grid row i holds the map's samples at y index n − 1 − i).
pub(crate) fn add_terrain(
    world: &mut PhysicsWorld,
    map: &crate::terrain::HeightMap,
    friction: f32,
) -> ColliderHandle {
    let n = map.per_side;
    // parry's `Array2` is column-major: entry (row i, column j) at `j·n + i`.
    let mut data = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            data[j * n + i] = map.sample(j, n - 1 - i);
        }
    }
    let size = map.size_m();
    let shape = SharedShape::heightfield(
        rapier3d::parry::utils::Array2::new(n, n, data),
        Vector::new(size, 1.0, size),
    );
    let up = crate::convert::quat_rp(&physhsi_math::Quat::from_axis_angle(
        &nalgebra::Vector3::x_axis(),
        std::f32::consts::FRAC_PI_2,
    ));
    let collider = ColliderBuilder::new(shape)
        .position(Pose::from_parts(Vector::ZERO, up))
        .friction(friction)
        .restitution(0.0)
        .collision_groups(CollisionGroup::Scene.interaction(true))
        .build();
    // A collider without a body: static, and removed whole when the next map replaces it.
    world.colliders.insert(collider)
}

/// Inserts the G1 with its pelvis at `root` and joints at `q`.
pub(crate) fn add_robot(
    world: &mut PhysicsWorld,
    model: &G1Model,
    cfg: &SimConfig,
    root: Pose,
    q: &JointArray,
) -> RobotHandles {
    let tree = &model.tree;
    let mut bodies = Vec::with_capacity(tree.bodies.len());
    for b in 0..tree.bodies.len() {
        let rb = RigidBodyBuilder::dynamic()
            .can_sleep(false)
            .pose(root * model.body_pose_in_pelvis(b, q))
            .additional_mass_properties(model.body_mass(b))
            .build();
        bodies.push(world.bodies.insert(rb));
    }
    let mut colliders = Vec::with_capacity(model.colliders().len());
    for c in model.colliders() {
        let col = ColliderBuilder::cuboid(c.half_extents.x, c.half_extents.y, c.half_extents.z)
            .position(c.pose)
            .density(0.0)
            .friction(cfg.default_friction)
            .restitution(0.0)
            .collision_groups(c.group.interaction(model.options.self_collision))
            .build();
        let h = world.colliders.insert_with_parent(col, bodies[c.body], &mut world.bodies);
        colliders.push((h, c.part));
    }
    for (j, joint) in tree.joints.iter().enumerate() {
        let basis = Pose::from_rotation(GenericJoint::complete_ang_frame(joint.axis));
        let generic = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(joint.origin * basis)
            .local_frame2(basis)
            .limits(JointAxis::AngX, [joint.lower, joint.upper])
            .contacts_enabled(false)
            .build();
        world.multibody_joints.insert(bodies[joint.parent_body], bodies[joint.child_body], generic, true);
        debug_assert_eq!(joint.child_body, j + 1);
    }
    let root_link = *world
        .multibody_joints
        .rigid_body_link(bodies[0])
        .expect("the pelvis was just inserted as the multibody root");
    let link_ids: Vec<usize> = bodies
        .iter()
        .map(|h| {
            world
                .multibody_joints
                .rigid_body_link(*h)
                .expect("every robot body was just inserted into the multibody")
                .id
        })
        .collect();
    let mb = world
        .multibody_joints
        .get_multibody_mut(root_link.multibody)
        .expect("the multibody of the pelvis exists");
    let dofs: [usize; NUM_JOINTS] = std::array::from_fn(|j| {
        mb.link(link_ids[j + 1]).expect("link ids come from this multibody").assembly_id()
    });
    for &d in &dofs {
        mb.armature_mut()[d] = cfg.armature;
    }
    // Joint coordinates start at zero: displace them to `q`, then place every link.
    let mut disp = vec![0.0; mb.ndofs()];
    for (j, &d) in dofs.iter().enumerate() {
        disp[d] = q[j];
    }
    mb.apply_displacements(&disp);
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, true);
    let passive_damping = std::array::from_fn(|j| mb.damping()[dofs[j]]);
    RobotHandles {
        bodies,
        multibody: root_link.multibody,
        link_ids,
        dofs,
        colliders,
        root_fixed: false,
        passive_damping,
    }
}

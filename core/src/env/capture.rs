//! Capturing a [`Snapshot`] from a simulated world after a control step.

use crate::task::{BaseState, ContactForces, JointVec, KeyLinks, ObjectSnapshot, Pose, Snapshot};
use physhsi_math::Vec3;
use physhsi_sim::{Body, Link, ObjectId, World};

/// What a snapshot needs from earlier steps.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMemory {
    /// Joint velocities after the previous control step.
    pub qd_prev: JointVec,
    /// Action of the step that just ended.
    pub action: JointVec,
    /// Action of the step before.
    pub prev_action: JointVec,
    /// Action two steps back.
    pub prev_prev_action: JointVec,
    /// Foot (ankle-pitch) positions after the previous step, for the stale-foot option.
    pub prev_feet: [Vec3; 2],
}

impl StepMemory {
    /// Memory at an episode start: no motion, no actions, feet where they are now.
    pub fn at_reset(world: &World) -> Self {
        let zero = [0.0; crate::task::NUM_JOINTS];
        Self {
            qd_prev: world.robot().qd,
            action: zero,
            prev_action: zero,
            prev_prev_action: zero,
            prev_feet: feet(world),
        }
    }

    /// Shifts the action history by one step, with `action` the newest.
    pub fn push_action(&mut self, action: &JointVec) {
        self.prev_prev_action = self.prev_action;
        self.prev_action = self.action;
        self.action = *action;
    }
}

fn feet(world: &World) -> [Vec3; 2] {
    [world.link_pose(Link::LeftAnklePitch).0, world.link_pose(Link::RightAnklePitch).0]
}

fn pose(world: &World, link: Link) -> Pose {
    let (pos, rot) = world.link_pose(link);
    Pose::new(pos, rot)
}

/// Reads the world into a snapshot. `step` counts control steps since the episode began.
pub fn capture(world: &World, memory: &StepMemory, step: u32) -> Snapshot {
    let robot = world.robot();
    let cfg = world.config();
    let objects = (0..world.num_objects())
        .filter_map(|i| {
            let id = ObjectId(i);
            let state = world.object_state(id).ok()?;
            Some(ObjectSnapshot {
                name: world.object_name(id).ok()?.to_string(),
                pose: Pose::new(state.pos, state.rot),
                lin_vel: state.lin_vel,
                ang_vel: state.ang_vel,
                half_extents: world.object_half_extents(id).ok()?,
                enabled: state.enabled,
            })
        })
        .collect();
    Snapshot {
        step,
        stage: 0,
        task_state: Vec::new(),
        dt: cfg.dt * cfg.decimation as f32,
        base: BaseState {
            pos: robot.root_pos,
            rot: robot.root_rot,
            lin_vel: robot.lin_vel_world,
            ang_vel: robot.ang_vel_world,
        },
        q: robot.q,
        qd: robot.qd,
        qd_prev: memory.qd_prev,
        tau: robot.tau,
        tau_raw: robot.tau_raw,
        q_default: *world.default_pose(),
        action: memory.action,
        prev_action: memory.prev_action,
        prev_prev_action: memory.prev_prev_action,
        links: KeyLinks {
            left_palm: pose(world, Link::LeftPalm),
            right_palm: pose(world, Link::RightPalm),
            left_foot: pose(world, Link::LeftAnklePitch),
            right_foot: pose(world, Link::RightAnklePitch),
            head: pose(world, Link::Mid360),
            pelvis_contact: pose(world, Link::PelvisContact),
            camera: pose(world, Link::D455),
            torso: pose(world, Link::Torso),
        },
        contacts: ContactForces {
            left_foot: world.contact_force(Body::LeftFoot),
            right_foot: world.contact_force(Body::RightFoot),
            pelvis: world.contact_force(Body::Pelvis),
            left_hand: world.contact_force(Body::LeftHand),
            right_hand: world.contact_force(Body::RightHand),
        },
        objects,
        reference: None,
    }
}

/// Updates the memory after a snapshot was taken, ready for the next step.
pub fn remember(memory: &mut StepMemory, world: &World, s: &Snapshot) {
    memory.qd_prev = s.qd;
    memory.prev_feet = feet(world);
}

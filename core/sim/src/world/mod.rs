//! One simulated environment: the G1 multibody, the ground (a plane, or rough ground over it)
//! and scene boxes in a rapier world, stepped with the release's explicit PD law.
//!
//! A [`World`] is `Send` and owns everything it needs, so a batch can step many of them in
//! parallel. It never panics on bad states: non-finite or absurd states are detected before each
//! substep and reported as a [`BlowUp`]; a panic inside rapier is caught and the world rebuilt.

mod build;
mod ground;
mod health;
mod io;
mod objects;
mod placement;
mod state;

pub use health::{BlowUp, StepHealth};
pub use io::{ShapeInstance, ShapeKind};
pub use objects::ObjectId;
pub use placement::LIFT_TOLERANCE_M;
pub use state::{ObjectState, RobotState, RobotStateWrite};

use crate::actuation::{DelayBuffer, JointDrive, PdGains};
use crate::assist::{PelvisHarness, UprightAssist};
use crate::config::{PdIntegration, SimConfig};
use crate::convert::{pose_rp, vec_na, vec_rp};
use crate::error::{Result, SimError};
use crate::model::{DefaultPose, G1Model, JointArray, Link, NUM_JOINTS};
use crate::randomization::EpisodeParams;
use build::RobotHandles;
use objects::SceneObject;
use physhsi_math::{Quat, Vec3};
use rapier3d::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

/// Index of a revolute joint's free axis (AngX) in rapier's spatial joint layout.
const REVOLUTE_AXIS: usize = 3;

/// A command to every motor, as the G1's low-level interface takes it (our joint order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// Position targets q* (rad).
    pub q: JointArray,
    /// Velocity targets q̇* (rad/s).
    pub dq: JointArray,
    /// Position gains (N·m/rad); 0 for a damped or disabled motor.
    pub kp: JointArray,
    /// Velocity gains (N·m·s/rad).
    pub kd: JointArray,
    /// Feed-forward torques (N·m).
    pub tau: JointArray,
}

impl MotorCommand {
    /// Every motor disabled: no torque.
    pub fn disabled() -> Self {
        let z = [0.0; NUM_JOINTS];
        Self { q: z, dq: z, kp: z, kd: z, tau: z }
    }

    fn is_finite(&self) -> bool {
        [&self.q, &self.dq, &self.kp, &self.kd, &self.tau].iter().all(|a| a.iter().all(|v| v.is_finite()))
    }
}

/// One environment.
pub struct World {
    model: Arc<G1Model>,
    cfg: SimConfig,
    physics: PhysicsWorld,
    robot: RobotHandles,
    ground: ColliderHandle,
    terrain: Option<ground::LaidTerrain>,
    objects: Vec<SceneObject>,
    gains: PdGains,
    params: EpisodeParams,
    delay: DelayBuffer,
    /// The motor commands of the last substeps, newest last, for the episode's action delay
    /// in [`World::step_motors`] (at most `delay_buffer_len`; emptied at reset).
    motor_history: std::collections::VecDeque<MotorCommand>,
    tau: JointArray,
    tau_raw: JointArray,
    max_abs_tau: JointArray,
    assist: UprightAssist,
    harness: Option<PelvisHarness>,
    blown: Option<BlowUp>,
}

impl World {
    /// A world with the robot standing at the default pose, pelvis at
    /// `(0, 0, default_root_height)`, and nominal episode parameters.
    pub fn new(model: Arc<G1Model>, cfg: &SimConfig) -> Result<World> {
        cfg.validate()?;
        let q_default = model.default_pose(DefaultPose::Standing);
        let gains = PdGains { kp: model.kp(), kd: model.kd(), effort: model.effort_limits(), q_default };
        let (physics, robot, ground) = Self::fresh_physics(&model, cfg);
        let mut world = World {
            delay: DelayBuffer::new(cfg.delay_buffer_len, [0.0; NUM_JOINTS]),
            motor_history: std::collections::VecDeque::with_capacity(cfg.delay_buffer_len),
            model,
            cfg: cfg.clone(),
            physics,
            robot,
            ground,
            terrain: None,
            objects: Vec::new(),
            gains,
            params: EpisodeParams::default(),
            tau: [0.0; NUM_JOINTS],
            tau_raw: [0.0; NUM_JOINTS],
            max_abs_tau: [0.0; NUM_JOINTS],
            assist: UprightAssist::OFF,
            harness: None,
            blown: None,
        };
        world.reset_delay_buffer();
        Ok(world)
    }

    fn fresh_physics(model: &G1Model, cfg: &SimConfig) -> (PhysicsWorld, RobotHandles, ColliderHandle) {
        let mut physics = build::empty_world(cfg);
        let ground = build::add_ground(&mut physics, cfg);
        let root = pose_rp(&Vec3::new(0.0, 0.0, cfg.default_root_height), &Quat::identity());
        let robot =
            build::add_robot(&mut physics, model, cfg, root, &model.default_pose(DefaultPose::Standing));
        (physics, robot, ground)
    }

    /// The shared model.
    pub fn model(&self) -> &Arc<G1Model> {
        &self.model
    }

    /// The world's settings.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The current episode parameters.
    pub fn episode_params(&self) -> &EpisodeParams {
        &self.params
    }

    /// The reason this world stopped, if it blew up since its last reset.
    pub fn blown_up(&self) -> Option<BlowUp> {
        self.blown
    }

    /// Fixes the pelvis in place (`true`, e.g. to test actuation in the air) or frees it again.
    /// Joint positions and velocities are kept; a freed pelvis starts at rest.
    pub fn set_root_fixed(&mut self, fixed: bool) {
        let (_, qd) = self.joint_state();
        let root = self.robot.bodies[0];
        let body_type = if fixed { RigidBodyType::Fixed } else { RigidBodyType::Dynamic };
        self.physics.bodies[root].set_body_type(body_type, true);
        if let Some(mb) = self.physics.multibody_joints.get_multibody_mut(self.robot.multibody) {
            mb.forward_kinematics(&self.physics.bodies, true);
            for j in 0..NUM_JOINTS {
                if let Some(link) = mb.link(self.robot.link_ids[j + 1]) {
                    self.robot.dofs[j] = link.assembly_id();
                }
            }
            let mut vel = mb.generalized_velocity_mut();
            vel.fill(0.0);
            for j in 0..NUM_JOINTS {
                vel[self.robot.dofs[j]] = qd[j];
            }
        }
        self.robot.root_fixed = fixed;
    }

    /// Sets the PD target pose (q_default of the law): the standing pose by default, the seated
    /// pose for the standup task.
    pub fn set_default_pose(&mut self, pose: &JointArray) {
        self.gains.q_default = *pose;
    }

    /// The PD target pose for a zero action.
    pub fn default_pose(&self) -> &JointArray {
        &self.gains.q_default
    }

    /// The action whose PD targets are `targets`: (targets − q_default) / action_scale.
    pub fn action_for_targets(&self, targets: &JointArray) -> JointArray {
        std::array::from_fn(|j| (targets[j] - self.gains.q_default[j]) / self.cfg.action_scale)
    }

    /// Applies one episode's physical parameters (call at reset). Errors name the bad field.
    pub fn set_episode_params(&mut self, params: &EpisodeParams) -> Result<()> {
        let arrays = [
            ("EpisodeParams.kp_factor", &params.kp_factor),
            ("EpisodeParams.kd_factor", &params.kd_factor),
            ("EpisodeParams.motor_strength", &params.motor_strength),
            ("EpisodeParams.actuation_offset", &params.actuation_offset),
        ];
        for (what, a) in arrays {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(SimError::input(what, format!("joint {i} is {}", a[i])));
            }
        }
        if params.action_delay >= self.delay.len() {
            return Err(SimError::input(
                "EpisodeParams.action_delay",
                format!(
                    "{} substeps, but the delay buffer holds {} (delay must be < that)",
                    params.action_delay,
                    self.delay.len()
                ),
            ));
        }
        if !(params.friction.is_finite() && params.friction >= 0.0) {
            return Err(SimError::input(
                "EpisodeParams.friction",
                format!("{} (expected a finite value ≥ 0)", params.friction),
            ));
        }
        let torso = self.model.link_frames[Link::Torso as usize].0;
        let base = self.model.body_mass(torso);
        let mass = base.mass() + params.payload_kg;
        if !(mass.is_finite() && mass > 0.1 * base.mass() && params.com_shift.iter().all(|v| v.is_finite())) {
            return Err(SimError::input(
                "EpisodeParams.payload_kg/com_shift",
                format!(
                    "payload {} kg, CoM shift {:?}: the torso ({} kg) must keep a finite mass above 10 %",
                    params.payload_kg,
                    params.com_shift,
                    base.mass()
                ),
            ));
        }
        for (h, _) in &self.robot.colliders {
            if let Some(c) = self.physics.colliders.get_mut(*h) {
                c.set_friction(params.friction);
            }
        }
        let shifted = MassProperties::with_principal_inertia_frame(
            base.local_com + vec_rp(&params.com_shift),
            mass,
            base.principal_inertia(),
            base.principal_inertia_local_frame,
        );
        if let Some(rb) = self.physics.bodies.get_mut(self.robot.bodies[torso]) {
            rb.set_additional_mass_properties(shifted, false);
        }
        self.params = params.clone();
        Ok(())
    }

    /// Sets the upright spring on the pelvis applied on every following substep (a training
    /// aid, [`UprightAssist`]; [`UprightAssist::OFF`], the default, applies nothing).
    pub fn set_upright_assist(&mut self, assist: UprightAssist) {
        self.assist = assist;
    }

    /// Sets the pelvis harness applied on every following substep (a training and measurement
    /// aid, [`PelvisHarness`]; `None`, the default, applies nothing and takes its last force off
    /// the pelvis).
    pub fn set_pelvis_harness(&mut self, harness: Option<PelvisHarness>) {
        if harness.is_none()
            && self.harness.is_some()
            && let Some(rb) = self.physics.bodies.get_mut(self.robot.bodies[0])
        {
            rb.reset_forces(false);
        }
        self.harness = harness;
    }

    /// Fills the delay buffer with the current pose (q − q_default), so a zero-delay or delayed
    /// target holds the robot where it is until new actions arrive (release behaviour at reset).
    pub fn reset_delay_buffer(&mut self) {
        let (q, _) = self.joint_state();
        let fill = std::array::from_fn(|i| q[i] - self.gains.q_default[i]);
        self.delay.fill(fill);
        self.motor_history.clear();
    }

    /// One control step: `decimation` substeps with the PD law of each from the delayed scaled
    /// action `action_scale · action`.
    pub fn step(&mut self, action: &JointArray) -> StepHealth {
        if let Some(i) = action.iter().position(|a| !a.is_finite())
            && self.blown.is_none()
        {
            tracing::warn!(joint = i, value = action[i], "non-finite action");
            return self.mark(BlowUp::NonFinite);
        }
        let scaled: JointArray = std::array::from_fn(|i| self.cfg.action_scale * action[i]);
        self.substeps(self.cfg.decimation, |w| {
            w.delay.push(scaled);
            let target = *w.delay.delayed(w.params.action_delay);
            w.gains.drives(&w.params, &target)
        })
    }

    /// `substeps` physics steps driven the way the G1's motor drivers are: on each, motor `j`
    /// applies τ = kp·(q* − q) + kd·(q̇* − q̇) + τ_ff from `cmd`, clipped to its effort limit
    /// (no action scale: the command is what the robot's low-level interface receives). The
    /// episode's actuator parameters act as on a robot whose motors are not nominal: kp and kd
    /// scaled by the gain factors, the PD part by the motor strength, the actuation offset (on
    /// the target when it is a position offset, so a damped joint feels none; else as a torque),
    /// and the command taken `action_delay` substeps late (the first command of an episode
    /// until that many have arrived); nominal parameters apply `cmd` exactly. The simulated
    /// robot of the deploy rehearsal steps with it.
    pub fn step_motors(&mut self, cmd: &MotorCommand, substeps: usize) -> StepHealth {
        if !cmd.is_finite() && self.blown.is_none() {
            tracing::warn!("non-finite motor command");
            return self.mark(BlowUp::NonFinite);
        }
        self.substeps(substeps, |w| {
            if w.motor_history.len() == w.cfg.delay_buffer_len.max(1) {
                w.motor_history.pop_front();
            }
            w.motor_history.push_back(*cmd);
            let newest = w.motor_history.len() - 1;
            let c = w.motor_history[newest - w.params.action_delay.min(newest)];
            let p = &w.params;
            std::array::from_fn(|j| {
                let (target, feedforward) = match &p.position_offset_rad {
                    Some(offset) => (c.q[j] + offset[j], c.tau[j]),
                    None => (c.q[j], c.tau[j] + p.actuation_offset[j]),
                };
                JointDrive {
                    kp: c.kp[j] * p.kp_factor[j],
                    kd: c.kd[j] * p.kd_factor[j],
                    gain: p.motor_strength[j],
                    target,
                    target_velocity: c.dq[j],
                    feedforward,
                }
            })
        })
    }

    /// Runs `n` physics substeps, each with the joint drives `drives(world)` returns, checking the
    /// state before each and the contacts after the last.
    fn substeps(
        &mut self,
        n: usize,
        mut drives: impl FnMut(&mut Self) -> [JointDrive; NUM_JOINTS],
    ) -> StepHealth {
        if let Some(b) = self.blown {
            return StepHealth::BlownUp(b);
        }
        self.max_abs_tau = [0.0; NUM_JOINTS];
        for _ in 0..n {
            if let Some(b) = self.check_before_substep() {
                return self.mark(b);
            }
            let (q, qd) = self.joint_state();
            let drive = drives(self);
            let tau_raw: JointArray = std::array::from_fn(|j| drive[j].torque(q[j], qd[j]));
            let mut tau: JointArray =
                std::array::from_fn(|j| tau_raw[j].clamp(-self.gains.effort[j], self.gains.effort[j]));
            let implicit = match self.cfg.pd_integration {
                PdIntegration::Explicit => {
                    self.apply_torques(&tau);
                    None
                }
                PdIntegration::Implicit => Some(self.hand_drives_to_the_solver(&drive, &tau_raw, &tau)),
            };
            self.apply_assist();
            let physics = &mut self.physics;
            if catch_unwind(AssertUnwindSafe(|| physics.step())).is_err() {
                self.rebuild();
                return self.mark(BlowUp::EnginePanic);
            }
            if !self.physics.quarantine().is_empty() {
                return self.mark(BlowUp::NonFinite);
            }
            let mut tau_raw = tau_raw;
            if let Some(unclipped) = implicit {
                // The implicit law acted at the end of the substep: report what it applied.
                let (q1, qd1) = self.joint_state();
                for j in (0..NUM_JOINTS).filter(|&j| unclipped[j]) {
                    tau_raw[j] = drive[j].torque(q1[j], qd1[j]);
                    tau[j] = tau_raw[j];
                }
            }
            for (m, t) in self.max_abs_tau.iter_mut().zip(&tau) {
                *m = m.max(t.abs());
            }
            self.tau = tau;
            self.tau_raw = tau_raw;
        }
        if let Some(b) = self.check_before_substep().or_else(|| self.deepest_penetration()) {
            return self.mark(b);
        }
        StepHealth::Ok
    }

    /// Implicit integration of the drives for the next substep: each joint whose start-of-substep
    /// torque `tau_raw` is within its effort limit gets the law's stiffness as a rapier joint
    /// spring (rest at the target) and its damping added to the passive damping, and only the
    /// state-free part as an explicit torque; a saturated joint gets no spring and the clipped
    /// torque `clipped`. Returns which joints are integrated implicitly.
    fn hand_drives_to_the_solver(
        &mut self,
        drive: &[JointDrive; NUM_JOINTS],
        tau_raw: &JointArray,
        clipped: &JointArray,
    ) -> [bool; NUM_JOINTS] {
        let implicit: [bool; NUM_JOINTS] = std::array::from_fn(|j| tau_raw[j].abs() <= self.gains.effort[j]);
        let explicit: JointArray =
            std::array::from_fn(|j| if implicit[j] { drive[j].state_free_torque() } else { clipped[j] });
        self.apply_torques(&explicit);
        let (link_ids, dofs, passive) = (&self.robot.link_ids, self.robot.dofs, self.robot.passive_damping);
        if let Some(mb) = self.physics.multibody_joints.get_multibody_mut(self.robot.multibody) {
            for j in 0..NUM_JOINTS {
                let (k, c) = if implicit[j] { drive[j].stiffness_damping() } else { (0.0, 0.0) };
                if let Some(link) = mb.link_mut(link_ids[j + 1]) {
                    link.joint.set_spring(REVOLUTE_AXIS, k, drive[j].target);
                }
                mb.damping_mut()[dofs[j]] = passive[j] + c;
            }
        }
        implicit
    }

    fn mark(&mut self, b: BlowUp) -> StepHealth {
        self.blown = Some(b);
        StepHealth::BlownUp(b)
    }

    fn check_before_substep(&self) -> Option<BlowUp> {
        let (q, qd) = self.joint_state();
        let root = &self.physics.bodies[self.robot.bodies[0]];
        health::check_state(
            &self.cfg.blow_up,
            &q,
            &qd,
            vec_na(root.position().translation),
            vec_na(root.linvel()),
            vec_na(root.angvel()),
        )
    }

    fn deepest_penetration(&self) -> Option<BlowUp> {
        let mut depth = 0.0f32;
        for pair in self.physics.narrow_phase.contact_pairs() {
            if let Some((_, c)) = pair.find_deepest_contact() {
                depth = depth.max(-c.dist);
            }
        }
        (depth > self.cfg.blow_up.max_penetration).then_some(BlowUp::DeepPenetration { depth })
    }

    fn multibody(&self) -> &Multibody {
        &self.physics.multibody_joints[self.robot.multibody]
    }

    /// Joint positions and velocities in `joint_id.txt` order.
    pub(crate) fn joint_state(&self) -> (JointArray, JointArray) {
        let mb = self.multibody();
        let vel = mb.generalized_velocity();
        let mut q = [0.0; NUM_JOINTS];
        let mut qd = [0.0; NUM_JOINTS];
        for j in 0..NUM_JOINTS {
            if let Some(link) = mb.link(self.robot.link_ids[j + 1]) {
                q[j] = link.joint().coords()[3];
            }
            qd[j] = vel[self.robot.dofs[j]];
        }
        (q, qd)
    }

    /// Applies τ about each joint axis: +τ·axis on the child body, −τ·axis on the parent.
    fn apply_torques(&mut self, tau: &JointArray) {
        for h in &self.robot.bodies {
            if let Some(rb) = self.physics.bodies.get_mut(*h) {
                rb.reset_torques(false);
            }
        }
        for (j, joint) in self.model.tree.joints.iter().enumerate() {
            let child = self.robot.bodies[joint.child_body];
            let parent = self.robot.bodies[joint.parent_body];
            let axis = self.physics.bodies[child].position().rotation * joint.axis;
            let torque = axis * tau[j];
            self.physics.bodies[child].add_torque(torque, false);
            self.physics.bodies[parent].add_torque(-torque, false);
        }
    }

    /// Adds the upright spring's torque and the harness's wrench to the pelvis (after
    /// [`World::apply_torques`] has reset the bodies' torques for this substep; the harness's
    /// force, the only force the world applies, is replaced here every substep).
    fn apply_assist(&mut self) {
        if !self.assist.is_active() && self.harness.is_none() {
            return;
        }
        if let Some(rb) = self.physics.bodies.get_mut(self.robot.bodies[0]) {
            let rot = crate::convert::quat_na(rb.position().rotation);
            let ang_vel = vec_na(rb.angvel());
            let mut torque = self.assist.torque(&rot, &ang_vel);
            if let Some(h) = &self.harness {
                rb.reset_forces(false);
                let pos = vec_na(rb.position().translation);
                let lin_vel = vec_na(rb.velocity_at_point(rb.position().translation));
                let (force, harness_torque) = h.wrench(&pos, &rot, &lin_vel, &ang_vel);
                rb.add_force(vec_rp(&force), false);
                torque += harness_torque;
            }
            rb.add_torque(vec_rp(&torque), false);
        }
    }

    /// Rebuilds the rapier state from scratch (after an engine panic): robot at the default
    /// pose, every scene object re-created with the same id at its creation pose.
    fn rebuild(&mut self) {
        let (physics, robot, ground) = Self::fresh_physics(&self.model, &self.cfg);
        self.physics = physics;
        self.robot = robot;
        self.ground = ground;
        self.relay_terrain();
        let specs: Vec<_> = self.objects.drain(..).map(|o| o.spec).collect();
        for spec in specs {
            self.insert_object(spec);
        }
        let params = self.params.clone();
        // The parameters were valid when set, so re-applying them cannot fail.
        if let Err(e) = self.set_episode_params(&params) {
            tracing::error!("re-applying episode parameters after rebuild: {e}");
        }
    }

    /// Puts the robot back to the default state (standing pose, pelvis at the default height,
    /// zero velocity), refills the delay buffer and clears the blow-up flag. Scene objects and
    /// episode parameters are kept.
    pub fn reset_to_default(&mut self) {
        if matches!(self.blown, Some(BlowUp::NonFinite | BlowUp::EnginePanic)) {
            self.rebuild();
        }
        let state = RobotStateWrite {
            root_pos: Vec3::new(0.0, 0.0, self.cfg.default_root_height),
            root_rot: Quat::identity(),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            q: self.gains.q_default,
            qd: [0.0; NUM_JOINTS],
        };
        if self.write_robot_state(&state).is_err() {
            // The default state is finite by construction; a failure means the rapier state is
            // corrupt, so start over.
            self.rebuild();
        }
        self.blown = None;
        self.tau = [0.0; NUM_JOINTS];
        self.tau_raw = [0.0; NUM_JOINTS];
        self.max_abs_tau = [0.0; NUM_JOINTS];
        self.reset_delay_buffer();
    }
}

//! The policy's input on the robot: the robot's state and the localization turned into a
//! [`Snapshot`] (forward kinematics for the end effectors), and the actor's input built from it
//! with the same [`PolicyInput`] and task observation as in training. An object the
//! localization reports as a perception estimate (coarse, fine, propagated) reaches the policy as
//! it is; one reported as a true pose passes through the task's own training-time mask, as in
//! training; one not reported is masked.
//!
//! What differs from training, and why: no proprioception noise is added (the robot's sensors
//! bring their own), and the pelvis position comes from the localization. The actor reads it
//! only through the object poses relative to the pelvis, so each object is placed relative to
//! the IMU-oriented pelvis exactly as the localization has it relative to its own pelvis pose:
//! an odometry frame whose yaw has drifted from the IMU's changes nothing.

use super::robot::{Localization, RobotReading};
use crate::env::Perceived;
use crate::observe::{InputSources, ObsHistory, ObservationConfig, PolicyInput};
use crate::task::{
    BaseState, ContactForces, EstimateState, JointVec, KeyLinks, NUM_JOINTS, ObjectSnapshot, Observation,
    Pose, Snapshot, TaskEnv,
};
use physhsi_math::Vec3;
use physhsi_sim::{G1Model, Link};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// The link poses of [`KeyLinks`] for a pelvis at `base` with joints at `q`, by the model's
/// forward kinematics.
pub fn key_links(model: &G1Model, base: &Pose, q: &JointVec) -> KeyLinks {
    let at = |link: Link| {
        let (p, r) = model.link_pose_in_pelvis(link, q);
        Pose::new(base.pos + base.rot * p, base.rot * r)
    };
    KeyLinks {
        left_palm: at(Link::LeftPalm),
        right_palm: at(Link::RightPalm),
        left_foot: at(Link::LeftAnklePitch),
        right_foot: at(Link::RightAnklePitch),
        head: at(Link::Mid360),
        pelvis_contact: at(Link::PelvisContact),
        camera: at(Link::D455),
        torso: at(Link::Torso),
    }
}

/// Builds the actor's input tick by tick.
pub struct DeployInput {
    input: PolicyInput,
    observation: Box<dyn Observation>,
    task: Box<dyn TaskEnv>,
    model: Arc<G1Model>,
    q_default: JointVec,
    dt: f32,
    history: ObsHistory,
    step: u32,
    action: JointVec,
    prev_action: JointVec,
    prev_prev_action: JointVec,
    qd_prev: JointVec,
    prev_feet: Option<[Vec3; 2]>,
    rng: ChaCha8Rng,
}

impl DeployInput {
    /// The input of a policy trained with the `settings` of `[observation]` (the
    /// proprioception noise is switched off here) and the task's observation (`in_history` as
    /// trained), at a control step of `dt` s; `task` supplies the object masks; `seed` their
    /// random stream.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        settings: &ObservationConfig,
        observation: Box<dyn Observation>,
        in_history: bool,
        task: Box<dyn TaskEnv>,
        model: Arc<G1Model>,
        q_default: JointVec,
        dt: f32,
        seed: u64,
    ) -> Self {
        let mut settings = settings.clone();
        settings.proprio.noise.enabled = false;
        let input = settings.actor_input(in_history);
        let width = input.frame_width(&observation.schema());
        Self {
            history: ObsHistory::new(input.history_length(), width),
            input,
            observation,
            task,
            model,
            q_default,
            dt,
            step: 0,
            action: [0.0; NUM_JOINTS],
            prev_action: [0.0; NUM_JOINTS],
            prev_prev_action: [0.0; NUM_JOINTS],
            qd_prev: [0.0; NUM_JOINTS],
            prev_feet: None,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The actor's input layout (to compare with the policy's).
    pub fn schema(&self) -> crate::task::ObsSchema {
        self.input.schema(&self.observation.schema())
    }

    /// Whether the task observes scene objects (and so needs a localization).
    pub fn observes_objects(&mut self) -> bool {
        !self.task.observed_objects().is_empty()
    }

    /// Starts a policy episode: actions and history forgotten, the masks reset.
    pub fn reset(&mut self) {
        self.step = 0;
        self.action = [0.0; NUM_JOINTS];
        self.prev_action = self.action;
        self.prev_prev_action = self.action;
        self.prev_feet = None;
        for (_, mask) in self.task.observed_objects() {
            mask.reset(&mut self.rng);
        }
    }

    /// The state as a snapshot: the pelvis at the localization's position (the origin without
    /// one), oriented by the IMU, each object placed relative to it as the localization has it
    /// relative to its own pelvis pose.
    pub fn snapshot(&self, r: &RobotReading, loc: Option<&Localization>) -> Snapshot {
        let pos = loc.map(|l| l.pelvis.pos).unwrap_or_else(Vec3::zeros);
        let base = Pose::new(pos, r.imu_rot);
        let objects = loc
            .map(|l| {
                let to_base = base.to_isometry() * l.pelvis.to_isometry().inverse();
                l.objects
                    .iter()
                    .map(|o| ObjectSnapshot {
                        name: o.name.clone(),
                        pose: Pose::from_isometry(&(to_base * o.pose.to_isometry())),
                        lin_vel: Vec3::zeros(),
                        ang_vel: Vec3::zeros(),
                        half_extents: o.half_extents,
                        enabled: true,
                    })
                    .collect()
            })
            .unwrap_or_default();
        Snapshot {
            step: self.step,
            stage: self.task.stage(),
            task_state: self.task.task_state(),
            dt: self.dt,
            base: BaseState { pos, rot: r.imu_rot, lin_vel: Vec3::zeros(), ang_vel: r.imu_rot * r.gyro },
            q: r.q,
            qd: r.qd,
            qd_prev: self.qd_prev,
            tau: r.tau_est,
            tau_raw: r.tau_est,
            q_default: self.q_default,
            action: self.action,
            prev_action: self.prev_action,
            prev_prev_action: self.prev_prev_action,
            links: key_links(&self.model, &base, &r.q),
            contacts: ContactForces::default(),
            objects,
            reference: None,
        }
    }

    /// The actor's input for this tick (the first tick of an episode fills the history with
    /// its frame, as a training reset does).
    pub fn observe(&mut self, r: &RobotReading, loc: Option<&Localization>) -> Vec<f32> {
        let mut s = self.snapshot(r, loc);
        self.task.advance(&s);
        s.stage = self.task.stage();
        s.task_state = self.task.task_state();
        let estimates: Vec<(String, EstimateState)> = loc
            .map(|l| l.objects.iter().filter_map(|o| Some((o.name.clone(), o.estimate?))).collect())
            .unwrap_or_default();
        let mut objects = Perceived { task: self.task.as_mut(), estimates: &estimates };
        let mut src = InputSources {
            snapshot: &s,
            stale_feet: self.prev_feet,
            objects: &mut objects,
            noise: &mut self.rng,
        };
        let (mut frame, mut current) = (Vec::new(), Vec::new());
        self.input.write_stacked(&mut src, self.observation.as_ref(), &mut frame);
        self.input.write_current(&mut src, self.observation.as_ref(), &mut current);
        if self.step == 0 {
            self.history.reset(&frame);
        } else {
            self.history.push(&frame);
        }
        self.qd_prev = s.qd;
        self.prev_feet = Some([s.links.left_foot.pos, s.links.right_foot.pos]);
        self.input.assemble(&self.history, &current)
    }

    /// Records the action sent this tick (the next observation's "last action").
    pub fn acted(&mut self, action: &JointVec) {
        self.prev_prev_action = self.prev_action;
        self.prev_action = self.action;
        self.action = *action;
        self.step += 1;
    }
}

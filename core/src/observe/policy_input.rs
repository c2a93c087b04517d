//! The actor's and the critic's inputs, each built from one list of terms.
//!
//! A [`PolicyInput`] is a list of [`InputTerm`]s, each either stacked in the history (one copy
//! per history slot, oldest first) or written once after it. The same list gives the slice
//! names and sizes ([`PolicyInput::schema`]) and the values ([`PolicyInput::write_stacked`],
//! [`PolicyInput::write_current`], [`PolicyInput::assemble`]), so a layout is written in one
//! place. The actor and the critic are two such lists ([`PolicyInput::actor`],
//! [`PolicyInput::critic`]) that differ by what their terms read — noisy proprioception and the
//! objects through the task's perception masks, against clean proprioception, the pelvis
//! velocity and the true object poses — not by a second code path. Training and evaluation
//! build their inputs with it, and the deploy loop is to feed it the robot's state and the
//! perception crate's estimates.
//!
//! Its settings are `[observation]` ([`super::ObservationConfig`]).

use super::{PROPRIO_DIM, ProprioConfig, proprio_schema, write_proprio};
use crate::task::{ObjectEstimate, ObsSchema, Observation, Snapshot};
use physhsi_math::Vec3;

/// Where the task term's object estimates come from: the task's perception masks (the actor),
/// the true poses (the critic), or the robot's perception (deployment).
pub trait ObjectSource {
    /// One estimate per object the task observes, in the task's order; `noise` is the random
    /// stream a training-time mask draws from.
    fn estimates(&mut self, s: &Snapshot, noise: &mut dyn rand::RngCore) -> Vec<ObjectEstimate>;
}

/// What the terms of one step read.
pub struct InputSources<'a> {
    /// The state.
    pub snapshot: &'a Snapshot,
    /// The foot positions of the previous step (world), for the stale-foot option.
    pub stale_feet: Option<[Vec3; 2]>,
    /// The object estimates of the task term.
    pub objects: &'a mut dyn ObjectSource,
    /// The random stream of the proprioception noise and of the objects' masks.
    pub noise: &'a mut dyn rand::RngCore,
}

/// One term of a policy input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputTerm {
    /// The 108-D proprioception (spec §2.1), with `[observation.proprio.noise]` added when `noisy`.
    Proprio {
        /// Whether the configured noise is added.
        noisy: bool,
    },
    /// The pelvis linear velocity in the pelvis frame × `scale` (the critic's, spec §2.3).
    BaseLinVel {
        /// Scale (`observation.critic_lin_vel_scale`, 2.0).
        scale: f32,
    },
    /// The task's observation over the sources' object estimates.
    Task,
}

/// A term, the prefix of its slice names and whether it is stacked in the history.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    term: InputTerm,
    prefix: &'static str,
    stacked: bool,
}

impl Entry {
    /// The term's named slices (before the prefix).
    fn slices(&self, task: &ObsSchema) -> Vec<(String, usize)> {
        match self.term {
            InputTerm::Proprio { .. } => proprio_schema().iter().map(|(n, l)| (n.to_string(), *l)).collect(),
            InputTerm::BaseLinVel { .. } => vec![("lin_vel".to_string(), 3)],
            InputTerm::Task => task.slices.iter().map(|s| (s.name.clone(), s.len)).collect(),
        }
    }

    /// Appends the term's values.
    fn write(
        &self,
        proprio: &ProprioConfig,
        src: &mut InputSources<'_>,
        task: &dyn Observation,
        out: &mut Vec<f32>,
    ) {
        let s = src.snapshot;
        match self.term {
            InputTerm::Proprio { noisy } => {
                let start = out.len();
                out.resize(start + PROPRIO_DIM, 0.0);
                let noise: Option<&mut dyn rand::RngCore> = if noisy { Some(&mut *src.noise) } else { None };
                write_proprio(s, proprio, src.stale_feet, noise, &mut out[start..]);
            }
            InputTerm::BaseLinVel { scale } => {
                out.extend_from_slice((s.base.lin_vel_local() * scale).as_slice())
            }
            InputTerm::Task => {
                let estimates = src.objects.estimates(s, &mut *src.noise);
                task.write(s, &estimates, out);
            }
        }
    }
}

/// One input (the actor's or the critic's): its terms, the history they are stacked in and the
/// proprioception settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyInput {
    entries: Vec<Entry>,
    history_length: usize,
    proprio: ProprioConfig,
}

impl PolicyInput {
    /// The actor's input (spec §2.1–§2.2): noisy proprioception stacked over `history_length`
    /// steps, and the task's observation through the masks, in every history slot
    /// (`task_in_history`, the paper) or once after the history (the release).
    pub fn actor(history_length: usize, proprio: ProprioConfig, task_in_history: bool) -> Self {
        let entries = vec![
            Entry { term: InputTerm::Proprio { noisy: true }, prefix: "", stacked: true },
            Entry { term: InputTerm::Task, prefix: "task.", stacked: task_in_history },
        ];
        Self { entries, history_length, proprio }
    }

    /// The critic's privileged input (spec §2.3): clean proprioception, the scaled pelvis
    /// velocity and the task's observation of the true poses, current step only.
    pub fn critic(proprio: ProprioConfig, lin_vel_scale: f32) -> Self {
        let entries = vec![
            Entry { term: InputTerm::Proprio { noisy: false }, prefix: "clean.", stacked: false },
            Entry { term: InputTerm::BaseLinVel { scale: lin_vel_scale }, prefix: "", stacked: false },
            Entry { term: InputTerm::Task, prefix: "true.", stacked: false },
        ];
        // Nothing is stacked: the history holds no slot.
        Self { entries, history_length: 0, proprio }
    }

    /// Frames in the history.
    pub fn history_length(&self) -> usize {
        self.history_length
    }

    /// Width of one history frame (the stacked terms) for a task observation `task`.
    pub fn frame_width(&self, task: &ObsSchema) -> usize {
        self.entries.iter().filter(|e| e.stacked).flat_map(|e| e.slices(task)).map(|(_, l)| l).sum()
    }

    /// The named slices, in order: each history slot oldest first (`history[t-k].…`), then the
    /// terms written once.
    pub fn schema(&self, task: &ObsSchema) -> ObsSchema {
        let mut out = Vec::new();
        for k in 0..self.history_length {
            let age = self.history_length - 1 - k;
            for e in self.entries.iter().filter(|e| e.stacked) {
                for (name, len) in e.slices(task) {
                    out.push((format!("history[t-{age}].{}{name}", e.prefix), len));
                }
            }
        }
        for e in self.entries.iter().filter(|e| !e.stacked) {
            out.extend(e.slices(task).into_iter().map(|(name, len)| (format!("{}{name}", e.prefix), len)));
        }
        ObsSchema::new(out)
    }

    /// Appends this step's history frame (the stacked terms).
    pub fn write_stacked(&self, src: &mut InputSources<'_>, task: &dyn Observation, out: &mut Vec<f32>) {
        for e in self.entries.iter().filter(|e| e.stacked) {
            e.write(&self.proprio, src, task, out);
        }
    }

    /// Appends this step's values of the terms written once.
    pub fn write_current(&self, src: &mut InputSources<'_>, task: &dyn Observation, out: &mut Vec<f32>) {
        for e in self.entries.iter().filter(|e| !e.stacked) {
            e.write(&self.proprio, src, task, out);
        }
    }

    /// The whole input: the history's frames oldest first, then `current`
    /// ([`PolicyInput::write_current`]).
    pub fn assemble(&self, history: &super::ObsHistory, current: &[f32]) -> Vec<f32> {
        let mut out = Vec::with_capacity(history.flat_width() + current.len());
        history.extend_flat(&mut out);
        out.extend_from_slice(current);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::ObsHistory;
    use crate::profile::Profile;
    use crate::task::test_support::resting_snapshot;
    use crate::task::{EstimateState, estimate_in_base};
    use rand::SeedableRng;

    /// A two-slice task observation: the first estimate's position, then the step counter.
    struct Probe;

    impl Observation for Probe {
        fn schema(&self) -> ObsSchema {
            ObsSchema::new(vec![("obj_pos".to_string(), 3), ("step".to_string(), 1)])
        }

        fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
            out.extend_from_slice(objects[0].pose.translation.vector.as_slice());
            out.push(s.step as f32);
        }
    }

    /// Every object where the torso is, fine (a stand-in for the true poses).
    struct AtTorso;

    impl ObjectSource for AtTorso {
        fn estimates(&mut self, s: &Snapshot, _: &mut dyn rand::RngCore) -> Vec<ObjectEstimate> {
            vec![estimate_in_base(s, &s.links.torso, EstimateState::Fine, 0.0)]
        }
    }

    fn values(input: &PolicyInput, s: &Snapshot) -> Vec<f32> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut objects = AtTorso;
        let mut src = InputSources { snapshot: s, stale_feet: None, objects: &mut objects, noise: &mut rng };
        let mut frame = Vec::new();
        input.write_stacked(&mut src, &Probe, &mut frame);
        let mut current = Vec::new();
        input.write_current(&mut src, &Probe, &mut current);
        let mut history = ObsHistory::new(input.history_length(), frame.len());
        history.reset(&frame);
        input.assemble(&history, &current)
    }

    /// The names, sizes and values come from the same list: the schema's width is the width of
    /// what is written, for both layouts of the actor and for the critic.
    #[test]
    fn schema_and_values_agree_for_every_layout() {
        let proprio = ProprioConfig::for_profile(Profile::Paper);
        let mut s = resting_snapshot();
        s.step = 7;
        for (input, history_slices) in [
            (PolicyInput::actor(5, proprio.clone(), true), 5 * 8),
            (PolicyInput::actor(6, proprio.clone(), false), 6 * 6),
            (PolicyInput::critic(proprio.clone(), 2.0), 0),
        ] {
            let schema = input.schema(&Probe.schema());
            let v = values(&input, &s);
            assert_eq!(schema.dim(), v.len(), "{schema:?}");
            let stacked = schema.slices.iter().filter(|x| x.name.starts_with("history[")).count();
            assert_eq!(stacked, history_slices);
            // The step counter sits where its name says.
            let (at, len) = schema
                .find(if input.history_length() == 5 { "history[t-0].task.step" } else { "task.step" })
                .or_else(|| schema.find("true.step"))
                .unwrap();
            assert_eq!((len, v[at]), (1, 7.0));
        }
    }

    #[test]
    fn the_critic_reads_the_scaled_pelvis_velocity_and_no_noise() {
        let proprio = ProprioConfig::for_profile(Profile::Paper);
        let mut s = resting_snapshot();
        s.base.lin_vel = Vec3::new(0.5, -0.25, 0.1);
        let critic = PolicyInput::critic(proprio.clone(), 2.0);
        let schema = critic.schema(&Probe.schema());
        let v = values(&critic, &s);
        let (at, _) = schema.find("lin_vel").unwrap();
        assert_eq!(&v[at..at + 3], &[1.0, -0.5, 0.2]);
        // Clean proprioception: the projected gravity of an upright pelvis, exactly.
        let (g, _) = schema.find("clean.projected_gravity").unwrap();
        assert_eq!(&v[g..g + 3], &[0.0, 0.0, -1.0]);
        // The actor's proprioception is noisy (the paper's noise is on by default).
        let actor = PolicyInput::actor(1, proprio, false);
        let a = values(&actor, &s);
        let (g, _) = actor.schema(&Probe.schema()).find("history[t-0].projected_gravity").unwrap();
        assert_ne!(&a[g..g + 3], &[0.0, 0.0, -1.0]);
    }
}

//! When the robot has sat on the bed: the event that starts the lying stage (paper r^lie's case
//! condition; release `_sit_duration`, spec §4.4). Once reached, the stage holds for the rest of
//! the episode ([`StageTracker`]).
//!
//! An episode that starts from a lieDown clip state under the paper's rule begins with the
//! stage the clip had reached by then ([`ClipStages`]): the rule latches on the moment the robot
//! sits, which a start past that moment never sees again (a lying pelvis-contact point is ≈ 6 cm
//! above the surface), so without it every lying start would be rewarded as if it had not sat.
//! The release's counter starts at 0 at every reset, as the release does.

use crate::scene::bed_seat;
use physhsi_core::config::{check_non_negative, check_positive};
use physhsi_core::motion::library::MotionLib;
use physhsi_core::sim::{G1Model, Link, NUM_JOINTS};
use physhsi_core::task::Snapshot;
use physhsi_math::Vec3;
use serde::{Deserialize, Serialize};

/// The stage value of an episode that has sat on the bed ([`Snapshot::stage`]).
pub const LYING: u32 = 1;

/// The rule that decides the robot has sat (`[task.stage]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum StageRule {
    /// The paper: the pelvis within `distance` (0.3 m) of the bed's reference point
    /// horizontally and the seat-level pelvis-contact point within `height` (0.05 m) of the lying
    /// surface, on one step. The paper writes the height test with the base (Δz < 0.05 on the
    /// signed difference), which every robot standing near the bed passes and no seated pelvis
    /// (≈ 0.15 m above the seat) passes with |Δz|; the seat-level point is what sits on the bed.
    Paper {
        /// Horizontal pelvis–bed distance (m).
        distance: f32,
        /// |bed height − pelvis-contact height| (m).
        height: f32,
    },
    /// The release: a counter of steps (not necessarily consecutive) with the pelvis-contact
    /// point within `distance` (0.3 m, 3-D) of the bed point and within `height` (0.1 m) of its
    /// height; sat once it exceeds `steps` (50, one second).
    Counter {
        /// 3-D pelvis-contact–bed distance (m).
        distance: f32,
        /// |bed height − pelvis-contact height| (m).
        height: f32,
        /// Steps the counter must exceed.
        steps: u32,
    },
}

impl StageRule {
    /// The paper's rule.
    pub fn paper() -> Self {
        Self::Paper { distance: 0.3, height: 0.05 }
    }

    /// The release's counter.
    pub fn official() -> Self {
        Self::Counter { distance: 0.3, height: 0.1, steps: 50 }
    }

    /// Checks the thresholds, naming the key under `section`.
    pub fn validate(&self, section: &str) -> anyhow::Result<()> {
        let (distance, height) = match self {
            Self::Paper { distance, height } => (*distance, *height),
            Self::Counter { distance, height, steps } => {
                if *steps == 0 {
                    anyhow::bail!("{section}.steps = 0: expected at least 1 step");
                }
                (*distance, *height)
            }
        };
        check_positive([(format!("{section}.distance").as_str(), distance)])?;
        check_non_negative([(format!("{section}.height").as_str(), height)])
    }

    /// Whether `s` counts toward the stage: the rule's position test on this step.
    fn on_seat(&self, s: &Snapshot) -> bool {
        bed_seat(s).is_some_and(|(seat, _)| self.holds(s.base.pos, s.links.pelvis_contact.pos, seat))
    }

    /// The rule's position test for a pelvis at `pelvis` with its contact point at `contact`,
    /// the bed's reference point at `seat`.
    fn holds(&self, pelvis: Vec3, contact: Vec3, seat: Vec3) -> bool {
        match self {
            Self::Paper { distance, height } => {
                (seat - pelvis).xy().norm() < *distance && (seat.z - contact.z).abs() < *height
            }
            Self::Counter { distance, height, .. } => {
                (contact - seat).norm() <= *distance && (seat.z - contact.z).abs() <= *height
            }
        }
    }
}

/// The stage memory of one episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageTracker {
    steps_on_seat: u32,
    lying: bool,
}

impl StageTracker {
    /// Forgets the episode (a reset).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Reads the state a step reached.
    pub fn advance(&mut self, rule: &StageRule, s: &Snapshot) {
        self.count(rule, rule.on_seat(s));
    }

    fn count(&mut self, rule: &StageRule, on_seat: bool) {
        if on_seat {
            self.steps_on_seat += 1;
        }
        self.lying |= match rule {
            StageRule::Paper { .. } => self.steps_on_seat > 0,
            StageRule::Counter { steps, .. } => self.steps_on_seat > *steps,
        };
    }

    /// The stage reached: 0 before sitting, [`LYING`] after.
    pub fn stage(&self) -> u32 {
        if self.lying { LYING } else { 0 }
    }
}

/// The rule's position test along each lieDown clip, one flag per control step from the clip's
/// start (the pelvis-contact point from the model's forward kinematics of the clip's joints).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClipStages {
    /// Per library clip; empty for clips of other skills.
    on_seat: Vec<Vec<bool>>,
    dt: f32,
}

impl ClipStages {
    /// The flags of every clip of skill `skill` in `lib`, at control steps of `dt` seconds.
    pub fn new(rule: &StageRule, lib: &MotionLib, model: &G1Model, skill: usize, dt: f32) -> Self {
        let on_seat = (0..lib.clips().len())
            .map(|clip| {
                if lib.clips()[clip].skill != skill {
                    return Vec::new();
                }
                let steps = (lib.duration(clip) / dt).floor() as usize;
                (0..=steps)
                    .map(|k| {
                        let at = lib.state(clip, k as f32 * dt, true);
                        let Some(bed) = at.object else { return false };
                        let mut q = [0.0; NUM_JOINTS];
                        q.copy_from_slice(&at.joint_pos);
                        let (offset, _) = model.link_pose_in_pelvis(Link::PelvisContact, &q);
                        rule.holds(at.root_pos, at.root_pos + at.root_rot * offset, bed.pos)
                    })
                    .collect()
            })
            .collect();
        Self { on_seat, dt }
    }

    /// The stage memory of an episode that starts at `time` s into `clip`: under the paper's
    /// rule, what the clip had reached by then; under the release's counter, none.
    pub fn tracker_at(&self, rule: &StageRule, clip: usize, time: f32) -> StageTracker {
        let mut tracker = StageTracker::default();
        if let (StageRule::Paper { .. }, Some(flags)) = (rule, self.on_seat.get(clip)) {
            let before = ((time / self.dt).floor() as usize).min(flags.len());
            for &f in &flags[..before] {
                tracker.count(rule, f);
            }
        }
        tracker
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_bed;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_math::Vec3;

    /// The bed's reference point at (0, 0, 0.4); the pelvis-contact point at `pc`, the pelvis
    /// 0.15 m above it.
    fn at(pc: Vec3) -> Snapshot {
        let mut s = test_bed(resting_snapshot(), Vec3::new(0.0, 0.0, 0.4), 0.0);
        s.links.pelvis_contact.pos = pc;
        s.base.pos = pc + Vec3::new(0.0, 0.0, 0.15);
        s
    }

    #[test]
    fn the_paper_rule_latches_on_the_first_seated_step() {
        let rule = StageRule::paper();
        let mut t = StageTracker::default();
        // Standing 0.2 m from the point: the contact point is 0.4 m above the bed.
        t.advance(&rule, &at(Vec3::new(0.2, 0.0, 0.8)));
        assert_eq!(t.stage(), 0);
        // Sitting 0.2 m from the point, contact point 3 cm above the surface.
        t.advance(&rule, &at(Vec3::new(0.2, 0.0, 0.43)));
        assert_eq!(t.stage(), LYING);
        // Lying (contact point below the surface level, pelvis moved): the stage holds.
        t.advance(&rule, &at(Vec3::new(0.5, 0.0, 0.3)));
        assert_eq!(t.stage(), LYING);
        t.reset();
        assert_eq!(t.stage(), 0);
        // 0.31 m away horizontally: not on the seat.
        t.advance(&rule, &at(Vec3::new(0.31, 0.0, 0.42)));
        assert_eq!(t.stage(), 0);
    }

    #[test]
    fn the_release_counter_needs_more_than_fifty_steps_not_necessarily_in_a_row() {
        let rule = StageRule::official();
        let mut t = StageTracker::default();
        let seated = at(Vec3::new(0.1, 0.1, 0.45));
        let away = at(Vec3::new(1.0, 0.0, 0.45));
        for _ in 0..30 {
            t.advance(&rule, &seated);
        }
        t.advance(&rule, &away);
        for _ in 0..20 {
            t.advance(&rule, &seated);
        }
        assert_eq!(t.stage(), 0, "50 seated steps do not exceed 50");
        t.advance(&rule, &seated);
        assert_eq!(t.stage(), LYING);
        // The counter's distance is 3-D: 0.29 m above the point is within it but fails the
        // 0.1 m height test.
        let mut t = StageTracker::default();
        for _ in 0..60 {
            t.advance(&rule, &at(Vec3::new(0.0, 0.0, 0.69)));
        }
        assert_eq!(t.stage(), 0);
    }

    #[test]
    fn a_start_inside_a_clip_resumes_the_clips_stage_under_the_paper_rule_only() {
        let stages = ClipStages { on_seat: vec![vec![false, false, true, false], Vec::new()], dt: 0.02 };
        let paper = StageRule::paper();
        assert_eq!(stages.tracker_at(&paper, 0, 0.03).stage(), 0, "before the seated step");
        assert_eq!(stages.tracker_at(&paper, 0, 0.07).stage(), LYING, "after it");
        assert_eq!(stages.tracker_at(&paper, 1, 5.0).stage(), 0, "a clip of another skill");
        assert_eq!(stages.tracker_at(&StageRule::official(), 0, 0.07).stage(), 0, "the release resets");
    }
}

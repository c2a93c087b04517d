//! Config overrides the object tasks share ([`crate::task::Task::default_overrides`],
//! [`crate::task::Task::evaluation_overrides`]).

use crate::profile::Profile;

/// The release's style weight `amp_coef` (spec, Key numbers) under the official profile; the
/// paper profile keeps the learner's default.
pub fn official_style_weight(profile: Profile, amp_coef: f32) -> Vec<String> {
    match profile {
        Profile::Official => vec![format!("learn.reward.style.value={amp_coef}")],
        Profile::Paper => Vec::new(),
    }
}

/// The paper's evaluation starts: every episode from the default pose, at rest (the release's
/// random root velocity at a default reset, U(±0.5) m/s and rad/s, is training-time
/// randomization, not part of the task). For tasks whose reference starts are a
/// [`super::hybrid_rsi::HybridRsi`] whose probability is the config key `reference_probability`
/// (e.g. `task.rsi.reference_probability`).
pub fn default_pose_starts(reference_probability: &str) -> Vec<String> {
    vec![format!("{reference_probability}=0.0"), "env.reset.default_root_velocity=0.0".into()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_style_weight_is_set_only_under_the_official_profile() {
        assert_eq!(official_style_weight(Profile::Official, 0.35), ["learn.reward.style.value=0.35"]);
        assert!(official_style_weight(Profile::Paper, 0.35).is_empty());
    }
}

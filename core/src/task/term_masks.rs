//! The masks of the objects a task's observation terms declare ([`Observation::objects`]),
//! held per environment: [`TaskBuild::observation`](super::TaskBuild::observation) wraps the
//! task's per-env part so that its [`TaskEnv::observed_objects`] are the terms' objects, each
//! through a mask of its own made by the term's [`ObservedObject::mask`]. The generic env,
//! evaluation and deployment then read them as they read any task's objects.

use super::{Mask, ObservedObject, Snapshot, TaskEnv, Termination};
use physhsi_math::Vec3;
use physhsi_motion::features::ObjectPose;
use physhsi_sim::World;
use rand_chacha::ChaCha8Rng;

/// A task's per-env part with the masks of its observation terms' objects.
pub(crate) struct TermMaskedEnv {
    inner: Box<dyn TaskEnv>,
    masks: Vec<(String, Box<dyn Mask>)>,
}

impl TermMaskedEnv {
    /// `inner` with one fresh mask per object of `objects`; an error when `inner` declares
    /// observed objects of its own as well (they would be read twice, in an undefined order).
    pub(crate) fn wrap(
        mut inner: Box<dyn TaskEnv>,
        objects: &[ObservedObject],
    ) -> anyhow::Result<Box<dyn TaskEnv>> {
        let own: Vec<String> = inner.observed_objects().into_iter().map(|(n, _)| n.to_string()).collect();
        anyhow::ensure!(
            own.is_empty(),
            "the task's observation terms declare the objects {:?} and its TaskEnv::observed_objects declares {own:?}: declare them in one place (the terms, Observation::objects)",
            objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>()
        );
        let masks = objects.iter().map(|o| (o.name.clone(), (o.mask)())).collect();
        Ok(Box::new(Self { inner, masks }))
    }
}

impl TaskEnv for TermMaskedEnv {
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()> {
        self.inner.build_scene(world)
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        self.inner.reset(world, rng)
    }

    fn observed_objects(&mut self) -> Vec<(&str, &mut dyn Mask)> {
        self.masks.iter_mut().map(|(name, mask)| (name.as_str(), mask.as_mut() as &mut dyn Mask)).collect()
    }

    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose> {
        self.inner.amp_object(s)
    }

    fn amp_marker(&self, s: &Snapshot) -> Option<Vec3> {
        self.inner.amp_marker(s)
    }

    fn advance(&mut self, s: &Snapshot) {
        self.inner.advance(s)
    }

    fn stage(&self) -> u32 {
        self.inner.stage()
    }

    fn task_state(&self) -> Vec<f32> {
        self.inner.task_state()
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        self.inner.termination(s)
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        self.inner.info(s, out)
    }

    fn success(&self, s: &Snapshot) -> Option<bool> {
        self.inner.success(s)
    }

    fn tracked_clip(&self) -> Option<(usize, f32)> {
        self.inner.tracked_clip()
    }

    fn started_from_reference(&self) -> bool {
        self.inner.started_from_reference()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::kit::object_mask::{ObjectMaskConfig, StaticObjectMask};
    use crate::task::test_support::resting_snapshot;

    /// A per-env part that may declare one object of its own and reports a fixed stage.
    struct Part {
        own: Option<StaticObjectMask>,
    }

    impl TaskEnv for Part {
        fn build_scene(&mut self, _world: &mut World) -> anyhow::Result<()> {
            Ok(())
        }
        fn reset(&mut self, _world: &mut World, _rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
            Ok(())
        }
        fn observed_objects(&mut self) -> Vec<(&str, &mut dyn Mask)> {
            self.own.iter_mut().map(|m| ("chair", m as &mut dyn Mask)).collect()
        }
        fn amp_object(&self, _s: &Snapshot) -> Option<ObjectPose> {
            None
        }
        fn stage(&self) -> u32 {
            7
        }
        fn termination(&self, s: &Snapshot) -> Option<Termination> {
            (s.base.pos.z < 0.3).then_some("low")
        }
        fn info(&self, _s: &Snapshot, out: &mut [f32]) {
            out[0] = 42.0;
        }
        fn success(&self, _s: &Snapshot) -> Option<bool> {
            Some(true)
        }
    }

    fn objects() -> Vec<ObservedObject> {
        let mask = StaticObjectMask::factory(ObjectMaskConfig::paper());
        vec![ObservedObject::new("chair", mask.clone()), ObservedObject::new("target", mask)]
    }

    #[test]
    fn the_wrapped_part_observes_the_terms_objects_and_answers_as_the_task_does() {
        let mut env = TermMaskedEnv::wrap(Box::new(Part { own: None }), &objects()).unwrap();
        let names: Vec<_> = env.observed_objects().into_iter().map(|(n, _)| n.to_string()).collect();
        assert_eq!(names, ["chair", "target"]);
        let mut s = resting_snapshot();
        let mut info = [0.0];
        env.info(&s, &mut info);
        assert_eq!((env.stage(), info[0], env.success(&s)), (7, 42.0, Some(true)));
        assert_eq!(env.termination(&s), None);
        s.base.pos.z = 0.2;
        assert_eq!(env.termination(&s), Some("low"));
    }

    #[test]
    fn objects_declared_by_the_terms_and_by_the_part_are_refused() {
        let own = Some(StaticObjectMask::new(ObjectMaskConfig::paper()));
        let err = TermMaskedEnv::wrap(Box::new(Part { own }), &objects()).err().unwrap().to_string();
        assert!(err.contains("\"chair\", \"target\"") && err.contains("one place"), "{err}");
    }

    #[test]
    fn the_build_wraps_the_parts_once_with_the_last_observation_given() {
        use crate::task::TaskBuild;
        use crate::task::kit::object_observation::{ObjectPoseObservation, ObjectPositionObservation};
        let mask = StaticObjectMask::factory(ObjectMaskConfig::paper());
        let build = TaskBuild::new(10.0, |_| Ok(Box::new(Part { own: None }) as _))
            .observation(ObjectPoseObservation::new("chair", mask.clone()), true)
            .observation(ObjectPositionObservation::new("marker", mask), true);
        let mut env = (build.make_env)(0).unwrap();
        let names: Vec<_> = env.observed_objects().into_iter().map(|(n, _)| n.to_string()).collect();
        assert_eq!(names, ["marker"]);
    }
}

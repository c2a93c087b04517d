//! Odometry inputs: timestamped poses of the current base in the start frame, and a short
//! history that gives the pose at an arbitrary (image) timestamp.
//!
//! On the robot these come from FAST-LIO (paper §IV-A); in simulation from
//! `physhsi-sensors`' drifting odometry. Timestamps are seconds on the clock the images use.

use crate::error::PerceptionError;
use crate::se3::{Pose, interpolate, require_finite};
use std::collections::VecDeque;

/// One odometry reading: `T_{b_0}^{b_t}`, the pose of the base at `stamp` in the start frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometrySample {
    /// Time of the reading (seconds).
    pub stamp: f64,
    /// Pose of `base_t` in `base_0`.
    pub pose: Pose,
}

impl OdometrySample {
    /// A sample, rejecting a non-finite timestamp or pose.
    pub fn new(stamp: f64, pose: Pose) -> Result<Self, PerceptionError> {
        if !stamp.is_finite() {
            return Err(PerceptionError::NonMonotonicStamp {
                what: "odometry",
                previous: f64::NEG_INFINITY,
                got: stamp,
            });
        }
        let pose = require_finite("odometry pose", &pose)?;
        Ok(Self { stamp, pose })
    }
}

/// The recent odometry, oldest first, with interpolation at any timestamp in its span.
///
/// Samples must arrive with strictly increasing timestamps. Samples older than `window` seconds
/// behind the newest are dropped. A query before the oldest sample returns the oldest pose; a
/// query after the newest returns the newest (odometry is not extrapolated: with latency, the
/// estimate lags by that latency, as it does on the robot).
#[derive(Debug, Clone)]
pub struct OdometryHistory {
    window: f64,
    samples: VecDeque<OdometrySample>,
}

impl OdometryHistory {
    /// An empty history keeping `window` seconds of samples.
    pub fn new(window: f64) -> Result<Self, PerceptionError> {
        if !(window.is_finite() && window > 0.0) {
            return Err(PerceptionError::InvalidParameter {
                field: "odometry history window",
                value: format!("{window} s"),
                expected: "a finite duration > 0 s",
            });
        }
        Ok(Self { window, samples: VecDeque::new() })
    }

    /// Appends a sample; its timestamp must be later than the newest one.
    pub fn push(&mut self, sample: OdometrySample) -> Result<(), PerceptionError> {
        let sample = OdometrySample::new(sample.stamp, sample.pose)?;
        if let Some(last) = self.samples.back()
            && sample.stamp <= last.stamp
        {
            return Err(PerceptionError::NonMonotonicStamp {
                what: "odometry",
                previous: last.stamp,
                got: sample.stamp,
            });
        }
        self.samples.push_back(sample);
        while let Some(front) = self.samples.front() {
            if sample.stamp - front.stamp > self.window && self.samples.len() > 2 {
                self.samples.pop_front();
            } else {
                break;
            }
        }
        Ok(())
    }

    /// The newest sample, if any.
    pub fn latest(&self) -> Option<&OdometrySample> {
        self.samples.back()
    }

    /// `T_{b_0}^{b_t}` at `stamp`, interpolated between the neighbouring samples and clamped to
    /// the span of the history; `None` when the history is empty.
    pub fn pose_at(&self, stamp: f64) -> Option<Pose> {
        let first = self.samples.front()?;
        let last = self.samples.back()?;
        if stamp <= first.stamp {
            return Some(first.pose);
        }
        if stamp >= last.stamp {
            return Some(last.pose);
        }
        let after = self.samples.partition_point(|s| s.stamp < stamp);
        let (a, b) = (&self.samples[after - 1], &self.samples[after]);
        let s = ((stamp - a.stamp) / (b.stamp - a.stamp)) as f32;
        Some(interpolate(&a.pose, &b.pose, s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::se3::{pose_from, position_error};
    use nalgebra::{UnitQuaternion, Vector3};

    fn at_x(x: f32) -> Pose {
        pose_from(Vector3::new(x, 0.0, 0.0), UnitQuaternion::identity())
    }

    #[test]
    fn interpolates_between_samples_and_clamps_outside() {
        let mut h = OdometryHistory::new(10.0).unwrap();
        h.push(OdometrySample::new(1.0, at_x(0.0)).unwrap()).unwrap();
        h.push(OdometrySample::new(2.0, at_x(1.0)).unwrap()).unwrap();
        h.push(OdometrySample::new(4.0, at_x(2.0)).unwrap()).unwrap();
        assert!(position_error(&h.pose_at(1.5).unwrap(), &at_x(0.5)) < 1e-6);
        assert!(position_error(&h.pose_at(3.0).unwrap(), &at_x(1.5)) < 1e-6);
        assert!(position_error(&h.pose_at(0.0).unwrap(), &at_x(0.0)) < 1e-6);
        assert!(position_error(&h.pose_at(9.0).unwrap(), &at_x(2.0)) < 1e-6);
    }

    #[test]
    fn old_samples_leave_the_window() {
        let mut h = OdometryHistory::new(1.0).unwrap();
        for i in 0..20 {
            h.push(OdometrySample::new(0.1 * i as f64, at_x(i as f32)).unwrap()).unwrap();
        }
        // Only the last ~1 s (11 samples) remains; before it, the oldest kept pose is returned.
        assert!(h.samples.len() <= 12, "{}", h.samples.len());
        assert!(h.pose_at(0.0).unwrap().translation.x >= 8.0);
    }

    #[test]
    fn non_monotonic_and_non_finite_inputs_are_rejected() {
        let mut h = OdometryHistory::new(1.0).unwrap();
        h.push(OdometrySample::new(1.0, at_x(0.0)).unwrap()).unwrap();
        let err = h.push(OdometrySample { stamp: 1.0, pose: at_x(1.0) }).unwrap_err();
        assert!(err.to_string().contains("odometry timestamp 1 s"), "{err}");
        assert!(h.push(OdometrySample { stamp: 0.5, pose: at_x(1.0) }).is_err());
        assert!(OdometrySample::new(f64::NAN, at_x(0.0)).is_err());
        assert!(OdometrySample::new(2.0, at_x(f32::INFINITY)).is_err());
        assert!(h.push(OdometrySample { stamp: 2.0, pose: at_x(f32::NAN) }).is_err());
        assert!(OdometryHistory::new(0.0).is_err());
        assert!(OdometryHistory::new(1.0).unwrap().pose_at(0.0).is_none());
    }
}

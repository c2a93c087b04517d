//! Simulated LiDAR-inertial odometry with drift and latency.
//!
//! Model: the reported pose of `base_t` in `base_0` integrates the true motion between samples,
//! each increment corrupted in the body frame by a random walk in position (x, y and z
//! separately) and yaw, with standard deviations growing as √Δt. Each sample is released
//! `latency` seconds after the instant it describes.
//!
//! **Defaults: an assumption, not a measurement.** FAST-LIO2 (Xu et al., IEEE T-RO 2022) reports
//! end-to-end drift well below 1 % of the travelled distance on handheld and UAV sequences; we
//! know of no published figure for FAST-LIO on a walking G1 (foot impacts, a Mid-360 on the
//! torso). We assume a few centimetres over a 5 m, 10 s approach — about 1 % — i.e. 0.01 m/√s
//! per horizontal axis, 0.005 m/√s vertically and 0.1°/√s (0.00175 rad/√s) of yaw; odometry at the
//! Mid-360's 10 Hz scan rate with 30 ms of processing latency. All of these are configurable.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::PerceptionError;
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, pose_from, relative, require_finite};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;

/// Rates and noise of the simulated odometry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OdometryNoise {
    /// Samples per second.
    pub rate_hz: f64,
    /// Delay between the instant a sample describes and its release (seconds).
    pub latency_s: f64,
    /// Horizontal position random walk per axis (m/√s).
    pub position_walk: f32,
    /// Vertical position random walk (m/√s).
    pub vertical_walk: f32,
    /// Yaw random walk (rad/√s).
    pub yaw_walk: f32,
}

impl Default for OdometryNoise {
    /// The FAST-LIO-on-a-humanoid assumption of the module docs.
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            latency_s: 0.03,
            position_walk: 0.01,
            vertical_walk: 0.005,
            yaw_walk: 0.1f32.to_radians(),
        }
    }
}

impl OdometryNoise {
    /// Perfect odometry at `rate_hz` without latency.
    pub fn exact(rate_hz: f64) -> Self {
        Self { rate_hz, latency_s: 0.0, position_walk: 0.0, vertical_walk: 0.0, yaw_walk: 0.0 }
    }

    fn validated(self) -> Result<Self, PerceptionError> {
        let bad =
            |field, value: String, expected| PerceptionError::InvalidParameter { field, value, expected };
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(bad("odometry rate_hz", self.rate_hz.to_string(), "a rate > 0 Hz"));
        }
        if !(self.latency_s.is_finite() && self.latency_s >= 0.0) {
            return Err(bad("odometry latency_s", self.latency_s.to_string(), "a delay ≥ 0 s"));
        }
        for (field, v) in [
            ("odometry position_walk", self.position_walk),
            ("odometry vertical_walk", self.vertical_walk),
            ("odometry yaw_walk", self.yaw_walk),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, v.to_string(), "a finite standard deviation ≥ 0"));
            }
        }
        Ok(self)
    }
}

/// A drifting odometry source following one robot.
#[derive(Debug, Clone)]
pub struct DriftingOdometry {
    noise: OdometryNoise,
    rng: ChaCha8Rng,
    base_0_in_world: Pose,
    last_true: Pose,
    reported: Pose,
    next_sample: f64,
    last_stamp: Option<f64>,
    in_flight: VecDeque<(f64, OdometrySample)>,
}

impl DriftingOdometry {
    /// Starts at time `start` with the robot's true base pose `base_0_in_world` (the start frame
    /// of the odometry); `rng` drives the drift.
    pub fn new(
        noise: OdometryNoise,
        base_0_in_world: &Pose,
        start: f64,
        rng: ChaCha8Rng,
    ) -> Result<Self, PerceptionError> {
        let noise = noise.validated()?;
        let base_0_in_world = require_finite("odometry start pose", base_0_in_world)?;
        Ok(Self {
            noise,
            rng,
            base_0_in_world,
            last_true: Pose::identity(),
            reported: Pose::identity(),
            next_sample: start,
            last_stamp: None,
            in_flight: VecDeque::new(),
        })
    }

    /// The noise settings.
    pub fn noise(&self) -> &OdometryNoise {
        &self.noise
    }

    /// Advances to time `t` with the robot's true base pose, returning the samples released by
    /// then (oldest first). Call at the simulation rate (faster than the odometry rate): a sample
    /// is taken at the first call at or after each odometry period and stamped with that call's
    /// time.
    pub fn step(&mut self, t: f64, base_in_world: &Pose) -> Result<Vec<OdometrySample>, PerceptionError> {
        let base_in_world = require_finite("true base pose", base_in_world)?;
        if !t.is_finite() || self.last_stamp.is_some_and(|last| t < last) {
            return Err(PerceptionError::NonMonotonicStamp {
                what: "simulated odometry step",
                previous: self.last_stamp.unwrap_or(f64::NEG_INFINITY),
                got: t,
            });
        }
        if t + 1e-9 >= self.next_sample {
            let dt = self.last_stamp.map_or(0.0, |last| (t - last) as f32);
            let truth = relative(&self.base_0_in_world, &base_in_world);
            let increment = relative(&self.last_true, &truth);
            let mut walk = |sigma: f32| {
                let z: f32 = StandardNormal.sample(&mut self.rng);
                z * sigma * dt.sqrt()
            };
            let translation = Vector3::new(
                walk(self.noise.position_walk),
                walk(self.noise.position_walk),
                walk(self.noise.vertical_walk),
            );
            let yaw = walk(self.noise.yaw_walk);
            let error = pose_from(translation, UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw));
            self.reported = self.reported * increment * error;
            self.last_true = truth;
            self.last_stamp = Some(t);
            let sample = OdometrySample::new(t, self.reported)?;
            self.in_flight.push_back((t + self.noise.latency_s, sample));
            let period = 1.0 / self.noise.rate_hz;
            while self.next_sample <= t + 1e-9 {
                self.next_sample += period;
            }
        }
        let mut out = Vec::new();
        while let Some((release, _)) = self.in_flight.front() {
            if *release > t + 1e-9 {
                break;
            }
            if let Some((_, s)) = self.in_flight.pop_front() {
                out.push(s);
            }
        }
        Ok(out)
    }
}

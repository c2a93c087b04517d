//! Per-episode domain randomization: the paper's table (defaults) and the release's ranges
//! (`Profile::Official`, spec §6.4), sampled into [`EpisodeParams`] that a world applies at reset.
//!
//! Differences worth knowing:
//! * actuation offset: the paper says "U(−0.05, 0.05) rad", the release adds a torque bias of
//!   U(±0.05)·τ_max. Both are expressed as the torque bias of the PD law; a position offset δ is
//!   exactly the bias kp·Kp_f·δ·strength (the same as moving the PD target by δ).
//! * payload: the release draws U(−2, 5) kg but a bug overwrites it, so it never acts
//!   (`apply_payload = false` in the official profile reproduces that); the paper's U(−2, 2) kg
//!   is applied.
//! * robot friction: the release draws U(0.1, 1.5) per env; the paper lists none (fixed 1.0).
//! * not modelled: the release's link-mass scale U(0.8, 1.2) and robot restitution U(0, 1)
//!   (not in the paper's table).

use crate::config::Profile;
use crate::error::{Result, SimError};
use crate::model::{G1Model, JointArray, NUM_JOINTS};
use physhsi_math::Vec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A closed interval `[lo, hi]` sampled uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Lower bound.
    pub lo: f32,
    /// Upper bound.
    pub hi: f32,
}

impl Range {
    /// `[lo, hi]`.
    pub const fn new(lo: f32, hi: f32) -> Self {
        Self { lo, hi }
    }

    /// The one-point range `[v, v]`.
    pub const fn fixed(v: f32) -> Self {
        Self { lo: v, hi: v }
    }

    /// A uniform draw (consumes one random number even for a one-point range, so streams stay
    /// aligned when a range is switched off).
    pub fn sample(&self, rng: &mut impl Rng) -> f32 {
        let u: f32 = rng.random();
        self.lo + (self.hi - self.lo) * u
    }

    fn check(&self, field: &str) -> Result<()> {
        if self.lo.is_finite() && self.hi.is_finite() && self.lo <= self.hi {
            Ok(())
        } else {
            Err(SimError::config(field, format!("[{}, {}]", self.lo, self.hi), "finite bounds with lo ≤ hi"))
        }
    }
}

/// How the actuation offset is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OffsetMode {
    /// Position offset in rad, added to the PD target (the paper's wording).
    PositionRad,
    /// Torque bias as a fraction of the joint's effort limit (the release).
    EffortFraction,
}

/// Per-episode randomization ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DomainRandomization {
    /// Master switch: off gives nominal parameters ([`EpisodeParams::default`]).
    pub enabled: bool,
    /// Kp factor per joint.
    pub kp_factor: Range,
    /// Kd factor per joint.
    pub kd_factor: Range,
    /// Motor strength per joint.
    pub motor_strength: Range,
    /// Actuation offset per joint, in the unit of `offset_mode`.
    pub actuation_offset: Range,
    /// Unit of `actuation_offset`.
    pub offset_mode: OffsetMode,
    /// Payload added to the torso (kg).
    pub payload_kg: Range,
    /// Whether the payload acts (the release loses it to a bug).
    pub apply_payload: bool,
    /// Torso centre-of-mass shift per axis (m).
    pub com_shift_m: [Range; 3],
    /// Friction coefficient of every robot collider.
    pub friction: Range,
    /// Largest action delay in physics substeps (inclusive); drawn uniformly from 0..=max.
    pub max_action_delay: usize,
}

impl Default for DomainRandomization {
    fn default() -> Self {
        Self::for_profile(Profile::Paper)
    }
}

impl DomainRandomization {
    /// The paper's table (`Paper`) or the release's HSI-task ranges (`Official`, spec §6.4).
    pub fn for_profile(profile: Profile) -> Self {
        match profile {
            Profile::Paper => Self {
                enabled: true,
                kp_factor: Range::new(0.85, 1.15),
                kd_factor: Range::new(0.85, 1.15),
                motor_strength: Range::new(0.9, 1.1),
                actuation_offset: Range::new(-0.05, 0.05),
                offset_mode: OffsetMode::PositionRad,
                payload_kg: Range::new(-2.0, 2.0),
                apply_payload: true,
                com_shift_m: [Range::new(-0.05, 0.05); 3],
                friction: Range::fixed(1.0),
                max_action_delay: 4,
            },
            Profile::Official => Self {
                enabled: true,
                kp_factor: Range::new(0.9, 1.1),
                kd_factor: Range::new(0.9, 1.1),
                motor_strength: Range::new(0.9, 1.1),
                actuation_offset: Range::new(-0.05, 0.05),
                offset_mode: OffsetMode::EffortFraction,
                payload_kg: Range::new(-2.0, 5.0),
                apply_payload: false,
                com_shift_m: [Range::new(-0.1, 0.1); 3],
                friction: Range::new(0.1, 1.5),
                max_action_delay: 4,
            },
        }
    }

    /// Checks the ranges; the error names the key.
    pub fn validate(&self) -> Result<()> {
        self.kp_factor.check("domain_randomization.kp_factor")?;
        self.kd_factor.check("domain_randomization.kd_factor")?;
        self.motor_strength.check("domain_randomization.motor_strength")?;
        self.actuation_offset.check("domain_randomization.actuation_offset")?;
        self.payload_kg.check("domain_randomization.payload_kg")?;
        for (i, r) in self.com_shift_m.iter().enumerate() {
            r.check(&format!("domain_randomization.com_shift_m[{i}]"))?;
        }
        self.friction.check("domain_randomization.friction")?;
        if self.friction.lo < 0.0 {
            return Err(SimError::config(
                "domain_randomization.friction",
                self.friction.lo,
                "a friction ≥ 0",
            ));
        }
        Ok(())
    }

    /// Draws one episode's parameters. The model supplies kp (position offsets) and effort
    /// limits (effort-fraction offsets). Draw order is fixed, so a seed fixes the result.
    pub fn sample(&self, model: &G1Model, rng: &mut impl Rng) -> EpisodeParams {
        if !self.enabled {
            return EpisodeParams::default();
        }
        let per_joint = |r: &Range, rng: &mut _| -> JointArray {
            let mut out = [0.0; NUM_JOINTS];
            for v in out.iter_mut() {
                *v = r.sample(rng);
            }
            out
        };
        let kp_factor = per_joint(&self.kp_factor, rng);
        let kd_factor = per_joint(&self.kd_factor, rng);
        let motor_strength = per_joint(&self.motor_strength, rng);
        let raw_offset = per_joint(&self.actuation_offset, rng);
        let joints = model.joints();
        let actuation_offset = std::array::from_fn(|i| match self.offset_mode {
            OffsetMode::PositionRad => joints[i].kp * kp_factor[i] * raw_offset[i] * motor_strength[i],
            OffsetMode::EffortFraction => joints[i].effort * raw_offset[i],
        });
        let payload = self.payload_kg.sample(rng);
        let com_shift = Vec3::new(
            self.com_shift_m[0].sample(rng),
            self.com_shift_m[1].sample(rng),
            self.com_shift_m[2].sample(rng),
        );
        let friction = self.friction.sample(rng);
        let action_delay = rng.random_range(0..=self.max_action_delay);
        EpisodeParams {
            kp_factor,
            kd_factor,
            motor_strength,
            actuation_offset,
            position_offset_rad: (self.offset_mode == OffsetMode::PositionRad).then_some(raw_offset),
            action_delay,
            friction,
            payload_kg: if self.apply_payload { payload } else { 0.0 },
            com_shift,
        }
    }
}

/// The physical parameters of one episode, applied by [`crate::World::set_episode_params`].
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeParams {
    /// Kp factor per joint.
    pub kp_factor: JointArray,
    /// Kd factor per joint.
    pub kd_factor: JointArray,
    /// Motor strength per joint (multiplies the PD torque before the offset).
    pub motor_strength: JointArray,
    /// Torque bias per joint (N·m), added after the strength factor, before clipping.
    pub actuation_offset: JointArray,
    /// The same offset as a position offset of the PD target (rad), when it was drawn as one
    /// (`OffsetMode::PositionRad`; `actuation_offset` is it at the nominal gains). A robot
    /// command with other gains ([`crate::World::step_motors`]) shifts its target by it, so a
    /// damped joint (kp = 0) feels no bias; `None`: the offset is a torque bias at any gains.
    pub position_offset_rad: Option<JointArray>,
    /// Action delay in physics substeps (must be < the delay buffer length).
    pub action_delay: usize,
    /// Friction coefficient of every robot collider.
    pub friction: f32,
    /// Mass added to the torso (kg).
    pub payload_kg: f32,
    /// Shift of the torso's centre of mass (m, torso frame).
    pub com_shift: Vec3,
}

impl Default for EpisodeParams {
    /// Nominal parameters: factors 1, no offset, no delay, friction 1.0, no payload, no shift.
    fn default() -> Self {
        Self {
            kp_factor: [1.0; NUM_JOINTS],
            kd_factor: [1.0; NUM_JOINTS],
            motor_strength: [1.0; NUM_JOINTS],
            actuation_offset: [0.0; NUM_JOINTS],
            position_offset_rad: None,
            action_delay: 0,
            friction: 1.0,
            payload_kg: 0.0,
            com_shift: Vec3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_carry_their_tables() {
        let p = DomainRandomization::for_profile(Profile::Paper);
        let o = DomainRandomization::for_profile(Profile::Official);
        assert_eq!(p.kp_factor, Range::new(0.85, 1.15));
        assert_eq!(o.kp_factor, Range::new(0.9, 1.1));
        assert_eq!(p.payload_kg, Range::new(-2.0, 2.0));
        assert_eq!(o.payload_kg, Range::new(-2.0, 5.0));
        assert_eq!(p.com_shift_m[0], Range::new(-0.05, 0.05));
        assert_eq!(o.offset_mode, OffsetMode::EffortFraction);
        assert_eq!(p.offset_mode, OffsetMode::PositionRad);
        p.validate().unwrap();
        o.validate().unwrap();
    }

    #[test]
    fn inverted_range_is_rejected_by_name() {
        let d = DomainRandomization { kd_factor: Range::new(1.2, 0.8), ..Default::default() };
        let e = d.validate().unwrap_err().to_string();
        assert!(e.contains("kd_factor"), "{e}");
    }
}

//! Simulator settings: time step, actuation constants, contact/solver tuning, blow-up thresholds.
//!
//! Every default comes from the release (spec `official_implementation.md` §1.1–§1.2) where it
//! exists; the rapier tuning (solver iterations, friction model) is this project's choice and is
//! measured in `docs/simulation.md`. The config deserializes from TOML with missing keys taking
//! their defaults, and [`SimConfig::validate`] names any out-of-range key.

use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};

pub use physhsi_profile::Profile;

/// Tangential friction model of rapier's contact solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// One Coulomb constraint per manifold plus twist friction (rapier's default, cheaper).
    Simplified,
    /// One Coulomb cone per contact point.
    Coulomb,
}

/// How the PD law of every joint is integrated over a physics substep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PdIntegration {
    /// The release's law: the torque is computed from the state at the start of the substep,
    /// clipped to the effort limit and applied as a constant torque (stable only for small steps).
    Explicit,
    /// Backward Euler: the stiffness and damping act at the end of the substep through rapier's
    /// implicit joint springs and damping (the full mass matrix gains dt·kd + dt²·kp on each
    /// joint's diagonal). A joint whose start-of-substep torque exceeds its effort limit takes the
    /// clipped explicit torque for that substep instead.
    Implicit,
}

impl std::str::FromStr for PdIntegration {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "explicit" => Ok(Self::Explicit),
            "implicit" => Ok(Self::Implicit),
            other => Err(format!("PD integration {other:?}: expected \"explicit\" or \"implicit\"")),
        }
    }
}

/// Thresholds that declare a world blown up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlowUpThresholds {
    /// Largest plausible |q̇| of any joint (rad/s); the URDF's fastest joint is 37 rad/s.
    pub max_joint_velocity: f32,
    /// Largest plausible pelvis linear speed (m/s).
    pub max_root_linear_velocity: f32,
    /// Largest plausible pelvis angular speed (rad/s).
    pub max_root_angular_velocity: f32,
    /// Pelvis height below which the robot has fallen through the ground (m).
    pub min_pelvis_height: f32,
    /// Deepest tolerated contact penetration (m).
    pub max_penetration: f32,
}

impl Default for BlowUpThresholds {
    fn default() -> Self {
        Self {
            max_joint_velocity: 100.0,
            max_root_linear_velocity: 50.0,
            max_root_angular_velocity: 100.0,
            min_pelvis_height: -0.5,
            max_penetration: 0.1,
        }
    }
}

/// Settings of one simulated world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics substep (s); release 0.005.
    pub dt: f32,
    /// Substeps per policy step; release 4 (50 Hz policy).
    pub decimation: usize,
    /// PD target = default pose + `action_scale`·action; release 0.25.
    pub action_scale: f32,
    /// Reflected rotor inertia added to every joint DoF (kg·m²); release 0.01.
    pub armature: f32,
    /// Gravity along −z (m/s²).
    pub gravity: f32,
    /// Friction of the ground plane; release 0.9.
    pub ground_friction: f32,
    /// Nominal friction of robot and object colliders (IsaacGym's default shape friction, 1.0);
    /// per-episode robot friction comes from the episode parameters.
    pub default_friction: f32,
    /// How the PD law is integrated; the release's law is `explicit`. `implicit` is measured by
    /// `physhsi data step-fidelity` (`docs/simulation.md`).
    pub pd_integration: PdIntegration,
    /// Length of the action-delay ring buffer, pushed every substep; release 5 (HSI tasks) so
    /// the delay is 0–4 substeps.
    pub delay_buffer_len: usize,
    /// Pelvis height of the default (and blow-up reset) root pose (m); release 0.8.
    pub default_root_height: f32,
    /// rapier solver iterations per substep (each one is a small substep; cost is linear in it).
    pub solver_iterations: usize,
    /// rapier internal PGS iterations per solver iteration.
    pub internal_pgs_iterations: usize,
    /// rapier friction model.
    pub friction_model: FrictionModel,
    /// Solve friction in rapier's biased (position-correcting) pass too, not only in the relax
    /// pass (rapier's default: off). Measured on the G1 (issue 8): with 4 solver iterations it
    /// halves the stance-foot slip of PD-replayed walking.
    pub friction_in_bias_pass: bool,
    /// Blow-up detection thresholds.
    pub blow_up: BlowUpThresholds,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self::for_profile(Profile::Paper)
    }
}

impl SimConfig {
    /// The defaults of a profile. The simulation settings are the same in the paper and the
    /// release (the paper states none that disagree), so both profiles give the same values.
    pub fn for_profile(_profile: Profile) -> Self {
        Self {
            dt: 0.005,
            decimation: 4,
            action_scale: 0.25,
            armature: 0.01,
            gravity: 9.81,
            ground_friction: 0.9,
            default_friction: 1.0,
            pd_integration: PdIntegration::Explicit,
            delay_buffer_len: 5,
            default_root_height: 0.8,
            solver_iterations: 1,
            internal_pgs_iterations: 1,
            friction_model: FrictionModel::Simplified,
            friction_in_bias_pass: false,
            blow_up: BlowUpThresholds::default(),
        }
    }

    /// Parses a TOML table (missing keys keep the paper defaults) and validates it.
    pub fn from_toml(text: &str) -> Result<Self> {
        let cfg: SimConfig = toml::from_str(text)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The effective values as TOML (what the CLI prints).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot print sim config: {e}"))
    }

    /// Checks every value; the error names the key, the value and the valid range.
    pub fn validate(&self) -> Result<()> {
        let positive = |field: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::config(field, v, "a finite number > 0"))
            }
        };
        let non_negative = |field: &str, v: f32| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimError::config(field, v, "a finite number ≥ 0"))
            }
        };
        let at_least_one = |field: &str, v: usize| {
            if v >= 1 { Ok(()) } else { Err(SimError::config(field, v, "an integer ≥ 1")) }
        };
        positive("sim.dt", self.dt)?;
        if self.dt > 0.05 {
            return Err(SimError::config("sim.dt", self.dt, "at most 0.05 s"));
        }
        at_least_one("sim.decimation", self.decimation)?;
        positive("sim.action_scale", self.action_scale)?;
        non_negative("sim.armature", self.armature)?;
        non_negative("sim.gravity", self.gravity)?;
        non_negative("sim.ground_friction", self.ground_friction)?;
        non_negative("sim.default_friction", self.default_friction)?;
        at_least_one("sim.delay_buffer_len", self.delay_buffer_len)?;
        if !self.default_root_height.is_finite() {
            return Err(SimError::config(
                "sim.default_root_height",
                self.default_root_height,
                "a finite height in metres",
            ));
        }
        at_least_one("sim.solver_iterations", self.solver_iterations)?;
        at_least_one("sim.internal_pgs_iterations", self.internal_pgs_iterations)?;
        let b = &self.blow_up;
        positive("sim.blow_up.max_joint_velocity", b.max_joint_velocity)?;
        positive("sim.blow_up.max_root_linear_velocity", b.max_root_linear_velocity)?;
        positive("sim.blow_up.max_root_angular_velocity", b.max_root_angular_velocity)?;
        positive("sim.blow_up.max_penetration", b.max_penetration)?;
        if !b.min_pelvis_height.is_finite() {
            return Err(SimError::config(
                "sim.blow_up.min_pelvis_height",
                b.min_pelvis_height,
                "a finite height in metres",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_release_values() {
        let c = SimConfig::default();
        assert_eq!((c.dt, c.decimation, c.action_scale, c.armature), (0.005, 4, 0.25, 0.01));
        assert_eq!((c.ground_friction, c.delay_buffer_len), (0.9, 5));
        c.validate().unwrap();
    }

    #[test]
    fn toml_round_trip_and_partial_override() {
        let c = SimConfig::from_toml("dt = 0.002\n[blow_up]\nmax_joint_velocity = 60.0\n").unwrap();
        assert_eq!(c.dt, 0.002);
        assert_eq!(c.blow_up.max_joint_velocity, 60.0);
        assert_eq!(c.decimation, 4);
        let back = SimConfig::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn the_pd_integration_is_read_by_name() {
        let c = SimConfig::from_toml("pd_integration = \"implicit\"\n").unwrap();
        assert_eq!(c.pd_integration, PdIntegration::Implicit);
        assert_eq!(SimConfig::default().pd_integration, PdIntegration::Explicit);
        let e = SimConfig::from_toml("pd_integration = \"semi\"\n").unwrap_err().to_string();
        assert!(e.contains("pd_integration") && e.contains("semi") && e.contains("implicit"), "{e}");
        assert_eq!("implicit".parse::<PdIntegration>(), Ok(PdIntegration::Implicit));
        assert!("Implicit".parse::<PdIntegration>().unwrap_err().contains("\"explicit\" or \"implicit\""));
    }

    #[test]
    fn bad_values_name_the_key() {
        let e = SimConfig::from_toml("decimation = 0").unwrap_err().to_string();
        assert!(e.contains("sim.decimation") && e.contains("≥ 1"), "{e}");
        let e = SimConfig::from_toml("dt = -1.0").unwrap_err().to_string();
        assert!(e.contains("sim.dt"), "{e}");
        let e = SimConfig::from_toml("dtt = 0.1").unwrap_err().to_string();
        assert!(e.contains("dtt"), "{e}");
    }
}

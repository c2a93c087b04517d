//! The carry_box task rewards, paper and release forms, each term a named function with its
//! formula.
//!
//! Notation: p_b the pelvis, p_o the box centre, p_g the goal (desired box centre), p_hand the
//! mean of the two palms; d_ob = ‖p_o,xy − p_b,xy‖, d_bg = ‖p_b,xy − p_g,xy‖, d_og = ‖p_o − p_g‖
//! (3-D), d_og,xy its horizontal part; d* / d# the horizontal unit vectors from the pelvis to the
//! box / the goal, v the pelvis's horizontal velocity, Δθ the yaw error of the pelvis heading to
//! a direction.
//!
//! **Paper** (appendix "Carry Box", r_G = r_loco + r_carry + r_pick + r_put):
//! - r_loco (the kit's [`ApproachReward`] toward the box): 1.5 if d_ob < 0.7, else
//!   exp(−5(0.85 − d*·v)²) + 0.5·exp(−0.75|Δθ(d*)|);
//! - r_carry ([`paper_carry`]): 0 if d_ob > 0.7; 2.2 if d_bg < 0.7; else
//!   exp(−5(0.85 − d#·v)²) + 0.5·exp(−0.75|Δθ(d#)|) + 0.7·exp(−3‖p_o − p_hand‖²);
//! - r_pick ([`paper_pick`]): 0 if d_ob > 0.7; 2.0 if d_bg < 0.7 or z_o > 0.75; else
//!   2·exp(−3|0.75 − z_o|);
//! - r_put ([`paper_put`]): 0 if d_bg > 0.7; 2.0 if d_og < 0.05; else exp(−10·d_og) +
//!   exp(−3(z_o − z_g)). **As printed the height term grows without bound as the box goes
//!   below the goal** (a box dropped on the floor 0.4 m under the goal earns e^1.2 ≈ 3.3 from it,
//!   more than placing it: `the_literal_put_rewards_a_box_below_its_goal`). The default
//!   implements the intent, exp(−3|z_o − z_g|) (the release's form, [`PutHeight::Absolute`]);
//!   [`PutHeight::Literal`] keeps the printed one.
//!
//! **Release** (spec §4.2, terms walk 1.0, carryup 1.0, relocation 1.0, standup 0.2):
//! - walk ([`release_walk`]): exp(−5(0.85 − d*·v)²) + 0.5·exp(−0.75|wrap Δθ(d*)|); 1.5 if
//!   d_ob < 0.7 or d_og < 0.05;
//! - carry_up ([`release_carry_up`]): 0.7·exp(−3‖p_hand − p_o‖²) + 2·B with
//!   B = exp(−3·max(0, 0.72 − z_o)), B = 1 if z_o > 0.72 or d_og,xy < 0.6; 0 if d_ob > 0.7;
//!   2.7 if d_og < 0.05;
//! - relocation ([`release_relocation`]): 0.5·exp(−0.75|wrap Δθ(d#)|) + V_g + exp(−10·d_og) + P,
//!   V_g = exp(−5(0.85 − d#·v)²) or 1 if d_bg < 0.65, P = exp(−3|z_o − z_g|) if d_og,xy ≤ 0.6
//!   else 0; 0 until the box's bottom is 5 cm above the start platform's top or the box moved
//!   0.5 m from the platform's centre; 3.5 if d_og < 0.05;
//! - stand_up ([`release_stand_up`]): once the box is placed (within 0.05 m and upright),
//!   0.5·H + exp(−0.3 Σ|q − q_default|) + 0.5·(share of the two hands touching nothing, ≤ 1 N),
//!   H = exp(−2|z_head − 1.15|) or 1 above 1.15 m; else 0.

use crate::observation::ObservationFlag;
use crate::scene::{BOX, START_PLATFORM, goal};
use physhsi_core::config::{check_non_negative, check_positive};
use physhsi_core::task::kit::approach::{ApproachConfig, ApproachReward, ApproachWeights, walking_terms};
pub use physhsi_core::task::kit::forms::{RewardForm, YawError};
use physhsi_core::task::{Reward, RewardGroup, Snapshot, WeightedReward};
use physhsi_math::Vec3;
use serde::{Deserialize, Serialize};

/// The height term of the paper's r_put.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PutHeight {
    /// exp(−3|z_o − z_g|): the intent, and the release's form.
    Absolute,
    /// exp(−3(z_o − z_g)) as printed: unbounded for a box below its goal.
    Literal,
}

/// The paper's term weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperWeights {
    /// r_loco (1).
    pub loco: f32,
    /// r_carry (1).
    pub carry: f32,
    /// r_pick (1).
    pub pick: f32,
    /// r_put (1).
    pub put: f32,
}

/// The release's term weights (`rewards.scales`, spec §4.0b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReleaseWeights {
    /// walk_task (1.0).
    pub walk: f32,
    /// carryup_task (1.0).
    pub carry_up: f32,
    /// relocation_task (1.0).
    pub relocation: f32,
    /// standup_task (0.2).
    pub stand_up: f32,
}

/// Parameters of the task terms (`[task.rewards]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarryRewardConfig {
    /// Paper or release terms.
    pub form: RewardForm,
    /// Yaw-error form of the paper's terms (the release always wraps).
    pub yaw_error: YawError,
    /// Height term of the paper's r_put.
    pub put_height: PutHeight,
    /// Target walking speed (0.85 m/s).
    pub target_speed: f32,
    /// Pelvis–box distance within which the box is in reach (0.7 m, paper and release).
    pub box_near_distance: f32,
    /// Pelvis–goal distance within which the robot has arrived (paper 0.7 m; release 0.65).
    pub goal_near_distance: f32,
    /// Height the box is lifted to (paper 0.75 m; release 0.72).
    pub pick_height: f32,
    /// Box–goal distance at which the box is placed (0.05 m).
    pub put_tolerance: f32,
    /// The paper's weights (used with `form = "paper"`).
    pub paper_weights: PaperWeights,
    /// The release's weights (used with `form = "official"`).
    pub release_weights: ReleaseWeights,
}

/// The release's carry constants (spec §4.2).
const RELEASE_LIFTED: f32 = 0.6;
const RELEASE_GATE_LIFT: f32 = 0.05;
const RELEASE_GATE_MOVE: f32 = 0.5;
const RELEASE_HEAD_HEIGHT: f32 = 1.15;
const RELEASE_FREE_HAND_N: f32 = 1.0;

impl CarryRewardConfig {
    /// The paper's terms with the intent fix of r_put.
    pub fn paper() -> Self {
        Self {
            form: RewardForm::Paper,
            yaw_error: YawError::Wrapped,
            put_height: PutHeight::Absolute,
            target_speed: 0.85,
            box_near_distance: 0.7,
            goal_near_distance: 0.7,
            pick_height: 0.75,
            put_tolerance: 0.05,
            paper_weights: PaperWeights { loco: 1.0, carry: 1.0, pick: 1.0, put: 1.0 },
            release_weights: ReleaseWeights { walk: 1.0, carry_up: 1.0, relocation: 1.0, stand_up: 0.2 },
        }
    }

    /// The release's terms.
    pub fn official() -> Self {
        Self { form: RewardForm::Official, goal_near_distance: 0.65, pick_height: 0.72, ..Self::paper() }
    }

    /// Checks distances and weights; `section` is this table's config path.
    pub fn validate(&self, section: &str) -> anyhow::Result<()> {
        let key = |k: &str| format!("{section}.{k}");
        let (p, r) = (&self.paper_weights, &self.release_weights);
        let weights = [
            (key("paper_weights.loco"), p.loco),
            (key("paper_weights.carry"), p.carry),
            (key("paper_weights.pick"), p.pick),
            (key("paper_weights.put"), p.put),
            (key("release_weights.walk"), r.walk),
            (key("release_weights.carry_up"), r.carry_up),
            (key("release_weights.relocation"), r.relocation),
            (key("release_weights.stand_up"), r.stand_up),
        ];
        check_non_negative(weights.iter().map(|(k, v)| (k.as_str(), *v)))?;
        let distances = [
            (key("target_speed"), self.target_speed),
            (key("box_near_distance"), self.box_near_distance),
            (key("goal_near_distance"), self.goal_near_distance),
            (key("pick_height"), self.pick_height),
            (key("put_tolerance"), self.put_tolerance),
        ];
        check_positive(distances.iter().map(|(k, v)| (k.as_str(), *v)))
    }

    /// The task terms of the configured form, with their weights.
    pub fn terms(&self) -> Vec<WeightedReward> {
        match self.form {
            RewardForm::Paper => {
                let w = self.paper_weights;
                let approach = ApproachConfig {
                    form: RewardForm::Paper,
                    weights: ApproachWeights::of_form(RewardForm::Paper),
                    yaw_error: self.yaw_error,
                    target_speed: self.target_speed,
                    near_distance: self.box_near_distance,
                };
                vec![
                    WeightedReward::new(ApproachReward::new("loco", BOX, approach), w.loco),
                    WeightedReward::new(CarryTerm::new("carry", paper_carry, self), w.carry),
                    WeightedReward::new(CarryTerm::new("pick", paper_pick, self), w.pick),
                    WeightedReward::new(CarryTerm::new("put", paper_put, self), w.put),
                ]
            }
            RewardForm::Official => {
                let w = self.release_weights;
                vec![
                    WeightedReward::new(CarryTerm::new("walk", release_walk, self), w.walk),
                    WeightedReward::new(CarryTerm::new("carry_up", release_carry_up, self), w.carry_up),
                    WeightedReward::new(CarryTerm::new("relocation", release_relocation, self), w.relocation),
                    WeightedReward::new(CarryTerm::new("stand_up", release_stand_up, self), w.stand_up),
                ]
            }
        }
    }
}

/// The quantities every carry term reads, from one snapshot.
#[derive(Debug, Clone, Copy)]
pub struct CarryState {
    /// Box centre.
    pub box_pos: Vec3,
    /// Goal (desired box centre).
    pub goal: Vec3,
    /// Pelvis.
    pub pelvis: Vec3,
    /// Mean of the two palms.
    pub hands: Vec3,
}

impl CarryState {
    /// The state of `s`, `None` without a box or a goal.
    pub fn of(s: &Snapshot) -> Option<Self> {
        Some(Self {
            box_pos: s.object(BOX)?.pose.pos,
            goal: goal(s)?,
            pelvis: s.base.pos,
            hands: 0.5 * (s.links.left_palm.pos + s.links.right_palm.pos),
        })
    }

    /// d_ob: horizontal pelvis–box distance.
    pub fn box_distance(&self) -> f32 {
        (self.box_pos - self.pelvis).xy().norm()
    }

    /// d_bg: horizontal pelvis–goal distance.
    pub fn goal_distance(&self) -> f32 {
        (self.goal - self.pelvis).xy().norm()
    }

    /// d_og: 3-D box–goal distance.
    pub fn box_goal_distance(&self) -> f32 {
        (self.box_pos - self.goal).norm()
    }
}

/// One carry term: a named function of the snapshot and the parameters.
struct CarryTerm {
    name: &'static str,
    f: fn(&Snapshot, &CarryState, &CarryRewardConfig) -> f32,
    cfg: CarryRewardConfig,
}

impl CarryTerm {
    fn new(
        name: &'static str,
        f: fn(&Snapshot, &CarryState, &CarryRewardConfig) -> f32,
        cfg: &CarryRewardConfig,
    ) -> Self {
        Self { name, f, cfg: cfg.clone() }
    }
}

impl Reward for CarryTerm {
    fn name(&self) -> &str {
        self.name
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        CarryState::of(s).map_or(0.0, |c| (self.f)(s, &c, &self.cfg))
    }
}

/// Paper r_carry: 0 if d_ob > 0.7; 2.2 if d_bg < 0.7; else
/// exp(−5(0.85 − d#·v)²) + 0.5·exp(−0.75|Δθ(d#)|) + 0.7·exp(−3‖p_o − p_hand‖²).
pub fn paper_carry(s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if c.box_distance() > cfg.box_near_distance {
        return 0.0;
    }
    if c.goal_distance() < cfg.goal_near_distance {
        return 2.2;
    }
    let (speed, head) = walking_terms(s, &c.goal, cfg.target_speed, cfg.yaw_error);
    speed + 0.5 * head + 0.7 * (-3.0 * (c.box_pos - c.hands).norm_squared()).exp()
}

/// Paper r_pick: 0 if d_ob > 0.7; 2.0 if d_bg < 0.7 or z_o > 0.75; else 2·exp(−3|0.75 − z_o|).
pub fn paper_pick(_s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if c.box_distance() > cfg.box_near_distance {
        return 0.0;
    }
    if c.goal_distance() < cfg.goal_near_distance || c.box_pos.z > cfg.pick_height {
        return 2.0;
    }
    2.0 * (-3.0 * (cfg.pick_height - c.box_pos.z).abs()).exp()
}

/// Paper r_put: 0 if d_bg > 0.7; 2.0 if d_og < 0.05; else exp(−10·d_og) + exp(−3·Δz) with
/// Δz = |z_o − z_g| ([`PutHeight::Absolute`]) or z_o − z_g as printed.
pub fn paper_put(_s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if c.goal_distance() > cfg.goal_near_distance {
        return 0.0;
    }
    let d = c.box_goal_distance();
    if d < cfg.put_tolerance {
        return 2.0;
    }
    let dz = match cfg.put_height {
        PutHeight::Absolute => (c.box_pos.z - c.goal.z).abs(),
        PutHeight::Literal => c.box_pos.z - c.goal.z,
    };
    (-10.0 * d).exp() + (-3.0 * dz).exp()
}

/// Release walk_task: exp(−5(0.85 − d*·v)²) + 0.5·exp(−0.75|wrap Δθ(d*)|); 1.5 if d_ob < 0.7 or
/// d_og < 0.05.
pub fn release_walk(s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if c.box_distance() < cfg.box_near_distance || c.box_goal_distance() < cfg.put_tolerance {
        return 1.5;
    }
    let (speed, head) = walking_terms(s, &c.box_pos, cfg.target_speed, YawError::Wrapped);
    speed + 0.5 * head
}

/// Release carryup_task: 0 if d_ob > 0.7; 2.7 if d_og < 0.05; else 0.7·exp(−3‖p_hand − p_o‖²) +
/// 2·B, B = exp(−3·max(0, 0.72 − z_o)), B = 1 if z_o > 0.72 or d_og,xy < 0.6.
pub fn release_carry_up(_s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if c.box_distance() > cfg.box_near_distance {
        return 0.0;
    }
    if c.box_goal_distance() < cfg.put_tolerance {
        return 2.7;
    }
    let lifted = c.box_pos.z > cfg.pick_height || (c.box_pos - c.goal).xy().norm() < RELEASE_LIFTED;
    let b = if lifted { 1.0 } else { (-3.0 * (cfg.pick_height - c.box_pos.z).max(0.0)).exp() };
    0.7 * (-3.0 * (c.hands - c.box_pos).norm_squared()).exp() + 2.0 * b
}

/// Release relocation_task: 0 until the box left its start platform (bottom 5 cm above its top,
/// or 0.5 m from its centre); 3.5 if d_og < 0.05; else 0.5·exp(−0.75|wrap Δθ(d#)|) + V_g +
/// exp(−10·d_og) + P (V_g and P in the module doc).
pub fn release_relocation(s: &Snapshot, c: &CarryState, cfg: &CarryRewardConfig) -> f32 {
    if !left_start_platform(s, c) {
        return 0.0;
    }
    let d = c.box_goal_distance();
    if d < cfg.put_tolerance {
        return 3.5;
    }
    let (speed, head) = walking_terms(s, &c.goal, cfg.target_speed, YawError::Wrapped);
    let v_g = if c.goal_distance() < cfg.goal_near_distance { 1.0 } else { speed };
    let p = if (c.box_pos - c.goal).xy().norm() <= RELEASE_LIFTED {
        (-3.0 * (c.box_pos.z - c.goal.z).abs()).exp()
    } else {
        0.0
    };
    0.5 * head + v_g + (-10.0 * d).exp() + p
}

/// Whether the box has left its start platform (the release's relocation gate): its bottom more
/// than 5 cm above the platform's top, or its centre 0.5 m from the platform's; a hidden (or
/// missing) platform is left already.
fn left_start_platform(s: &Snapshot, c: &CarryState) -> bool {
    let (Some(platform), Some(b)) = (s.object(START_PLATFORM), s.object(BOX)) else { return true };
    if !platform.enabled {
        return true;
    }
    let top = platform.pose.pos.z + platform.half_extents.z;
    let bottom = c.box_pos.z - b.half_extents.z;
    bottom - top > RELEASE_GATE_LIFT || (c.box_pos - platform.pose.pos).xy().norm() > RELEASE_GATE_MOVE
}

/// Release standup_task: once the box is placed (within 0.05 m of the goal and upright within
/// 0.1), 0.5·H + exp(−0.3 Σ|q − q_default|) + 0.5·(share of free hands), else 0.
pub fn release_stand_up(s: &Snapshot, _c: &CarryState, _cfg: &CarryRewardConfig) -> f32 {
    if !ObservationFlag::release().placed(s) {
        return 0.0;
    }
    let head = s.links.head.pos.z;
    let h = if head > RELEASE_HEAD_HEIGHT { 1.0 } else { (-2.0 * (head - RELEASE_HEAD_HEIGHT).abs()).exp() };
    let pose: f32 = s.q.iter().zip(&s.q_default).map(|(q, d)| (q - d).abs()).sum();
    let free =
        [s.contacts.left_hand, s.contacts.right_hand].iter().filter(|f| **f <= RELEASE_FREE_HAND_N).count();
    0.5 * h + (-0.3 * pose).exp() + 0.5 * free as f32 / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_scene;
    use physhsi_core::task::test_support::resting_snapshot;

    /// Pelvis at (0, 0, 0.8) facing +x, walking at 0.5 m/s along +x.
    fn walking(box_pos: Vec3, goal: Vec3) -> Snapshot {
        let mut s = test_scene(resting_snapshot(), box_pos, goal);
        s.base.lin_vel = Vec3::new(0.5, 0.0, 0.0);
        s
    }

    fn term(cfg: &CarryRewardConfig, name: &str, s: &Snapshot) -> f32 {
        let terms = cfg.terms();
        let t = terms.iter().find(|t| t.term.name() == name).unwrap_or_else(|| panic!("no term {name}"));
        t.term.compute(s)
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn paper_carry_and_pick_by_hand() {
        let cfg = CarryRewardConfig::paper();
        // Box in reach (0.5 m ahead, 0.4 m up), goal 3 m away at 45°.
        let s = walking(Vec3::new(0.5, 0.0, 0.4), Vec3::new(3.0, 3.0, 0.3));
        let hands = Vec3::new(0.2, 0.0, 0.9);
        let speed = (-5.0 * (0.85f32 - 0.5 * std::f32::consts::FRAC_1_SQRT_2).powi(2)).exp();
        let head = (-0.75 * std::f32::consts::FRAC_PI_4).exp();
        let hand = 0.7 * (-3.0 * (Vec3::new(0.5, 0.0, 0.4) - hands).norm_squared()).exp();
        assert!(close(term(&cfg, "carry", &s), speed + 0.5 * head + hand));
        assert!(close(term(&cfg, "pick", &s), 2.0 * (-3.0f32 * 0.35).exp()));
        // The box out of reach: both 0; lifted above 0.75 m: pick 2.0; at the goal: 2.2 / 2.0.
        let far = walking(Vec3::new(1.0, 0.0, 0.4), Vec3::new(3.0, 3.0, 0.3));
        assert_eq!((term(&cfg, "carry", &far), term(&cfg, "pick", &far)), (0.0, 0.0));
        let high = walking(Vec3::new(0.3, 0.0, 0.8), Vec3::new(3.0, 3.0, 0.3));
        assert_eq!(term(&cfg, "pick", &high), 2.0);
        let arrived = walking(Vec3::new(0.3, 0.0, 0.8), Vec3::new(0.5, 0.2, 0.3));
        assert_eq!((term(&cfg, "carry", &arrived), term(&cfg, "pick", &arrived)), (2.2, 2.0));
        // r_loco is the kit's, toward the box: 1.5 within 0.7 m.
        assert_eq!(term(&cfg, "loco", &s), 1.5);
    }

    #[test]
    fn paper_put_by_hand() {
        let cfg = CarryRewardConfig::paper();
        // Robot at the goal (0.5 m away), box 0.2 m from it and 0.1 m above.
        let goal = Vec3::new(0.5, 0.0, 0.4);
        let s = walking(Vec3::new(0.5, 0.173_205, 0.5), goal);
        let d = 0.2f32;
        assert!(close(term(&cfg, "put", &s), (-10.0 * d).exp() + (-3.0f32 * 0.1).exp()));
        let placed = walking(Vec3::new(0.5, 0.0, 0.43), goal);
        assert_eq!(term(&cfg, "put", &placed), 2.0);
        let away = walking(Vec3::new(0.5, 0.0, 0.43), Vec3::new(2.0, 0.0, 0.4));
        assert_eq!(term(&cfg, "put", &away), 0.0);
    }

    /// As printed, r_put pays more for a box on the floor under the goal than for one placed.
    #[test]
    fn the_literal_put_rewards_a_box_below_its_goal() {
        let goal = Vec3::new(0.5, 0.0, 0.55);
        let dropped = walking(Vec3::new(0.5, 0.0, 0.125), goal);
        let literal = CarryRewardConfig { put_height: PutHeight::Literal, ..CarryRewardConfig::paper() };
        assert!(term(&literal, "put", &dropped) > 2.0, "the literal form beats placing the box");
        assert!(term(&CarryRewardConfig::paper(), "put", &dropped) < 0.5);
    }

    #[test]
    fn release_terms_by_hand() {
        let cfg = CarryRewardConfig::official();
        // Box far (2 m ahead on its platform): walk toward it, no carry-up, relocation gated.
        let s = walking(Vec3::new(2.0, 0.0, 0.3), Vec3::new(3.0, 3.0, 0.3));
        let speed = (-5.0 * (0.85f32 - 0.5).powi(2)).exp();
        assert!(close(term(&cfg, "walk", &s), speed + 0.5));
        assert_eq!(term(&cfg, "carry_up", &s), 0.0);
        assert_eq!(term(&cfg, "relocation", &s), 0.0, "the box still rests on its platform");
        assert_eq!(term(&cfg, "stand_up", &s), 0.0);
        // Box in the hands, lifted 0.2 m off its platform, 0.5 m up.
        let mut held = walking(Vec3::new(0.3, 0.0, 0.5), Vec3::new(3.0, 0.0, 0.3));
        held.objects[1].pose.pos.z = 0.3 - 0.125 - 0.01;
        let hands = Vec3::new(0.2, 0.0, 0.9);
        let b = (-3.0f32 * (0.72 - 0.5)).exp();
        let want = 0.7 * (-3.0 * (hands - Vec3::new(0.3, 0.0, 0.5)).norm_squared()).exp() + 2.0 * b;
        assert!(close(term(&cfg, "carry_up", &held), want));
        let d_og = (Vec3::new(0.3, 0.0, 0.5) - Vec3::new(3.0, 0.0, 0.3)).norm();
        let v_g = (-5.0 * (0.85f32 - 0.5).powi(2)).exp();
        assert!(close(term(&cfg, "relocation", &held), 0.5 + v_g + (-10.0 * d_og).exp()));
        // On the goal: saturated values and the stand-up term (head 1.25 m up, joints at the
        // default pose, hands free): 0.5 + 1 + 0.5.
        let mut done = walking(Vec3::new(0.4, 0.0, 0.43), Vec3::new(0.4, 0.0, 0.4));
        done.links.head.pos.z = 1.25;
        done.objects[1].pose.pos.x = 2.0; // the start platform, 1.6 m behind the box
        assert_eq!(term(&cfg, "walk", &done), 1.5);
        assert_eq!(term(&cfg, "carry_up", &done), 2.7);
        assert_eq!(term(&cfg, "relocation", &done), 3.5);
        assert!(close(term(&cfg, "stand_up", &done), 2.0));
        done.contacts.left_hand = 5.0;
        assert!(close(term(&cfg, "stand_up", &done), 1.75));
    }

    #[test]
    fn each_form_has_four_terms_with_their_weights() {
        let names = |c: CarryRewardConfig| {
            c.terms().iter().map(|t| (t.term.name().to_string(), t.weight)).collect::<Vec<_>>()
        };
        assert_eq!(
            names(CarryRewardConfig::paper()),
            [("loco".into(), 1.0), ("carry".into(), 1.0), ("pick".into(), 1.0), ("put".into(), 1.0)]
        );
        assert_eq!(
            names(CarryRewardConfig::official()),
            [
                ("walk".into(), 1.0),
                ("carry_up".into(), 1.0),
                ("relocation".into(), 1.0),
                ("stand_up".into(), 0.2)
            ]
        );
        let bad = CarryRewardConfig { pick_height: 0.0, ..CarryRewardConfig::paper() };
        let e = bad.validate("task.rewards").unwrap_err().to_string();
        assert!(e.contains("task.rewards.pick_height"), "{e}");
    }
}

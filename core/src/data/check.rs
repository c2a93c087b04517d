//! `physhsi data check <skill-yaml>`: physics consistency of the reference motions.
//!
//! For every clip and `--phases` evenly spaced times, the simulator is started from the
//! re-grounded reference state (what RSI does), the object is synthesized
//! ([`physhsi_motion::objects::object_box`]: a thin seat for chair clips, the release's sofa box
//! for lying clips; carried boxes and the loco far target are left out), and the PD targets are
//! held at the reference joints for `--hold` s.
//! Reported per skill: pelvis drift (3-D, max over the hold), final pelvis height error, the
//! fraction of holds that fell (pelvis below 0.3 m or a blow-up) and, for chair and bed clips,
//! over the holds whose reference state has the pelvis on the object (*seated holds*: within
//! 0.3 m horizontally and 0–[`SEATED_PELVIS_MAX_HEIGHT_M`] above the object point):
//! - *supported by object*: the hold did not fall and at its end the object carries at least half
//!   the robot's weight (the contact normal forces on every body except the feet; a seated robot
//!   bears on its pelvis and thighs, a lying one on its trunk), however far it slid;
//! - *rests on object*: supported, and the pelvis also drifted less than 5 cm;
//! - *pelvis on object*: the same, with the stricter test that the pelvis itself touches the
//!   object (> 1 N), which fails when the robot sits on its thighs.
//!
//! Also per skill: the policy action that holds the reference pose, `a = (q_ref − q_default) /
//! action_scale`, as the largest |a| over the joints (median and maximum over the holds). A
//! policy whose actions stay near zero cannot hold poses that need large ones: the seated
//! frames of the sitDown clips need |a| up to ≈ 8 where no walking frame needs more than ≈ 4.3.

use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_math::Vec3;
use physhsi_motion::library::{LibraryOptions, MotionLib, MotionState};
use physhsi_motion::objects::object_box;
use physhsi_motion::skills::SkillConfig;
use physhsi_sim::{Body, G1Model, ModelOptions, RobotStateWrite, SimConfig, World};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `data check`.
#[derive(Debug, Clone, Args)]
pub struct CheckArgs {
    /// A released skill config (`data/physhsi/config/<task>.yaml`).
    pub skill_config: PathBuf,
    /// Phases per clip.
    #[arg(long, default_value_t = 12)]
    pub phases: usize,
    /// Hold duration (s).
    #[arg(long, default_value_t = 0.5)]
    pub hold: f32,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One hold.
#[derive(Debug, Clone, Serialize)]
struct HoldResult {
    drift: f32,
    action_max: f32,
    height_error: f32,
    fell: bool,
    supported_by_object: Option<bool>,
    rests_on_object: Option<bool>,
    pelvis_on_object: Option<bool>,
}

/// Per-skill summary.
#[derive(Debug, Clone, Serialize)]
pub struct SkillSummary {
    /// Skill name.
    pub skill: String,
    /// Holds run.
    pub holds: usize,
    /// Of them, the holds whose reference pelvis is on the object (the denominator of the three
    /// object fractions; 0 for skills without a chair or bed).
    pub seated_holds: usize,
    /// Median of the max pelvis drift (m).
    pub drift_median_m: f32,
    /// Largest pelvis drift (m).
    pub drift_max_m: f32,
    /// Mean |final pelvis height − reference| (m).
    pub height_error_mean_m: f32,
    /// Fraction of holds that fell or blew up.
    pub fell_fraction: f32,
    /// Median over the holds of the largest |a| over the joints of the action that holds the
    /// reference pose (units of the action scale).
    pub hold_action_median: f32,
    /// The largest such |a|.
    pub hold_action_max: f32,
    /// For chair/bed skills: fraction of the seated/lying holds that end supported by the object
    /// (it carries ≥ 50 % of the weight, no fall), however far the pelvis moved on it.
    pub supported_by_object_fraction: Option<f32>,
    /// The same and the pelvis also held still (drift < 5 cm): resting on the object.
    pub rests_on_object_fraction: Option<f32>,
    /// The same with the pelvis itself touching the object.
    pub pelvis_on_object_fraction: Option<f32>,
}

/// Share of the robot's weight carried by the object: the contact normal forces on every body
/// but the feet, over m·g.
fn object_load_share(world: &World) -> f32 {
    let load: f32 = Body::ALL
        .iter()
        .filter(|b| !matches!(b, Body::LeftFoot | Body::RightFoot))
        .map(|&b| world.contact_force(b))
        .sum();
    load / (world.model().total_mass() * 9.81)
}

/// A world with `cfg` holding the reference state `state` at rest (joint and root velocities
/// zero, or the clip's joint velocities with `with_joint_velocities`) and its synthesized
/// object, if the clip has one.
pub(super) fn world_at(
    model: &Arc<G1Model>,
    cfg: &SimConfig,
    state: &MotionState,
    with_joint_velocities: bool,
) -> anyhow::Result<(World, Option<physhsi_motion::objects::ObjectBox>)> {
    let mut world = World::new(model.clone(), cfg)?;
    let object = match (state.object_kind, state.object) {
        (Some(kind), Some(o)) => object_box(kind, o.pos, &o.rot),
        _ => None,
    };
    if let Some(b) = object {
        world.add_static_box("object", b.half_extents, b.centre, b.rot)?;
    }
    let mut q = [0.0; 29];
    q.copy_from_slice(&state.joint_pos);
    let mut qd = [0.0; 29];
    if with_joint_velocities {
        qd.copy_from_slice(&state.joint_vel);
    }
    let zero = Vec3::zeros();
    world.write_robot_state(&RobotStateWrite {
        root_pos: state.root_pos,
        root_rot: state.root_rot,
        lin_vel: zero,
        ang_vel: zero,
        q,
        qd,
    })?;
    world.reset_delay_buffer();
    Ok((world, object))
}

fn hold(model: &Arc<G1Model>, state: &MotionState, hold_s: f32) -> anyhow::Result<HoldResult> {
    let cfg = SimConfig::default();
    let (mut world, object) = world_at(model, &cfg, state, false)?;
    let mut q = [0.0; 29];
    q.copy_from_slice(&state.joint_pos);
    let action = world.action_for_targets(&q);
    let action_max = action.iter().fold(0.0f32, |m, a| m.max(a.abs()));
    let steps = (hold_s / (cfg.dt * cfg.decimation as f32)).round().max(1.0) as usize;
    let mut drift: f32 = 0.0;
    let mut fell = false;
    let mut pelvis_contact = false;
    for _ in 0..steps {
        if !world.step(&action).is_ok() {
            fell = true;
            break;
        }
        let r = world.robot();
        drift = drift.max((r.root_pos - state.root_pos).norm());
        fell |= r.root_pos.z < 0.3 && object.is_none();
        pelvis_contact = world.contact_force(Body::Pelvis) > 1.0;
    }
    let end = world.robot().root_pos;
    let seated = object.is_some() && seated_in_reference(state);
    let held = !fell && drift < 0.05;
    let supported = !fell && object_load_share(&world) >= 0.5;
    Ok(HoldResult {
        drift: if fell { f32::INFINITY } else { drift },
        action_max,
        height_error: end.z - state.root_pos.z,
        fell,
        supported_by_object: seated.then_some(supported),
        rests_on_object: seated.then_some(held && supported),
        pelvis_on_object: seated.then_some(held && pelvis_contact),
    })
}

/// Highest pelvis above the object point that counts as seated or lying: the highest among the
/// release's 136 stable sitting poses (spec §5.4: 0.11–0.22 m). A looser 0.3 m let in frames of
/// a robot half risen on its feet (standup "supported" 69 % instead of 79 %).
const SEATED_PELVIS_MAX_HEIGHT_M: f32 = 0.22;

/// Whether the reference state itself has the pelvis on the object.
fn seated_in_reference(state: &MotionState) -> bool {
    state.object.is_some_and(|o| {
        let d = state.root_pos - o.pos;
        d.xy().norm() < 0.3 && (0.0..SEATED_PELVIS_MAX_HEIGHT_M).contains(&d.z)
    })
}

fn summarize(skill: &str, results: &[HoldResult]) -> SkillSummary {
    let mut drifts: Vec<f32> = results.iter().map(|r| r.drift).collect();
    drifts.sort_by(f32::total_cmp);
    let mut actions: Vec<f32> = results.iter().map(|r| r.action_max).collect();
    actions.sort_by(f32::total_cmp);
    let finite: Vec<&HoldResult> = results.iter().filter(|r| !r.fell).collect();
    let fraction = |flags: Vec<bool>| {
        (!flags.is_empty()).then(|| flags.iter().filter(|&&b| b).count() as f32 / flags.len() as f32)
    };
    SkillSummary {
        skill: skill.to_string(),
        holds: results.len(),
        seated_holds: results.iter().filter(|r| r.supported_by_object.is_some()).count(),
        drift_median_m: drifts.get(drifts.len() / 2).copied().unwrap_or(0.0),
        drift_max_m: drifts.last().copied().unwrap_or(0.0),
        height_error_mean_m: finite.iter().map(|r| r.height_error.abs()).sum::<f32>()
            / finite.len().max(1) as f32,
        fell_fraction: results.iter().filter(|r| r.fell).count() as f32 / results.len().max(1) as f32,
        hold_action_median: actions.get(actions.len() / 2).copied().unwrap_or(0.0),
        hold_action_max: actions.last().copied().unwrap_or(0.0),
        supported_by_object_fraction: fraction(
            results.iter().filter_map(|r| r.supported_by_object).collect(),
        ),
        rests_on_object_fraction: fraction(results.iter().filter_map(|r| r.rests_on_object).collect()),
        pelvis_on_object_fraction: fraction(results.iter().filter_map(|r| r.pelvis_on_object).collect()),
    }
}

/// Runs the check and returns one summary per skill.
pub fn check(args: &CheckArgs) -> anyhow::Result<Vec<SkillSummary>> {
    anyhow::ensure!(args.phases > 0, "--phases must be at least 1");
    anyhow::ensure!(
        args.hold > 0.0 && args.hold.is_finite(),
        "--hold must be a positive duration, got {}",
        args.hold
    );
    let skills = SkillConfig::read(&args.skill_config)?;
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default())?;
    let assets = Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions::default())?;
    let mut per_skill: Vec<Vec<HoldResult>> = vec![Vec::new(); lib.skills().len()];
    for (i, c) in lib.clips().iter().enumerate() {
        let duration = lib.duration(i);
        for p in 0..args.phases {
            let frac = p as f32 / args.phases as f32;
            let state = lib.state(i, frac * duration, true);
            per_skill[c.skill].push(hold(&model, &state, args.hold)?);
        }
    }
    Ok(lib.skills().iter().zip(&per_skill).map(|(s, r)| summarize(&s.name, r)).collect())
}

/// Runs the check and prints the table (or JSON).
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    let rows = check(args)?;
    if args.json {
        say!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    say!(
        "| skill | holds | drift median (m) | drift max (m) | height error (m) | fell | seated holds | supported by object | rests on object | pelvis on object | holding |a| median / max |"
    );
    say!("|---|---|---|---|---|---|---|---|---|---|---|");
    let percent = |f: Option<f32>| f.map_or("–".to_string(), |f| format!("{:.0} %", 100.0 * f));
    for r in rows {
        say!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.0} % | {} | {} | {} | {} | {:.1} / {:.1} |",
            r.skill,
            r.holds,
            r.drift_median_m,
            r.drift_max_m,
            r.height_error_mean_m,
            100.0 * r.fell_fraction,
            r.seated_holds,
            percent(r.supported_by_object_fraction),
            percent(r.rests_on_object_fraction),
            percent(r.pelvis_on_object_fraction),
            r.hold_action_median,
            r.hold_action_max
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A short check of the sit-down skills: the chair skill gets both resting fractions and
    /// some of its seated holds rest on the chair, the loco skill gets none; the loco holds
    /// (standing on the floor) do not fall.
    #[test]
    fn sitdown_check_reports_resting_for_the_chair_skill_only() {
        let Some(assets) = physhsi_assets::for_test("sitdown_check_reports_resting_for_the_chair_skill_only")
        else {
            return;
        };
        let args =
            CheckArgs { skill_config: assets.skill_config("sitdown"), phases: 4, hold: 0.2, json: true };
        let rows = check(&args).unwrap();
        let sit = rows.iter().find(|r| r.skill == "sitDown").expect("sitDown skill");
        let loco = rows.iter().find(|r| r.skill == "loco").expect("loco skill");
        for f in
            [sit.supported_by_object_fraction, sit.rests_on_object_fraction, sit.pelvis_on_object_fraction]
        {
            assert!(f.is_some_and(|f| (0.0..=1.0).contains(&f)), "{sit:?}");
        }
        // A chair synthesized at the wrong place or height would carry none of them.
        assert!(sit.rests_on_object_fraction.is_some_and(|f| f > 0.0), "{sit:?}");
        // Resting (supported and still) is the stricter of the two.
        assert!(sit.supported_by_object_fraction >= sit.rests_on_object_fraction, "{sit:?}");
        // Holding a sitting pose takes far larger actions than holding a walking one (measured
        // at 12 phases per clip: sitDown median 3.3, max 7.9; loco median 2.6, max 4.3).
        assert!(sit.hold_action_max > 5.0 && loco.hold_action_max < 5.0, "{sit:?} {loco:?}");
        assert!(sit.hold_action_median > loco.hold_action_median, "{sit:?} {loco:?}");
        // Every seated reference state ends on the chair (measured 100 %, also at 48 phases).
        assert!(
            sit.seated_holds > 0 && sit.supported_by_object_fraction.is_some_and(|f| f >= 0.8),
            "{sit:?}"
        );
        assert_eq!(
            (
                loco.supported_by_object_fraction,
                loco.rests_on_object_fraction,
                loco.pelvis_on_object_fraction
            ),
            (None, None, None)
        );
        assert_eq!(loco.fell_fraction, 0.0, "{loco:?}");
        assert!(loco.drift_max_m.is_finite() && loco.drift_max_m < 0.5, "{loco:?}");
        assert_eq!(sit.holds % 4, 0);
    }

    /// The lying clips rest on the release's sofa box: none falls, and the bed carries the lying
    /// reference states (a bed centred on the lying point put limbs inside it: 19 % blew up).
    #[test]
    fn liedown_check_rests_the_lying_clips_on_the_bed() {
        let Some(assets) = physhsi_assets::for_test("liedown_check_rests_the_lying_clips_on_the_bed") else {
            return;
        };
        let args =
            CheckArgs { skill_config: assets.skill_config("liedown"), phases: 4, hold: 0.2, json: true };
        let rows = check(&args).unwrap();
        let lie = rows.iter().find(|r| r.skill == "lieDown").expect("lieDown skill");
        assert_eq!(lie.fell_fraction, 0.0, "{lie:?}");
        assert!(
            lie.seated_holds > 0 && lie.supported_by_object_fraction.is_some_and(|f| f >= 0.8),
            "{lie:?}"
        );
    }

    /// Bad arguments are refused with the flag named.
    #[test]
    fn bad_arguments_name_the_flag() {
        let args = CheckArgs { skill_config: PathBuf::from("x.yaml"), phases: 0, hold: 0.5, json: false };
        assert!(check(&args).unwrap_err().to_string().contains("--phases"));
        let args = CheckArgs { phases: 3, hold: f32::NAN, ..args };
        assert!(check(&args).unwrap_err().to_string().contains("--hold"));
    }
}

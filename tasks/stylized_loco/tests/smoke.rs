//! The CI smoke run of stylized_loco on the release's style clips: the actor sees the command in
//! every history slot, the env publishes the command it draws, a short training run logs finite
//! tracking terms, the evaluation runs, and a third style made of nothing but a folder (clips
//! mirrored and retimed from released ones by the data tools, and a `style.toml`) trains and
//! evaluates with no code change; every episode gets its own rough map.

use physhsi_core::Profile;
use physhsi_core::learn::env::VecEnv;
use physhsi_core::motion::format::write_clip;
use physhsi_core::motion::interp::QuatInterp;
use physhsi_core::motion::library::load_clip_file;
use physhsi_core::motion::tools::{mirror::mirror_clip, retime::retime_clip};
use physhsi_core::run::build_task;
use physhsi_core::run::smoke::{smoke_evaluation, smoke_settings, smoke_train};
use physhsi_core::sim::{G1Model, LIFT_TOLERANCE_M, ModelOptions, SimConfig, World};
use physhsi_core::task::TaskEnv;
use physhsi_core::task::reset::ResetConfig;
use physhsi_task_stylized_loco::StylizedLoco;
use physhsi_task_stylized_loco::command::{CommandConfig, CommandSampler};
use physhsi_task_stylized_loco::config::StylizedLocoConfig;
use physhsi_task_stylized_loco::env::StyleLocoEnv;
use physhsi_task_stylized_loco::rewards::command;
use physhsi_task_stylized_loco::style::Style;
use physhsi_task_stylized_loco::terrain::TerrainConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The actor's task block is the command, once per history slot; a default start's command is
/// in the style's ranges with the zeroing rules applied.
#[test]
fn the_actor_sees_the_command_the_env_draws() {
    let Some(assets) = physhsi_assets::for_test("the_actor_sees_the_command_the_env_draws") else { return };
    let mut s = smoke_settings(&StylizedLoco, &["task.reference_probability=0.0", "task.style=highknee"]);
    let mut built = build_task(&StylizedLoco, &mut s, &assets).unwrap();
    let spec = built.env.spec().clone();
    for slot in 0..5 {
        let (at, len) = spec
            .actor_obs
            .find(&format!("history[t-{slot}].task.command"))
            .unwrap_or_else(|| panic!("no command in history slot {slot}: {:?}", spec.actor_obs));
        assert_eq!(len, 3, "slot {slot} at {at}");
    }
    let obs = built.env.reset(7).unwrap();
    let (at, _) = spec.actor_obs.find("history[t-0].task.command").unwrap();
    for i in 0..built.env.num_envs() {
        let snap = built.env.snapshot(i).unwrap();
        let [x, y, w] = command(&snap);
        assert!(x.abs() <= 0.6 && y.abs() <= 0.6 && w.abs() <= 0.5, "env {i}: {x} {y} {w}");
        assert!(x.hypot(y) > 0.2 || (x == 0.0 && y == 0.0), "env {i}: not zeroed: {x} {y}");
        let row = &obs.actor.row(i)[at..at + 3];
        assert_eq!(row, [x, y, w], "env {i}: the observation shows another command");
    }
}

/// A short training run of the built-in dinosaur style, then the evaluation protocol.
#[test]
fn stylized_loco_trains_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("stylized_loco_trains_and_evaluates") else { return };
    let dir = tempfile::tempdir().unwrap();
    let rows = smoke_train(&StylizedLoco, &assets, dir.path(), 3, &[]).unwrap();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let terms = row["reward_terms"].as_object().expect("reward_terms");
        for name in ["tracking_lin_vel", "tracking_ang_vel"] {
            let v = terms[name].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "reward term {name} = {v} in {row}");
        }
        assert!(row["info"]["command_speed"].as_f64().unwrap() > 0.0, "commands are drawn: {row}");
    }
    let report =
        smoke_evaluation(&StylizedLoco, "stylized_loco", &assets, dir.path(), (4, 0.5), &[]).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 4);
    assert_eq!(report.reference_start_episodes, 0);
    // No success test: the report says so, and gives the tracking errors and the falls.
    assert_eq!(report.graded_episodes, 0);
    for key in ["command_speed", "lin_vel_error", "ang_vel_error"] {
        let v = report.info_means.get(key).copied().unwrap_or(f32::NAN);
        assert!(v.is_finite() && v >= 0.0, "{key} = {v}: {:?}", report.info_means);
    }
    let falls: usize =
        report.end_reasons.iter().filter(|(k, _)| *k != "time_out" && *k != "blow_up").map(|(_, v)| v).sum();
    let minutes = report.mean_episode_length_s * 4.0 / 60.0;
    assert!(
        (report.terminations_per_minute - falls as f32 / minutes).abs()
            < 1e-3 * (1.0 + report.terminations_per_minute)
    );
    // The tracking errors per commanded-speed bin: every command lies in a bin, and only the
    // bins with steps have means.
    let speed = report.info_binned.iter().find(|g| g.by == "command_speed").expect("a speed grouping");
    assert_eq!((speed.bins.len(), speed.outside_steps), (5, 0), "{speed:?}");
    assert!(speed.bins.iter().map(|b| b.steps).sum::<u64>() > 0);
    for b in &speed.bins {
        assert_eq!(b.means.len(), if b.steps > 0 { 2 } else { 0 }, "{b:?}");
    }
    let md = std::fs::read_to_string(dir.path().join("eval/eval.md")).unwrap();
    assert!(md.contains("no success test") && md.contains("mean lin_vel_error"), "{md}");
    assert!(md.contains("| command_speed bin | steps | mean ang_vel_error | mean lin_vel_error |"), "{md}");
    assert!(
        !report.info_means.contains_key("blow_up"),
        "blow-ups are counted apart: {:?}",
        report.info_means
    );
    assert!(
        dir.path().join("eval/info_traces.png").is_file(),
        "the commanded and measured velocities are drawn"
    );
}

/// A style of one's own is data: a folder with clips made by the `physhsi data` tools (the
/// released dinosaur forward walk played 1.25× as fast, the high-knee sidestep mirrored) and a
/// style.toml.
#[test]
fn a_style_made_of_a_folder_trains_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("a_style_made_of_a_folder_trains_and_evaluates") else {
        return;
    };
    let style = tempfile::tempdir().unwrap();
    let clips = assets.dataset_dir().join("dataset_styleloco");
    let load = |name: &str| load_clip_file(&clips.join(name), Some("loco"), None).unwrap();
    let forward = retime_clip(&load("Dinosaur_FW.pt"), 1.25, QuatInterp::Slerp).unwrap();
    write_clip(&style.path().join("forward.clip.npz"), &forward).unwrap();
    let sideways = mirror_clip(&load("HighKnees_SW.pt")).unwrap();
    write_clip(&style.path().join("sideways.clip.npz"), &sideways).unwrap();
    let text = "name = \"mixed\"\ndescription = \"quick dinosaur forward, mirrored high-knee sideways\"\n\
                lin_vel_x = [0.0, 0.5]\nlin_vel_y = [-0.3, 0.3]\nang_vel_z = [0.0, 0.0]\n\
                [[clips]]\nfile = \"forward.clip.npz\"\nweight = 2.0\n\
                [[clips]]\nfile = \"sideways.clip.npz\"\nweight = 1.0\n";
    std::fs::write(style.path().join("style.toml"), text).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let set = format!("task.style_dir={}", style.path().display());
    let rows = smoke_train(&StylizedLoco, &assets, dir.path(), 2, &[&set]).unwrap();
    assert_eq!(rows.len(), 2);
    // The folder's ranges are the commands': v_x in [0, 0.5], v_y in [−0.3, 0.3], ω = 0 (the
    // built-in dinosaur style would command ω ≠ 0 in 60 % of draws and backward walking).
    let mut settings = smoke_settings(&StylizedLoco, &["task.reference_probability=0.0", &set]);
    let mut built = build_task(&StylizedLoco, &mut settings, &assets).unwrap();
    built.env.reset(5).unwrap();
    for i in 0..built.env.num_envs() {
        let [x, y, w] = command(&built.env.snapshot(i).unwrap());
        assert!((0.0..=0.5).contains(&x) && y.abs() <= 0.3 && w == 0.0, "env {i}: {x} {y} {w}");
    }
    let written = std::fs::read_to_string(dir.path().join("config.toml")).unwrap();
    assert!(written.contains(&style.path().display().to_string()), "the run's config names the style folder");
    let report =
        smoke_evaluation(&StylizedLoco, "stylized_loco", &assets, dir.path(), (2, 0.5), &[&set]).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 2);
}

/// Every reset lays a fresh rough map (the release puts each start on a random tile), the same
/// one for the same seed; `kind = "plane"` (set as a user would) leaves the plane alone; a
/// start is lifted out of the map.
#[test]
fn each_episode_walks_on_a_fresh_rough_map() {
    let Some(assets) = physhsi_assets::for_test("each_episode_walks_on_a_fresh_rough_map") else { return };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let mut world = World::new(model, &SimConfig::default()).unwrap();
    let sampler = CommandSampler::new(&Style::built_in("dinosaur").unwrap(), CommandConfig::default());
    let cfg = StylizedLocoConfig::for_profile(Profile::Paper);
    let mut env = StyleLocoEnv::new(cfg, ResetConfig::default(), sampler.clone(), None);
    let draw = |seed: u64, env: &mut StyleLocoEnv, world: &mut World| {
        env.reset(world, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
        world.terrain().map(|m| m.heights.clone())
    };
    let first = draw(1, &mut env, &mut world).expect("rough ground by default");
    assert_eq!(first.len(), 201 * 201);
    let (lo, hi) = first.iter().fold((f32::MAX, f32::MIN), |(a, b), h| (a.min(*h), b.max(*h)));
    assert!((lo + 0.035).abs() < 1e-6 && (hi - 0.035).abs() < 1e-6, "the release's ±3.5 cm: {lo} {hi}");
    assert_ne!(draw(2, &mut env, &mut world).unwrap(), first, "a new map per episode");
    assert_eq!(draw(1, &mut env, &mut world).unwrap(), first, "the seed fixes the map");
    assert!(world.resting_penetration() <= LIFT_TOLERANCE_M, "the start is out of the map");
    // Set the way a user sets it: the plane's table replaces the rough one whole.
    let mut settings = smoke_settings(&StylizedLoco, &["task.terrain.kind=plane"]);
    build_task(&StylizedLoco, &mut settings, &assets).expect("the plane, picked with --set");
    let mut flat = StylizedLocoConfig::for_profile(Profile::Paper);
    flat.terrain = TerrainConfig::Plane;
    let mut env = StyleLocoEnv::new(flat, ResetConfig::default(), sampler, None);
    assert_eq!(draw(1, &mut env, &mut world), None, "the plane alone");
}

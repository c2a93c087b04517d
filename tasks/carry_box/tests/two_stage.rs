//! The release's two-stage carry_box schedule (spec §7.4): stage 2 resumes stage 1's checkpoint
//! with the style weight 0.25 → 0.30 and the box-tilt termination on, and continues from exactly
//! what stage 1 saved — actor, critic, action noise, discriminator, every optimizer moment, the
//! learning rate, the iteration and env-step counters, the learner's RNG, the normalizers and
//! the episode statistics. (The simulated worlds are not serialized: a resumed run restarts its
//! environments from the run seed, so its first observations are new ones.)

use physhsi_core::learn::resume::Checkpoint;
use physhsi_core::run::smoke::{smoke_settings, smoke_train};
use physhsi_core::run::train::latest_checkpoint;
use physhsi_core::run::{Trainer, build_task};
use physhsi_task_carry_box::{CarryBox, STAGE_2_OVERRIDES};

#[test]
fn stage_two_resumes_exactly_what_stage_one_saved() {
    let Some(assets) = physhsi_assets::for_test("stage_two_resumes_exactly_what_stage_one_saved") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    smoke_train(&CarryBox, &assets, dir.path(), 4, &[]).unwrap();
    let stage_1 = latest_checkpoint(dir.path()).expect("stage 1 saved a checkpoint");

    let mut settings = smoke_settings(&CarryBox, &STAGE_2_OVERRIDES);
    assert!(
        settings.task.to_string().contains("box_tilt = true"),
        "stage 2 turns the box-tilt termination on"
    );
    let built = build_task(&CarryBox, &mut settings, &assets).unwrap();
    let trainer =
        Trainer::resume(&stage_1, Some(settings.learn.clone()), built.env, built.expert, None).unwrap();
    let resumed = dir.path().join("resumed.ckpt");
    trainer.save_checkpoint(&resumed).unwrap();

    let (saved, now) = (Checkpoint::load(&stage_1).unwrap(), Checkpoint::load(&resumed).unwrap());
    assert_eq!(saved.cfg.reward.style.weight(0), 0.25);
    assert_eq!(now.cfg.reward.style.weight(0), 0.3);
    assert_eq!(now.state.iteration, 4, "the iteration counter carries over");
    assert!(now.learner == saved.learner, "networks, optimizer moments or learning rate differ");
    let (mut a, b) = (saved.state, now.state);
    assert!(a.obs != b.obs, "the environments restart: the comparison below skips their observations");
    a.obs = b.obs.clone();
    assert!(a == b, "counters, RNG, normalizers, replay or episode statistics differ");
}

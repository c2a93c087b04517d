//! Proof that AMP imitation works (issue item 7b): a point mass whose reference windows move
//! counter-clockwise around the unit circle at speed 1, trained with the style reward only (plus
//! a 0.01 effort regularization), stays near the circle; the same setup with style weight 0
//! does not.
//!
//! Errors are means over steps 10–40 of 64 fresh episodes under the deterministic policy
//! (starts at radius U(0.5, 1.5), so part of the error is the approach to the circle).
//! Bounds: radial |‖p‖ − 1| < 0.25 and speed |‖v‖ − 1| < 0.25 after 100 iterations
//! (64 envs × 40 steps). Measured (paper objective, BCE + softplus reward, w_gp 1.0): radial
//! 0.192, speed 0.127; with style weight 0: radial 0.328, speed 0.862. Without the style reward
//! the point mass does not circulate (bound: speed error > 0.5); its radial error alone says
//! little, since a mass that stays where it starts (radius U(0.5, 1.5)) already scores ≈ 0.25.
//! The release's least-squares objective (w_gp 0.5), 80 iterations: radial 0.127, speed 0.077
//! (ignored test, run with `cargo test -p physhsi-learn --test amp_circle -- --ignored`).

mod common;

use common::{Circle, CircleExpert, circle_config, circle_errors};
use physhsi_learn::Runner;
use physhsi_learn::config::LearnConfig;
use physhsi_learn::losses::DiscObjective;

fn train(cfg: LearnConfig, iterations: usize) -> (f32, f32) {
    let mut runner = Runner::new(cfg, Circle::new(64), Some(Box::new(CircleExpert)), None).unwrap();
    let logs = runner.train(iterations).unwrap();
    for l in logs.iter().step_by(10) {
        println!(
            "it {:3} style {:.3} D(policy) {:+.3} D(ref) {:+.3} acc {:.2} gp {:.4}",
            l.iteration,
            l.reward_style,
            l.disc_logit_policy,
            l.disc_logit_expert,
            l.disc_accuracy,
            l.grad_penalty
        );
    }
    circle_errors(&runner.inference_policy(), 1234)
}

#[test]
fn style_reward_alone_imitates_the_circle() {
    let (radial, speed) = train(circle_config(1.0, 5), 100);
    println!("with style reward: radial error {radial:.3}, speed error {speed:.3}");
    let (radial0, speed0) = train(circle_config(0.0, 5), 100);
    println!("without style reward: radial error {radial0:.3}, speed error {speed0:.3}");
    assert!(
        radial < 0.25 && speed < 0.25,
        "AMP policy strays from the circle: radial {radial}, speed {speed}"
    );
    assert!(
        speed0 > 0.5,
        "without the style reward the policy should not circulate: radial {radial0}, speed {speed0}"
    );
}

/// Ignored in CI to keep the suite short (it repeats the training above with the release's
/// objective); run with `-- --ignored`.
#[test]
#[ignore]
fn least_squares_objective_also_imitates_the_circle() {
    let mut cfg = circle_config(1.0, 6);
    cfg.amp.objective = DiscObjective::LeastSquares;
    cfg.amp.grad_penalty = 0.5;
    let (radial, speed) = train(cfg, 80);
    println!("least squares: radial error {radial:.3}, speed error {speed:.3}");
    assert!(
        radial < 0.25 && speed < 0.25,
        "AMP (least squares) strays from the circle: radial {radial}, speed {speed}"
    );
}

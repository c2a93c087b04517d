use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::rsi::RsiSampler;

#[test]
fn rsi_draws_skills_by_probability_and_grounds_the_state() {
    let lib = two_skill_lib();
    let sampler = RsiSampler::new(&lib, &[("walk", 0.8), ("sit", 0.2)]).expect("known skills");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 10_000;
    let sit = lib.skill_index("sit").expect("skill");
    let mut sits = 0;
    for _ in 0..n {
        let r = sampler.sample(&lib, &mut rng);
        assert!((r.state.root_pos.z - (r.state.base_height + 0.05)).abs() < 1e-5);
        if r.skill == sit {
            sits += 1;
            assert_eq!(r.state.clip, 1);
            assert!(r.state.time * 60.0 < 100.0, "inside the skipped range: {}", r.state.time);
        }
    }
    let share = sits as f64 / n as f64;
    assert!((share - 0.2).abs() < 0.015, "{share}");
    assert!(RsiSampler::new(&lib, &[("walk", 0.0)]).is_err());
    assert!(RsiSampler::new(&lib, &[("run", 1.0)]).is_err());
}

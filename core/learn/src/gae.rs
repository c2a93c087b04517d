//! Generalised advantage estimation over a rollout stored step-major (`t·N + env`).

/// Advantages and returns of one reward channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Gae {
    /// Advantages, `T·N`.
    pub advantages: Vec<f32>,
    /// Returns `A + V`, `T·N`.
    pub returns: Vec<f32>,
}

/// GAE(γ, λ): `δ_t = r_t + γ V_{t+1} (1 − d_t) − V_t`, `A_t = δ_t + γλ (1 − d_t) A_{t+1}`, with
/// `values` of the `T` rollout steps (`T·N`), `last_values` (`N`) after the last step, and
/// `dones` (`T·N`). Time-out bootstrapping is already in `rewards`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    last_values: &[f32],
    dones: &[bool],
    n: usize,
    gamma: f32,
    lambda: f32,
) -> Gae {
    let t_len = rewards.len() / n.max(1);
    let mut advantages = vec![0.0f32; rewards.len()];
    let mut next_adv = vec![0.0f32; n];
    for t in (0..t_len).rev() {
        for e in 0..n {
            let i = t * n + e;
            let next_v = if t + 1 == t_len { last_values[e] } else { values[i + n] };
            let keep = if dones[i] { 0.0 } else { 1.0 };
            let delta = rewards[i] + gamma * next_v * keep - values[i];
            next_adv[e] = delta + gamma * lambda * keep * next_adv[e];
            advantages[i] = next_adv[e];
        }
    }
    let returns = advantages.iter().zip(values).map(|(a, v)| a + v).collect();
    Gae { advantages, returns }
}

/// Normalises to zero mean and unit standard deviation (f64 sums in index order).
pub fn normalize(v: &mut [f32]) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().map(|x| *x as f64).sum::<f64>() / n;
    let var = v.iter().map(|x| (*x as f64 - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let inv = 1.0 / (var.sqrt() + 1e-8);
    v.iter_mut().for_each(|x| *x = ((*x as f64 - mean) * inv) as f32);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two envs, three steps, a done in env 1 at t = 1: hand-computed advantages.
    #[test]
    fn matches_hand_computation_with_dones() {
        let (g, l) = (0.9f32, 0.5f32);
        let rewards = [1.0, 0.0, 0.0, 2.0, 1.0, 1.0];
        let values = [0.5, 0.1, 0.2, 0.3, 0.4, 0.6];
        let dones = [false, false, false, true, false, false];
        let last = [1.0, 2.0];
        let out = gae(&rewards, &values, &last, &dones, 2, g, l);
        // env 0: δ2 = 1 + .9·1 − .4 = 1.5; δ1 = 0 + .9·.4 − .2 = .16; δ0 = 1 + .9·.2 − .5 = .68
        let a2 = 1.5f32;
        let a1 = 0.16 + g * l * a2;
        let a0 = 0.68 + g * l * a1;
        // env 1: δ2 = 1 + .9·2 − .6 = 2.2; δ1 = 2 − .3 = 1.7 (done); δ0 = 0 + .9·.3 − .1 = .17
        let b2 = 2.2f32;
        let b1 = 1.7f32;
        let b0 = 0.17 + g * l * b1;
        let want = [a0, b0, a1, b1, a2, b2];
        for (a, b) in out.advantages.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        assert!((out.returns[0] - (a0 + 0.5)).abs() < 1e-5);
    }

    #[test]
    fn normalize_gives_zero_mean_unit_std() {
        let mut v = vec![1.0, 2.0, 3.0, 10.0];
        normalize(&mut v);
        let mean: f32 = v.iter().sum::<f32>() / 4.0;
        let var: f32 = v.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 3.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-5);
    }
}

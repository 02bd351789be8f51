//! Integration tests of sim-core (one binary; see STYLE.md).

mod alloc;
mod analytic;
mod conservation;
mod contacts;
mod determinism;
mod dynamics;
mod health;
mod jacobians;
mod ragdoll;
mod servo;

/// SplitMix64: a tiny seeded generator so tests need no RNG dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// A random configuration: random unit quaternions, angles in ±1.5 rad, positions in ±1 m.
pub fn random_q(model: &sim_core::Model, rng: &mut Rng) -> Vec<f64> {
    use sim_core::JointKind;
    let mut q = model.neutral_q();
    for b in &model.bodies()[1..] {
        let o = b.q_offset;
        let mut quat = |at: usize, q: &mut Vec<f64>| {
            let v: [f64; 4] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for k in 0..4 {
                q[at + k] = v[k] / n;
            }
        };
        match b.joint {
            JointKind::Free => {
                quat(o + 3, &mut q);
                for k in 0..3 {
                    q[o + k] = rng.uniform(-1.0, 1.0);
                }
            }
            JointKind::Ball => quat(o, &mut q),
            JointKind::Hinge { .. } => q[o] = rng.uniform(-1.5, 1.5),
            JointKind::Fixed => {}
        }
    }
    q
}

pub fn random_vec(n: usize, scale: f64, rng: &mut Rng) -> Vec<f64> {
    (0..n).map(|_| rng.uniform(-scale, scale)).collect()
}

pub fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

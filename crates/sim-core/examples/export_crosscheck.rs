//! Writes the data for `scripts/mujoco_crosscheck.py` and `scripts/mujoco_bench.py` into the
//! directory given on the command line:
//!
//! - `humanoid.xml`: the 40-DoF humanoid without contact or damping;
//! - `samples.json`: random states (MuJoCo coordinates: qpos, qvel, qfrc) and Puppetry's joint
//!   accelerations for them (qacc, MuJoCo coordinates);
//! - `humanoid_contact.xml`: the ragdoll scene with ground contact and damping, dropped from
//!   1 m, at dt = 1 ms, for the stepping benchmark.
//!
//! `cargo run --release -p sim-core --example export_crosscheck -- target/crosscheck`

use std::fmt::Write as _;
use std::path::PathBuf;

use sim_core::mjcf::{self, MjcfOptions};
use sim_core::{JointKind, Model, Workspace, aba, kinematics, scenes};

/// SplitMix64, seeded, so the samples are reproducible.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn random_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut q = model.neutral_q();
    for b in &model.bodies()[1..] {
        let o = b.q_offset;
        let quat_at = match b.joint {
            JointKind::Free => {
                for k in 0..3 {
                    q[o + k] = rng.uniform(-1.0, 1.0);
                }
                Some(o + 3)
            }
            JointKind::Ball => Some(o),
            JointKind::Hinge { .. } => {
                q[o] = rng.uniform(-1.5, 1.5);
                None
            }
            JointKind::Fixed => None,
        };
        if let Some(at) = quat_at {
            let v: [f64; 4] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for k in 0..4 {
                q[at + k] = v[k] / n;
            }
        }
    }
    q
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: export_crosscheck DIR")?,
    );
    std::fs::create_dir_all(&dir)?;
    let scene = scenes::ragdoll(1.0)?;
    let model = &scene.model;

    let plain = MjcfOptions {
        contact: false,
        damping: false,
        actuators: false,
        timestep: 1e-3,
    };
    std::fs::write(
        dir.join("humanoid.xml"),
        mjcf::export(model, &scene.q0, &plain)?,
    )?;
    let stepping = MjcfOptions {
        contact: true,
        damping: true,
        ..plain
    };
    std::fs::write(
        dir.join("humanoid_contact.xml"),
        mjcf::export(model, &scene.q0, &stepping)?,
    )?;

    let mut rng = Rng(2024);
    let mut ws = Workspace::new(model);
    let mut json = String::from("{\"samples\": [\n");
    let samples = 200;
    for i in 0..samples {
        let q = random_q(model, &mut rng);
        let v: Vec<f64> = (0..model.nv()).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let tau: Vec<f64> = (0..model.nv()).map(|_| rng.uniform(-20.0, 20.0)).collect();
        kinematics::update(model, &q, &v, &mut ws);
        ws.joint_force.copy_from_slice(&tau);
        aba::forward_dynamics(model, &mut ws, &[], &[]);
        let [qpos, qvel, qacc, qfrc] = mjcf::to_mujoco(model, &q, &v, &ws.qacc, &tau);
        let sep = if i + 1 < samples { "," } else { "" };
        writeln!(
            json,
            "{{\"qpos\": {qpos:?}, \"qvel\": {qvel:?}, \"qfrc\": {qfrc:?}, \"qacc\": {qacc:?}}}{sep}"
        )?;
    }
    json.push_str("]}\n");
    std::fs::write(dir.join("samples.json"), json)?;
    println!(
        "wrote humanoid.xml, humanoid_contact.xml and {samples} samples to {}",
        dir.display()
    );
    Ok(())
}

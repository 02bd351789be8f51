//! Issue 7's punch-to-target and time-control acceptance: actions built from the mid-reach
//! straights (`jab_short`, `cross_short`) for targets sampled in a 40 cm cube around the
//! example's hit point, played by a full-body character with balance and the arms'
//! feedforward, each trial from the same settled guard.
//!
//! - Punch to target: the simulated fist is within 3 cm of the target at the hit time in at
//!   least 90 of 100 seeded trials.
//! - Time control: the simulated fist runs behind its reference (which is on the target at the
//!   hit, by IK) by at most 20 ms — the delay is the shift that best lays the simulated path
//!   on the reference's over the punch — and α scales the fist's peak speed by α within 10 %.

use std::path::Path;

use control::action::{Action, ActionParams, Example};
use control::clip_library::ClipLibrary;
use control::crowd::full_stack_options;
use control::ik::TwoBoneChain;
use control::rng::SplitMix64;
use control::state_machine::{MachineBuilder, Play, StateId, Trigger};
use control::track::TrackRun;
use glam::DVec3;

const DT: f64 = 1e-3;
const NAMES: [&str; 2] = ["jab_short", "cross_short"];
/// Half the side of the target cube, m.
const HALF_CUBE_M: f64 = 0.2;
/// Longest delay searched for, s.
const MAX_DELAY_S: f64 = 0.08;

/// The settled guard, ready for a punch, and what the trials need to build one.
struct Bench {
    run: TrackRun,
    examples: Vec<(Example, TwoBoneChain, DVec3)>,
    states: [StateId; 2],
    skeleton: mocap::Skeleton,
}

fn bench() -> Bench {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
    let lib = ClipLibrary::load_dir(&dir).expect("the shipped clips load");
    let guard_clip = &lib.get("guard").expect("guard").clip;
    let mut options = full_stack_options(DT);
    options.tracking.arm_feedforward = true;
    let mut run = TrackRun::new(&lib.skeleton, guard_clip, options).expect("guard builds");
    let skeleton = lib.skeleton.clone();
    let examples = crate::hit_examples(&lib, &NAMES, &run.options.smoothing);
    let guard_curve = run.fit_clip(guard_clip).expect("fits");
    let mut b = MachineBuilder::new();
    let guard = b.state("guard", guard_curve, Play::Loop);
    let states = [0, 1].map(|k| b.state(NAMES[k], examples[k].0.curve.clone(), Play::Once));
    for (s, name) in states.iter().zip(NAMES) {
        b.transition(guard, *s, Trigger::Command(name.into()), 0.1);
        b.transition(*s, guard, Trigger::EndOfClip, 0.2);
    }
    run.play(b.build(guard).expect("builds")).expect("plays");
    for _ in 0..1000 {
        run.step();
    }
    Bench {
        run,
        examples,
        states,
        skeleton,
    }
}

/// One punch of example `k` at `offset` from its hit point, at speed `alpha`.
struct Trial {
    /// The simulated fist's distance to the target at the hit time, m.
    miss_m: f64,
    /// The delay of the simulated fist behind the reference's, s.
    delay_s: f64,
    /// The simulated fist's peak speed, m/s.
    peak_m_s: f64,
    /// Whether the target was within the arm's reach.
    reachable: bool,
}

fn punch(bench: &Bench, k: usize, offset: DVec3, alpha: f64) -> Trial {
    let mut run = bench.run.clone();
    let (ex, chain, fist) = &bench.examples[k];
    let params = ActionParams {
        target: Some(*fist + offset),
        alpha,
        ..ActionParams::default()
    };
    let mut action = Action::new(&bench.skeleton, vec![ex.clone()], params).expect("builds");
    // A cube corner can be out of reach: the arm then points at it, and the trial counts
    // whatever the fist does.
    let reachable = action.ik_report().expect("a target").reachable;
    let (clip, keys) = action.to_clip(120.0).expect("samples");
    let curve = run.fit_clip(&clip).expect("fits");
    let machine = run.reference.machine_mut().expect("a machine");
    machine
        .set_curve(bench.states[k], curve)
        .expect("not playing");
    assert!(machine.command(NAMES[k]));
    let target = *fist + offset + DVec3::new(0.0, run.ground_offset(), 0.0);
    let hit_t = run.time() + keys.hit_s;
    let hand = crate::effector_body(&run, chain);
    // Per step from 0.25 s before the hit to 0.1 s after: simulated and reference fist.
    let (mut sim, mut reference) = (Vec::new(), Vec::new());
    let mut miss_m = f64::NAN;
    while run.time() < hit_t + 0.1 {
        run.step();
        let s = run
            .world
            .world_from_body(run.character.body_id(hand))
            .transform_point(chain.tip);
        if (run.time() - hit_t).abs() < 0.5 * DT {
            miss_m = (s - target).length();
        }
        if run.time() >= hit_t - 0.25 {
            let p = run.reference.joint_pose();
            sim.push(s);
            reference.push(crate::effector_at(
                &bench.skeleton,
                chain,
                &p.rotations,
                &p.translations,
            ));
        }
    }
    let peak_m_s = sim
        .windows(2)
        .map(|w| (w[1] - w[0]).length() / DT)
        .fold(0.0, f64::max);
    // The shift (whole steps) that best lays the simulated path on the reference's.
    let lag = (0..=(MAX_DELAY_S / DT) as usize)
        .min_by(|&a, &b| {
            let cost = |d: usize| -> f64 {
                (d..sim.len())
                    .map(|i| (sim[i] - reference[i - d]).length_squared())
                    .sum::<f64>()
                    / (sim.len() - d) as f64
            };
            cost(a).total_cmp(&cost(b))
        })
        .unwrap_or(0);
    Trial {
        miss_m,
        delay_s: lag as f64 * DT,
        peak_m_s,
        reachable,
    }
}

fn offset_in_cube(rng: &mut SplitMix64) -> DVec3 {
    DVec3::new(
        HALF_CUBE_M * (2.0 * rng.unit() - 1.0),
        HALF_CUBE_M * (2.0 * rng.unit() - 1.0),
        HALF_CUBE_M * (2.0 * rng.unit() - 1.0),
    )
}

#[test]
fn punches_at_targets_in_a_40_cm_cube_land_within_3_cm_at_the_hit_in_90_of_100_trials() {
    let bench = bench();
    let mut rng = SplitMix64::new(7);
    let trials: Vec<Trial> = (0..100)
        .map(|_| {
            let k = usize::from(rng.unit() < 0.5);
            let offset = offset_in_cube(&mut rng);
            punch(&bench, k, offset, 1.0)
        })
        .collect();
    let within = trials.iter().filter(|t| t.miss_m <= 0.03).count();
    let mut misses: Vec<f64> = trials.iter().map(|t| t.miss_m).collect();
    misses.sort_by(f64::total_cmp);
    let mut delays: Vec<f64> = trials.iter().map(|t| t.delay_s).collect();
    delays.sort_by(f64::total_cmp);
    let reachable = trials.iter().filter(|t| t.reachable).count();
    eprintln!(
        "{within} of 100 within 3 cm at the hit ({reachable} within reach); miss median {:.1} mm, worst {:.1} mm; delay \
         median {:.0} ms, worst {:.0} ms",
        misses[50] * 1e3,
        misses[99] * 1e3,
        delays[50] * 1e3,
        delays[99] * 1e3
    );
    assert!(within >= 90, "{within} of 100 within 3 cm");
    assert!(
        delays[99] <= 0.02,
        "the simulated fist runs {} s behind",
        delays[99]
    );
}

#[test]
fn alpha_scales_the_simulated_fists_peak_speed_by_alpha_within_ten_percent() {
    let bench = bench();
    let mut rng = SplitMix64::new(11);
    let cases: Vec<(usize, DVec3)> = (0..10)
        .map(|_| (usize::from(rng.unit() < 0.5), offset_in_cube(&mut rng)))
        .collect();
    let mean_peak = |alpha: f64| {
        cases
            .iter()
            .map(|&(k, o)| punch(&bench, k, o, alpha).peak_m_s)
            .sum::<f64>()
            / cases.len() as f64
    };
    let base = mean_peak(1.0);
    for alpha in [0.7, 1.5] {
        let ratio = mean_peak(alpha) / base;
        eprintln!("α = {alpha}: peak speed × {ratio:.3}");
        assert!(
            (ratio / alpha - 1.0).abs() <= 0.1,
            "α = {alpha} scaled the peak speed by {ratio}"
        );
    }
}

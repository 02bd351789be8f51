//! The state machine on real capture (issue 7): the GAMES-105 idle, walk and turn clips chained
//! with blended transitions, the walk looped by blending its end into its start. The reference
//! travels on (each clip anchored where the last one was) with no jump in the root's position,
//! heading or joint rates beyond the clips' own.

use control::state_machine::{MachineBuilder, Play, Trigger};
use glam::{DQuat, DVec3};
use mocap::{CurveOptions, MotionCurve, Pose};

const DT: f64 = 1e-3;

fn yaw(q: DQuat) -> f64 {
    let f = q * DVec3::Z;
    f.x.atan2(f.z)
}

/// Wraps an angle difference into (−π, π].
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// Per step of `DT`: the largest root move (horizontal, m), heading change (rad) and joint
/// angular velocity change (rad/s), and the peak joint angular speed (rad/s).
#[derive(Default, Debug)]
struct Steps {
    root: f64,
    heading: f64,
    rate_change: f64,
    peak_rate: f64,
}

impl Steps {
    fn add(&mut self, a: &Pose, b: &Pose) {
        let d = b.translations[0] - a.translations[0];
        self.root = self.root.max(DVec3::new(d.x, 0.0, d.z).length());
        self.heading = self
            .heading
            .max(wrap(yaw(b.rotations[0]) - yaw(a.rotations[0])).abs());
        for j in 0..b.len() {
            self.peak_rate = self.peak_rate.max(b.angular_velocities[j].length());
            let c = (b.angular_velocities[j] - a.angular_velocities[j]).length();
            self.rate_change = self.rate_change.max(c);
        }
    }
}

#[test]
fn idle_walk_loops_and_a_turn_chain_without_jumps_and_travel_on() {
    let Some(dir) = puppetry_tests::corpus_or_skip("idle_walk_loops_and_a_turn_chain") else {
        return;
    };
    let load = |name: &str| {
        let path = dir.join("bvh-games105").join(name);
        let anim =
            mocap::load_bvh(&path, &mocap::BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        MotionCurve::fit(&anim.clip, &CurveOptions::default()).unwrap_or_else(|e| panic!("{e}"))
    };
    let curves = [
        load("idle.bvh"),
        load("walk_forward.bvh"),
        load("walk_and_turn_left.bvh"),
    ];
    // The clips' own steps.
    let mut own = Steps::default();
    for c in &curves {
        let n = (c.duration_s() / DT) as usize;
        let mut prev = c.evaluate(0.0);
        for k in 1..=n {
            let p = c.evaluate(k as f64 * DT);
            own.add(&prev, &p);
            prev = p;
        }
    }

    let mut b = MachineBuilder::new();
    let idle = b.state("idle", curves[0].clone(), Play::Once);
    let walk = b.state("walk", curves[1].clone(), Play::Once);
    let turn = b.state("turn", curves[2].clone(), Play::Once);
    let rest = b.state("rest", curves[0].clone(), Play::Once);
    b.transition(idle, walk, Trigger::EndOfClip, 0.3);
    // The walk loops by blending its last 0.2 s into its start, re-anchored each time.
    b.transition(walk, walk, Trigger::EndOfClip, 0.2);
    b.transition(walk, turn, Trigger::Command("turn".into()), 0.3);
    b.transition(turn, rest, Trigger::EndOfClip, 0.4);
    let mut m = b.build(idle).unwrap_or_else(|e| panic!("{e}"));

    let walk_starts = curves[0].duration_s() - 0.3;
    let start = curves[0].evaluate(0.0).translations[0];
    let mut steps = Steps::default();
    let mut prev = Pose::new(m.num_joints());
    m.advance(0.0);
    m.evaluate_into(0.0, &mut prev);
    let (mut turned_at, mut walked) = (None, 0.0f64);
    let total = 12.0;
    let mut pose = Pose::new(m.num_joints());
    for k in 1..=(total / DT) as usize {
        let t = k as f64 * DT;
        if turned_at.is_none() && t >= walk_starts + 4.0 {
            assert!(m.command("turn"));
            turned_at = Some(t);
            let p = prev.translations[0];
            walked = DVec3::new(p.x - start.x, 0.0, p.z - start.z).length();
        }
        m.advance(t);
        m.evaluate_into(t, &mut pose);
        steps.add(&prev, &pose);
        std::mem::swap(&mut prev, &mut pose);
    }
    eprintln!(
        "{} transitions; walked {walked:.2} m before the turn; per 1 ms step: root {:.2} mm \
         (clips {:.2}), heading {:.3}° (clips {:.3}°), joint rate change {:.3} rad/s (clips \
         {:.3}); peak joint rate {:.2} rad/s (clips {:.2})",
        m.transitions_fired(),
        steps.root * 1e3,
        own.root * 1e3,
        steps.heading.to_degrees(),
        own.heading.to_degrees(),
        steps.rate_change,
        own.rate_change,
        steps.peak_rate,
        own.peak_rate
    );
    assert_eq!(m.state_name(m.current()), "rest");
    // 1 s walk cycles over 4 s: 1 idle → walk, 4 loops, walk → turn, turn → rest.
    assert!(m.transitions_fired() >= 6, "{}", m.transitions_fired());
    // Each loop starts where the last one ended: the walk travels on rather than snapping back.
    assert!(walked > 2.0, "walked {walked} m in 4 s of walking");
    // No jump anywhere (a cut would move the root by decimetres, turn the heading by degrees
    // and change joint rates by tens of rad/s in one step). The root's path is blended by
    // velocity, so it moves no faster than in the clips; the joints' slerp adds ṡ·(difference)
    // to their rates where unlike poses blend (the standing idle into a walk under way), up to
    // 1.5 times the clips' peak; the heading and the change of the joint rates stay within
    // the clips' own.
    assert!(steps.root <= 1.05 * own.root, "{steps:?} vs {own:?}");
    assert!(steps.heading <= 1.05 * own.heading, "{steps:?} vs {own:?}");
    assert!(steps.rate_change <= own.rate_change, "{steps:?} vs {own:?}");
    assert!(
        steps.peak_rate <= 1.5 * own.peak_rate,
        "{steps:?} vs {own:?}"
    );
}

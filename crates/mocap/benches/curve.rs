//! MotionCurve: fitting a clip and evaluating the pose of every joint (what the tracking
//! controller does every simulation step).

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use mocap::{Clip, CurveOptions, MotionCurve};

/// A 65-joint clip (a Mixamo-sized rig) of 10 s at 120 Hz with smooth motion on every joint.
fn clip(joints: usize, frames: usize) -> Clip {
    let mut c = Clip {
        frame_time_s: 1.0 / 120.0,
        num_joints: joints,
        rotations: Vec::with_capacity(joints * frames),
        translations: Vec::with_capacity(joints * frames),
    };
    for f in 0..frames {
        let t = f as f64 / 120.0;
        for j in 0..joints {
            let axis = DVec3::new(1.0, j as f64 * 0.1, 0.5).normalize();
            c.rotations
                .push(DQuat::from_axis_angle(axis, (t * 2.0 + j as f64).sin()));
            c.translations.push(if j == 0 {
                DVec3::new(t, 1.0, 0.0)
            } else {
                DVec3::Y * 0.1
            });
        }
    }
    c
}

fn bench(c: &mut Criterion) {
    let clip = clip(65, 1200);
    c.bench_function("fit 65 joints x 1200 frames, smoothing", |b| {
        let options = CurveOptions::with_cutoff_hz(clip.frame_time_s, 6.0);
        b.iter(|| MotionCurve::fit(std::hint::black_box(&clip), &options))
    });
    let curve = MotionCurve::fit(&clip, &CurveOptions::default()).unwrap();
    let mut pose = curve.new_pose();
    let mut t = 0.0;
    c.bench_function("evaluate_into 65 joints", |b| {
        b.iter(|| {
            t = (t + 1e-3) % curve.duration_s();
            curve.evaluate_into(std::hint::black_box(t), &mut pose);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Integration tests of control (one binary; see STYLE.md).

mod actions;
mod alloc;
mod boxing;
mod clips;
mod continuous_play;
mod dance;
mod punch_target;
mod table_tennis;

use control::action::Example;
use control::clip_library::ClipLibrary;
use control::ik::{TwoBoneChain, world_pose};
use glam::DVec3;

/// The library's examples `names`, each fitted with `smoothing`, with its arm and where its
/// fist is at the hit (the examples' world frame).
pub fn hit_examples(
    lib: &ClipLibrary,
    names: &[&str],
    smoothing: &mocap::CurveOptions,
) -> Vec<(Example, TwoBoneChain, DVec3)> {
    names
        .iter()
        .map(|name| {
            let c = lib.get(name).expect("clip");
            let keys = c.keys.expect("keys");
            let ex = Example::fit(&c.clip, keys, smoothing).expect("fits");
            let chain = TwoBoneChain::arm(&lib.skeleton, keys.effector.side()).expect("arm");
            let p = ex.curve.evaluate(keys.hit_s);
            let fist = effector_at(&lib.skeleton, &chain, &p.rotations, &p.translations);
            (ex, chain, fist)
        })
        .collect()
}

/// Where the effector of `chain` is in the pose (`rotations`, `translations`) of
/// `skeleton`, world frame.
pub fn effector_at(
    skeleton: &mocap::Skeleton,
    chain: &TwoBoneChain,
    rotations: &[glam::DQuat],
    translations: &[DVec3],
) -> DVec3 {
    let (mut pos, mut ori) = (Vec::new(), Vec::new());
    world_pose(skeleton, rotations, translations, &mut pos, &mut ori);
    pos[chain.end] + ori[chain.end] * chain.tip
}

/// The plan body of `run`'s character that carries `chain`'s effector joint (its body frame is
/// the joint's, world-aligned at rest).
pub fn effector_body(run: &control::track::TrackRun, chain: &TwoBoneChain) -> usize {
    run.character
        .plan
        .bodies
        .iter()
        .position(|b| b.joint == chain.end)
        .expect("a hand body")
}

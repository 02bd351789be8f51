//! Integration tests of control (one binary; see STYLE.md).

mod actions;
mod alloc;
mod boxing;
mod clips;
mod continuous_play;
mod dance;
mod punch_target;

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
            let (mut pos, mut ori) = (Vec::new(), Vec::new());
            world_pose(
                &lib.skeleton,
                &p.rotations,
                &p.translations,
                &mut pos,
                &mut ori,
            );
            (ex, chain, pos[chain.end] + ori[chain.end] * chain.tip)
        })
        .collect()
}

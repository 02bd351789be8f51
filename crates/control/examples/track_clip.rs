//! Track a clip with a simulated character in your own loop, and read each body's world
//! transform for rendering: what a game would do each frame.
//!
//! ```sh
//! cargo run --release -p control --example track_clip -- assets/idle.bvh
//! ```

use control::track::{TrackOptions, TrackRun};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/idle.bvh".into());
    // Any BVH, ASF/AMC (its .asf beside it) or glTF file.
    let clip = mocap::load_any(std::path::Path::new(&path), None)?.animation;

    // Build the character from the clip's skeleton; the defaults track the upper body with
    // 12 Hz servos at 1 kHz and play the root and legs from the mocap.
    let mut run = TrackRun::new(&clip.skeleton, &clip.clip, TrackOptions::default())?;

    // Your game loop: a fixed simulation step, decoupled from rendering.
    let frame_time = 1.0 / 60.0;
    let steps_per_frame = (frame_time / run.options.dt).round() as usize;
    for frame in 0..120 {
        for _ in 0..steps_per_frame {
            run.step();
        }
        // Rendering: one rigid transform per body (rotation + translation, world, metres).
        if frame % 30 == 0 {
            println!("t = {:.2} s", run.time());
            for b in 0..run.character.body_count() {
                let x = run.world.world_from_body(run.character.body_id(b));
                let name = &run.character.plan.bodies[b].name;
                let p = x.translation;
                println!("  {name:<16} at ({:+.3}, {:+.3}, {:+.3})", p.x, p.y, p.z);
            }
        }
    }
    let m = run.metrics();
    println!(
        "upper-body joint RMS {:.2}°, fell: {}",
        m.upper_joint_rms_deg, m.fell
    );
    Ok(())
}

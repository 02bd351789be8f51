//! A long run (issue 10): the idle clip tracked for a simulated hour in full mode with the
//! virtual balance, sampled every simulated minute for foot drift, energy and memory.
//!
//! ```sh
//! cargo run --release -p control --example long_run -- [SECONDS] [CLIP]
//! ```
//!
//! SECONDS defaults to 3600, CLIP to the built-in idle clip (`assets/idle.bvh`). The reference
//! holds the clip's last pose (zero velocity) once the clip ends, so past 16 s this is quiet
//! standing. Each row: simulated time, the farthest a foot has moved while standing
//! (`foot_slide_m` of the metrics), each foot's horizontal distance from where it started, the
//! energy (kinetic + potential, J) and its change since the first sample, and the resident and
//! peak resident memory (MB, from `/proc/self/status`). The last line is one JSON object.

use control::crowd::{default_animation, full_stack_options};
use control::track::TrackRun;
use glam::DVec3;

/// Simulated seconds between two rows.
const SAMPLE_S: f64 = 60.0;
/// Step, s.
const DT: f64 = 1e-3;

/// `VmRSS` and `VmHWM` of this process, MB (10⁶ bytes), where `/proc` has them.
fn rss_mb() -> (Option<f64>, Option<f64>) {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return (None, None);
    };
    let field = |name: &str| {
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kb: f64 = line[name.len()..].split_whitespace().next()?.parse().ok()?;
        Some(kb * 1024.0 / 1e6)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn horizontal(p: DVec3) -> DVec3 {
    DVec3::new(p.x, 0.0, p.z)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = match args.next() {
        Some(s) => s.parse().map_err(|e| format!("SECONDS '{s}': {e}"))?,
        None => 3600.0,
    };
    let anim = match args.next() {
        Some(path) => mocap::load_any(std::path::Path::new(&path), None)?.animation,
        None => default_animation(),
    };
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, full_stack_options(DT))?;
    let feet =
        control::support::foot_bodies(&run.character).map(|f| f.map(|b| run.character.body_id(b)));
    let foot_at = |run: &TrackRun| {
        feet.map(|f| f.map(|id| horizontal(run.world.world_from_body(id).translation)))
    };
    let start = foot_at(&run);
    let e0 = run.world.energy();
    let (rss0, _) = rss_mb();

    println!(
        "t_s\tfoot_slide_m\tleft_from_start_m\tright_from_start_m\tenergy_j\tdenergy_j\trss_mb\tpeak_rss_mb"
    );
    let steps_per_sample = (SAMPLE_S / DT).round() as u64;
    let total = (seconds / DT).round() as u64;
    let mut max_from_start = [0.0f64; 2];
    let (mut e_min, mut e_max) = (e0, e0);
    let mut rss_first_sample = None;
    let mut rss_max = 0.0f64;
    let wall = std::time::Instant::now();
    let mut done = 0;
    while done < total {
        let n = steps_per_sample.min(total - done);
        for _ in 0..n {
            run.step();
        }
        done += n;
        let now = foot_at(&run);
        let from_start = [0, 1].map(|s| match (start[s], now[s]) {
            (Some(a), Some(b)) => a.distance(b),
            _ => f64::NAN,
        });
        for s in 0..2 {
            max_from_start[s] = max_from_start[s].max(from_start[s]);
        }
        let e = run.world.energy();
        e_min = e_min.min(e);
        e_max = e_max.max(e);
        let (rss, hwm) = rss_mb();
        let rss = rss.unwrap_or(f64::NAN);
        rss_first_sample.get_or_insert(rss);
        rss_max = rss_max.max(rss);
        let m = run.metrics();
        println!(
            "{:.0}\t{:.5}\t{:.5}\t{:.5}\t{:.3}\t{:+.4}\t{:.1}\t{:.1}",
            run.time(),
            m.foot_slide_m,
            from_start[0],
            from_start[1],
            e,
            e - e0,
            rss,
            hwm.unwrap_or(f64::NAN)
        );
        if m.non_finite || m.fell {
            eprintln!("the run fell or went non-finite at {:.1} s", run.time());
            break;
        }
    }
    let m = run.metrics();
    let e_end = run.world.energy();
    println!(
        "{{\"sim_seconds\":{},\"wall_seconds\":{:.1},\"fell\":{},\"non_finite\":{},\"foot_slide_m\":{},\"feet_max_from_start_m\":[{},{}],\"energy_start_j\":{},\"energy_end_j\":{},\"energy_min_j\":{},\"energy_max_j\":{},\"rss_start_mb\":{},\"rss_first_sample_mb\":{},\"rss_max_mb\":{},\"peak_rss_mb\":{}}}",
        run.time(),
        wall.elapsed().as_secs_f64(),
        m.fell,
        m.non_finite,
        m.foot_slide_m,
        max_from_start[0],
        max_from_start[1],
        e0,
        e_end,
        e_min,
        e_max,
        rss0.unwrap_or(f64::NAN),
        rss_first_sample.unwrap_or(f64::NAN),
        rss_max,
        rss_mb().1.unwrap_or(f64::NAN),
    );
    Ok(())
}

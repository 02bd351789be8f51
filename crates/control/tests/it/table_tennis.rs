//! The table-tennis scenario: seeded serves hit and returned, the ball's bounce.

use control::table_tennis::{TableTennis, TableTennisOptions};

#[test]
#[ignore = "exploration: prints a report"]
fn explore() {
    let var = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let serves = var("TT_SERVES", 10.0);
    let options = TableTennisOptions {
        seconds: 1.0 + 2.0 * serves,
        lead_s: var("TT_LEAD", 0.0),
        seed: var("TT_SEED", 1.0) as u64,
        aim: match std::env::var("TT_AIM").as_deref() {
            Ok("left") => control::table_tennis::Aim::Left,
            Ok("right") => control::table_tennis::Aim::Right,
            _ => control::table_tennis::Aim::Centre,
        },
        ..TableTennisOptions::default()
    };
    let mut s = TableTennis::new(&options).expect("builds");
    while !s.finished() {
        s.step();
    }
    for r in s.serves() {
        let m = r.meet.map(|m| m.position);
        eprintln!(
            "fh {} t {:.2} due {:?} swing {:?} γα {:?} meet {:?} hit {:?} v_out {:?} landing {:?} net {} closest {:.3}",
            r.forehand,
            r.launched_s,
            r.swing_due_s.map(|x| format!("{x:.2}")),
            r.swing_s.map(|x| format!("{x:.2}")),
            r.swing_params
                .map(|p| format!("{:.2} {:.2} {:.1}", p[0], p[1], p[2].to_degrees())),
            m.map(|p| format!("{:.2} {:.2} {:.2}", p.x, p.y, p.z)),
            r.hit_s.zip(r.meet).map(|(h, m)| format!("{:+.3}", h - m.t)),
            r.return_velocity
                .map(|v| format!("{:.2} {:.2} {:.2}", v.x, v.y, v.z)),
            r.landing
                .map(|(p, top)| format!("{:.2} {:.2} {:.2} {top}", p.x, p.y, p.z)),
            r.net,
            r.closest_m
        );
    }
    eprintln!("{:?}", s.report());
}

#[test]
#[ignore = "exploration: planned against simulated paddles at the hit"]
fn explore_paddle() {
    use control::table_tennis::rebound::{Rebound, heading};
    let options = TableTennisOptions {
        seconds: 21.0,
        ..TableTennisOptions::default()
    };
    let mut s = TableTennis::new(&options).expect("builds");
    while !s.finished() {
        s.step();
    }
    let grip = std::env::var("TT_GRIP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let rb = Rebound {
        restitution: control::table_tennis::ball::RESTITUTION,
        friction: control::table_tennis::ball::FRICTION,
        grip,
    };
    for r in s.serves() {
        let (Some((pn, pv)), Some((n, v, vin)), Some(out), Some(m)) =
            (r.planned_paddle, r.at_hit, r.return_velocity, r.meet)
        else {
            continue;
        };
        let model = rb.out(vin, v, n);
        let planned = rb.out(m.velocity, pv, pn);
        eprintln!(
            "fh {} face yaw planned {:+.1} sim {:+.1} | pitch planned {:.2} sim {:.2} | v_p planned {:.2} sim {:.2} | out {:.2} model(sim) {:.2} model(plan) {:.2} | out heading {:+.1} model {:+.1} plan {:+.1}",
            r.forehand,
            heading(pn).to_degrees(),
            heading(n).to_degrees(),
            pn.y,
            n.y,
            pv,
            v,
            out,
            model,
            planned,
            heading(out).to_degrees(),
            heading(model).to_degrees(),
            heading(planned).to_degrees()
        );
    }
}

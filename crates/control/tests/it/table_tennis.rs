//! The table-tennis scenario: seeded serves hit and returned, the ball's bounce.

use control::table_tennis::{TableTennisOptions, table_tennis};

#[test]
#[ignore = "exploration: prints a report"]
fn explore() {
    let serves: f64 = std::env::var("TT_SERVES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let lead: f64 = std::env::var("TT_LEAD")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let options = TableTennisOptions {
        seconds: 1.0 + 2.0 * serves,
        lead_s: lead,
        ..TableTennisOptions::default()
    };
    let t = std::time::Instant::now();
    let r = table_tennis(&options).expect("runs");
    eprintln!("{r:#?} in {:?}", t.elapsed());
}

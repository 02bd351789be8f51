//! `puppetry track`: a character built from the clip's skeleton follows the clip.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use control::track::{Mode, TrackOptions, TrackRun};
use control::tracking::TrackingParams;

/// Arguments of `puppetry track`.
#[derive(clap::Args, Debug)]
pub struct TrackArgs {
    /// The clip: BVH, or AMC (with --skeleton, or its CMU-named ASF beside it).
    pub clip: PathBuf,
    /// ASF skeleton for an AMC clip.
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// Which joints the physics drives.
    #[arg(long, value_enum, default_value = "upper-body")]
    pub mode: ModeArg,
    /// Balance control of the centre of mass over the feet (a virtual force on the stance legs).
    #[arg(long, value_enum, default_value = "none")]
    pub balance: BalanceArg,
    /// With `--balance virtual`: the stabilizer, which moves the stance legs' targets (ankle
    /// pitch on the measured centre of pressure, leg lengths on the feet's loads); off while
    /// glue is on.
    #[arg(long, value_enum, default_value = "on")]
    pub stabilizer: OnOff,
    /// Assists for a character that cannot stand yet: an external force holding the COM over
    /// its target (hand of God), stance feet held where they landed (glue), or both.
    #[arg(long, value_enum)]
    pub assist: Option<AssistArg>,
    /// How the glue holds a foot: springs at the sole's corners where it landed (springs), or
    /// the whole foot held as one rigid body that follows the mocap's foot, pivots and heel
    /// raises included, until the mocap lifts it (weld: keeps dancers up, with a glue force of
    /// one to three body weights).
    #[arg(long, value_enum, default_value = "springs")]
    pub glue: GlueArg,
    /// Assists only while needed: the hand of God and the spring glue act only while the
    /// capture point nears the edge of the support polygon or is beyond it (on), or all the
    /// time (off). The weld always holds.
    #[arg(long, value_enum, default_value = "on")]
    pub assist_gate: OnOff,
    /// Largest hand-of-God force, N (default 200).
    #[arg(long)]
    pub hog_cap: Option<f64>,
    /// Marker springs: landmarks on the bodies (every centre of mass, the far ends of hands,
    /// feet and head) pulled toward the same landmarks on the mocap by external forces. They
    /// add to joint tracking; "markers alone" is `--markers --joint-tracking off`.
    #[arg(long)]
    pub markers: bool,
    /// Joint servos toward the mocap (on), or none at all (off: zero servo gains, everything
    /// else still runs).
    #[arg(long, value_enum, default_value = "on")]
    pub joint_tracking: OnOff,
    /// Simulated seconds (default: the clip's duration).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Simulation step, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Servo stiffness per unit inertia k', 1/s² (default: a 12 Hz servo, 5685).
    #[arg(long)]
    pub stiffness: Option<f64>,
    /// Servo damping per unit inertia b', 1/s (default: critical damping).
    #[arg(long)]
    pub damping: Option<f64>,
    /// Implicit (stable) PD servos.
    #[arg(long)]
    pub stable_pd: bool,
    /// Stance-leg servos scaled by the inertia of the body they hold up (on), or by the foot
    /// below them like a swinging leg (off).
    #[arg(long, value_enum, default_value = "on")]
    pub stance_gains: OnOff,
    /// In full mode, how much higher than the mocap's a lifted swing foot is carried, m, from
    /// 0 (off) to 0.2: the simulated stance stands a little lower than the mocap's, and a
    /// swing foot skimming the floor would scuff it. Not under `--glue weld`, nor on a foot
    /// the glue holds.
    #[arg(long, default_value_t = 0.03)]
    pub clearance: f64,
    /// Body-part labels forced by joint name, one `joint name = label` per line (`pelvis`,
    /// `thigh.l`, `hand.r`, …), for skeletons whose names and structure mislead the labeller.
    #[arg(long)]
    pub parts: Option<PathBuf>,
    /// Write what the physics did as BVH on the clip's skeleton.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write a CSV row per step: time, normalised COM of the mocap estimate and of the
    /// simulation (s and p), support margin, assist force, balance torque, joint RMS.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `--mode` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum ModeArg {
    /// Root and legs follow the mocap; the rest is simulated.
    UpperBody,
    /// Everything is simulated.
    Full,
}

/// A switch.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnOff {
    /// Switched on.
    On,
    /// Switched off.
    Off,
}

/// `--balance` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum BalanceArg {
    /// The virtual-actuator balance controller with its default gains.
    Virtual,
    /// No balance control.
    None,
}

/// `--glue` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GlueArg {
    /// Spring-dampers at the sole's corners, anchored where the foot landed.
    Springs,
    /// The whole foot held as a rigid body following the mocap's foot.
    Weld,
}

impl GlueArg {
    /// The glue parameters this value names.
    pub fn params(self) -> control::glue::GlueParams {
        match self {
            GlueArg::Springs => control::glue::GlueParams::default(),
            GlueArg::Weld => control::glue::GlueParams::weld(),
        }
    }
}

/// `--assist` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssistArg {
    /// No assist.
    None,
    /// An external force on the pelvis toward the desired centre of mass.
    HandOfGod,
    /// Stance feet glued to the ground where they landed.
    Glue,
    /// Hand of God and glue.
    Both,
}

/// Servo gains from `--stiffness` and `--damping` (critical damping for the stiffness when
/// only it is given).
pub fn gains(stiffness: Option<f64>, damping: Option<f64>) -> anyhow::Result<TrackingParams> {
    let mut tracking = TrackingParams::default();
    if let Some(k) = stiffness {
        tracking.stiffness = k;
        tracking.damping = 2.0 * k.max(0.0).sqrt();
    }
    if let Some(b) = damping {
        tracking.damping = b;
    }
    let gain_ok = |x: f64| x >= 0.0 && x.is_finite();
    if !gain_ok(tracking.stiffness) || !gain_ok(tracking.damping) {
        bail!("--stiffness and --damping must be non-negative numbers");
    }
    Ok(tracking)
}

/// Runs `puppetry track`.
pub fn run(args: &TrackArgs) -> anyhow::Result<()> {
    if !(args.dt > 0.0 && args.dt.is_finite() && args.dt <= 0.1) {
        bail!(
            "--dt must be a positive step of at most 0.1 s, got {}",
            args.dt
        );
    }
    if let Some(s) = args.seconds
        && !(s >= 0.0 && s.is_finite())
    {
        bail!("--seconds must be a non-negative number, got {s}");
    }
    if !(args.clearance >= 0.0 && args.clearance <= 0.2) {
        bail!(
            "--clearance must be a height from 0 to 0.2 m, got {}",
            args.clearance
        );
    }
    let loaded = mocap::load_any(&args.clip, args.skeleton.as_deref())?;
    let anim = loaded.animation;
    if anim.clip.num_frames() == 0 {
        bail!("{}: the clip has no frames to track", args.clip.display());
    }
    let inputs: Vec<&std::path::Path> = std::iter::once(args.clip.as_path())
        .chain(args.skeleton.as_deref())
        .chain(args.parts.as_deref())
        .collect();
    for out in args.out.iter().chain(&args.trace) {
        crate::files::check_output(out, &inputs)?;
    }
    if let (Some(a), Some(b)) = (&args.out, &args.trace)
        && a == b
    {
        bail!("--out and --trace are the same file, {}", a.display());
    }
    let mut tracking = gains(args.stiffness, args.damping)?;
    tracking.stable_pd = args.stable_pd;
    let mode = match args.mode {
        ModeArg::UpperBody => Mode::UpperBody,
        ModeArg::Full => Mode::Full,
    };
    let mut options = TrackOptions {
        mode,
        dt: args.dt,
        tracking,
        stance_gains: args.stance_gains == OnOff::On,
        markers: args
            .markers
            .then(control::marker_springs::MarkerParams::default),
        joint_tracking: args.joint_tracking == OnOff::On,
        clearance: (args.clearance > 0.0).then_some(control::clearance::ClearanceParams {
            height_m: args.clearance,
            ..control::clearance::ClearanceParams::default()
        }),
        ..TrackOptions::default()
    };
    if let BalanceArg::Virtual = args.balance {
        options.balance = Some(control::balance::BalanceParams {
            stabilizer: (args.stabilizer == OnOff::On)
                .then(control::stabilizer::StabilizerParams::default),
            ..control::balance::BalanceParams::default()
        });
    }
    let assist = args.assist.unwrap_or(AssistArg::None);
    let mut hog = control::hand_of_god::HandOfGodParams::default();
    if let Some(cap) = args.hog_cap {
        if !(cap >= 0.0 && cap.is_finite()) {
            bail!("--hog-cap must be a non-negative number of newtons, got {cap}");
        }
        hog.cap_n = cap;
    }
    let mut glue = args.glue.params();
    if args.assist_gate == OnOff::Off {
        hog.gate = None;
        glue.gate = None;
    }
    if matches!(assist, AssistArg::HandOfGod | AssistArg::Both) {
        options.hand_of_god = Some(hog);
    }
    if matches!(assist, AssistArg::Glue | AssistArg::Both) {
        options.glue = Some(glue);
    }
    if let Some(parts) = &args.parts {
        let text = std::fs::read_to_string(parts)
            .with_context(|| format!("{}: cannot read the part labels", parts.display()))?;
        options.character.overrides = control::anatomy::Overrides::parse(&text)
            .map_err(|e| anyhow::anyhow!("{}:{e}", parts.display()))?;
    }
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options)
        .with_context(|| format!("{}: cannot build a character", args.clip.display()))?;
    let (omega_dt, flagged) = run.stability();
    if flagged {
        eprintln!(
            "warning: servo ω·dt = {omega_dt:.2} is too stiff for explicit PD at dt = {} s; \
             use --stable-pd or a smaller --dt",
            args.dt
        );
    }

    // Record the simulated motion at the clip's frame rate when asked.
    let frame_time = anim.clip.frame_time_s;
    let mut recorded = mocap::Clip {
        frame_time_s: frame_time,
        num_joints: anim.skeleton.len(),
        rotations: Vec::new(),
        translations: Vec::new(),
    };
    let (mut rot, mut tr) = (Vec::new(), Vec::new());
    let end = args.seconds.unwrap_or_else(|| run.reference.duration_s());
    let steps = (end / args.dt).round() as u64;
    let tty = std::io::stderr().is_terminal() && !args.json;
    let mut trace = args.trace.as_ref().map(|_| {
        let mut csv = String::with_capacity(96 * steps as usize + 128);
        csv.push_str(TRACE_HEADER);
        csv
    });
    let started = Instant::now();
    let mut next_frame = 0.0;
    let mut last_shown = 0;
    for i in 0..steps {
        if args.out.is_some() && run.time() + 1e-9 >= next_frame {
            run.simulated_frame(&mut rot, &mut tr);
            recorded.rotations.extend_from_slice(&rot);
            recorded.translations.extend_from_slice(&tr);
            next_frame += frame_time;
        }
        run.step();
        if let Some(csv) = trace.as_mut() {
            trace_row(csv, run.last_step());
        }
        if tty {
            let pct = (100 * (i + 1) / steps.max(1)) as usize;
            if pct != last_shown {
                last_shown = pct;
                eprint!("\r[{:<50}] {pct:3}%", "#".repeat(pct / 2));
            }
        }
    }
    if tty {
        eprintln!();
    }
    let wall = started.elapsed().as_secs_f64();
    let m = run.metrics();
    let steps_per_s = if wall > 0.0 {
        m.steps as f64 / wall
    } else {
        0.0
    };

    if let Some(out) = &args.out {
        let text = mocap::write_bvh(
            &anim.skeleton,
            &recorded,
            &mocap::BvhWriteOptions::default(),
        )
        .with_context(|| format!("{}: cannot write the simulated motion", out.display()))?;
        mocap::write_atomically(out, text.as_bytes())?;
    }

    if let (Some(path), Some(csv)) = (&args.trace, &trace) {
        mocap::write_atomically(path, csv.as_bytes())?;
    }

    let model = run.world.model();
    let mut report = serde_json::json!({
        "clip": args.clip.display().to_string(),
        "mode": mode.name(),
        "sim_seconds": m.sim_seconds,
        "dt": args.dt,
        "dof": model.nv(),
        "bodies": run.character.body_count(),
        "fell": m.fell,
        "fall_time_s": m.fall_time_s,
        "joint_rms_deg": m.joint_rms_deg,
        "upper_joint_rms_deg": m.upper_joint_rms_deg,
        "com_rms_m": m.com_rms_m,
        "root_rms_m": m.root_rms_m,
        "steps_per_s": steps_per_s,
        "health_resets": m.health_resets,
    });
    // The assist figures only when assists or balance were asked for, so the default output
    // keeps its documented keys.
    // Marker springs count as assists (external forces) and add their own mean.
    let assisted =
        args.assist.is_some() || matches!(args.balance, BalanceArg::Virtual) || args.markers;
    if let Some(obj) = report.as_object_mut() {
        if assisted {
            obj.insert("assist_mean_n".into(), m.assist_mean_n.into());
            obj.insert("assist_max_n".into(), m.assist_max_n.into());
            obj.insert("body_weight_n".into(), m.body_weight_n.into());
            obj.insert("balance_mean_nm".into(), m.balance_mean_nm.into());
            obj.insert("hand_of_god_mean_n".into(), m.hand_of_god_mean_n.into());
            obj.insert("glue_mean_n".into(), m.glue_mean_n.into());
            obj.insert("glue_torque_mean_nm".into(), m.glue_torque_mean_nm.into());
        }
        if args.markers {
            obj.insert("marker_mean_n".into(), m.marker_mean_n.into());
        }
        if mode == Mode::Full {
            obj.insert("foot_slide_m".into(), m.foot_slide_m.into());
            obj.insert(
                "reference_unsupported_s".into(),
                m.reference_unsupported_s.into(),
            );
            obj.insert("reference_on_ball_s".into(), m.reference_on_ball_s.into());
        }
    }
    if args.json {
        println!("{report}");
    } else {
        println!(
            "{} ({}): {:.2} s simulated at dt = {} s, {} bodies, {} DoF\n\
             fell: {}{}\njoint RMS {:.2}°, upper body {:.2}°, COM {:.3} m, root {:.3} m\n\
             {:.0} steps/s",
            args.clip.display(),
            mode.name(),
            m.sim_seconds,
            args.dt,
            run.character.body_count(),
            model.nv(),
            m.fell,
            m.fall_time_s
                .map(|t| format!(" at {t:.2} s"))
                .unwrap_or_default(),
            m.joint_rms_deg,
            m.upper_joint_rms_deg,
            m.com_rms_m,
            m.root_rms_m,
            steps_per_s
        );
        if assisted {
            println!(
                "assist: mean {:.1} N (hand of God {:.1} N, glue {:.1} N), max {:.1} N (body \
                 weight {:.1} N); balance torque mean {:.1} N·m",
                m.assist_mean_n,
                m.hand_of_god_mean_n,
                m.glue_mean_n,
                m.assist_max_n,
                m.body_weight_n,
                m.balance_mean_nm
            );
        }
        if args.markers {
            println!("marker springs: mean {:.1} N", m.marker_mean_n);
        }
    }
    if m.health_resets > 0 {
        eprintln!(
            "warning: the simulation blew up {} time(s) and was reset to the mocap each time; \
             try --stable-pd or a smaller --dt",
            m.health_resets
        );
    }
    if m.non_finite {
        bail!("the simulation became unstable (NaN); try --stable-pd or a smaller --dt");
    }
    Ok(())
}

/// Columns of `--trace`.
const TRACE_HEADER: &str = "t_s,com_s_mocap,com_p_mocap,com_s_sim,com_p_sim,support_margin_m,\
                            assist_n,balance_nm,joint_rms_deg\n";

/// Appends one `--trace` row; a missing value is an empty field.
fn trace_row(csv: &mut String, r: &control::track::StepReport) {
    use std::fmt::Write;
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:.5}")
        } else {
            String::new()
        }
    };
    let opt = |v: Option<f64>| v.map(num).unwrap_or_default();
    // Writing into a String cannot fail.
    let _ = writeln!(
        csv,
        "{:.4},{},{},{},{},{},{},{},{}",
        r.t,
        opt(r.com_reference.map(|c| c.x)),
        opt(r.com_reference.map(|c| c.y)),
        opt(r.com_simulated.map(|c| c.x)),
        opt(r.com_simulated.map(|c| c.y)),
        num(r.support_margin),
        num(r.assist_n),
        num(r.balance_nm),
        num(r.joint_rms_deg),
    );
}

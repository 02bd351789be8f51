//! `puppetry inspect`: what a motion file holds.

use std::path::Path;

use mocap::units::{rest_height_m, unit_name};

/// What `inspect` reports about a file.
pub struct Summary {
    /// `bvh`, `asf/amc` or `asf`.
    pub format: &'static str,
    /// Joints, roots included (BVH end sites are not joints).
    pub joints: usize,
    /// Values per frame.
    pub channels: usize,
    /// Frames.
    pub frames: usize,
    /// Seconds between frames.
    pub frame_time_s: f64,
    /// Seconds from the first to the last frame.
    pub duration_s: f64,
    /// Standing height of the rest pose, metres: lowest to highest joint or end site along Y.
    pub height_m: f64,
    /// The file's length unit, in words.
    pub unit: String,
}

/// Loads `file` and summarises it.
pub fn summarise(file: &Path, skeleton: Option<&Path>) -> anyhow::Result<Summary> {
    let loaded = mocap::load_any(file, skeleton)?;
    let a = &loaded.animation;
    Ok(Summary {
        format: loaded.format.name(),
        joints: a.skeleton.len(),
        channels: a.skeleton.channel_count(),
        frames: a.clip.num_frames(),
        frame_time_s: a.clip.frame_time_s,
        duration_s: a.clip.duration_s(),
        height_m: rest_height_m(&a.skeleton),
        unit: unit_name(a.skeleton.source_unit_m),
    })
}

impl Summary {
    /// One JSON object with the keys `format`, `joints`, `channels`, `frames`, `frame_time_s`,
    /// `duration_s` and `height_m`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "format": self.format,
            "joints": self.joints,
            "channels": self.channels,
            "frames": self.frames,
            "frame_time_s": self.frame_time_s,
            "duration_s": self.duration_s,
            "height_m": self.height_m,
        })
    }

    /// Aligned text, one field per line.
    pub fn to_text(&self, file: &Path) -> String {
        format!(
            "file:        {}\nformat:      {}\njoints:      {}\nchannels:    {}\nframes:      {}\n\
             frame time:  {} s ({:.3} fps)\nduration:    {:.3} s\n\
             height:      {:.3} m (rest pose, lowest to highest joint or end site)\n\
             unit:        {}\n",
            file.display(),
            self.format,
            self.joints,
            self.channels,
            self.frames,
            self.frame_time_s,
            1.0 / self.frame_time_s,
            self.duration_s,
            self.height_m,
            self.unit,
        )
    }
}

/// The `inspect` command.
pub fn run(file: &Path, skeleton: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let summary = summarise(file, skeleton)?;
    if json {
        println!("{}", summary.to_json());
    } else {
        print!("{}", summary.to_text(file));
    }
    Ok(())
}

//! Optical marker trajectories: C3D (binary) and TRC (text) readers, a TRC writer, and one
//! [`MarkerData`] model for both.
//!
//! Positions are converted to metres and to Puppetry's **Y-up** world on load. C3D files from
//! Vicon and Qualisys labs are Z up: a C3D file is rotated from Z up to Y up
//! (`(x, y, z) → (x, z, −y)`, a right-handed rotation) unless its `POINT:Y_SCREEN` parameter
//! says `+Y`/`-Y`. TRC files (OpenSim's convention) are taken as Y up as they stand.
//!
//! Missing samples (gaps) stay gaps: `None`. In C3D a sample is missing when its residual word is
//! negative, or when all three coordinates are exactly zero (the convention of several exporters
//! and of gap-recovery benchmarks); in TRC when its fields are empty or `NaN`.

mod c3d;
mod trc;

use std::path::Path;

use glam::DVec3;

use crate::LoadError;

pub use c3d::parse_c3d;
pub use trc::{parse_trc, write_trc};

/// Marker trajectories: names, rate, and per frame one optional position per marker.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerData {
    /// Marker labels as stored in the file (a C3D subject prefix such as `Male:` is kept; see
    /// [`MarkerData::find`]).
    pub names: Vec<String>,
    /// Sampling rate, Hz.
    pub frame_rate_hz: f64,
    /// Metres per unit of the source file (0.001 for millimetres).
    pub source_unit_m: f64,
    /// `frames[f][m]`: world position of marker `m` at frame `f`, metres, Y up; `None` for a gap.
    pub frames: Vec<Vec<Option<DVec3>>>,
}

impl MarkerData {
    /// Number of frames.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// Number of markers.
    pub fn num_markers(&self) -> usize {
        self.names.len()
    }

    /// Index of the marker called `name`, matching either the whole label or the part after its
    /// last `:` (C3D labels often carry a subject prefix, `Male:LFHD`).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names
            .iter()
            .position(|n| n == name)
            .or_else(|| self.names.iter().position(|n| bare_name(n) == name))
    }

    /// The trajectories low-pass filtered with a Gaussian kernel whose −3 dB frequency is
    /// `cutoff_hz` (σ = 0.1325 / cutoff seconds, kernel cut at 3σ), zero lag. Only present
    /// samples are averaged (weights renormalised), and gaps stay gaps.
    pub fn smoothed(&self, cutoff_hz: f64) -> MarkerData {
        let sigma = 0.1325 / cutoff_hz * self.frame_rate_hz; // in frames
        if !(sigma.is_finite() && sigma > 0.3) {
            return self.clone();
        }
        let radius = (3.0 * sigma).ceil() as usize;
        let weights: Vec<f64> = (0..=radius)
            .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
            .collect();
        let n = self.num_frames();
        let mut out = self.clone();
        for m in 0..self.num_markers() {
            for f in 0..n {
                if self.frames[f][m].is_none() {
                    continue;
                }
                let (mut sum, mut w) = (DVec3::ZERO, 0.0);
                for g in f.saturating_sub(radius)..(f + radius + 1).min(n) {
                    if let Some(p) = self.frames[g][m] {
                        let k = weights[f.abs_diff(g)];
                        sum += p * k;
                        w += k;
                    }
                }
                out.frames[f][m] = Some(sum / w);
            }
        }
        out
    }

    /// Number of missing samples over all frames and markers.
    pub fn gap_count(&self) -> usize {
        self.frames
            .iter()
            .map(|f| f.iter().filter(|p| p.is_none()).count())
            .sum()
    }
}

/// A label without its subject prefix: the part after the last `:`.
pub fn bare_name(label: &str) -> &str {
    label.rsplit(':').next().unwrap_or(label).trim()
}

/// Where and what a binary reader found wrong (0-based byte offset).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("byte {offset}: expected {expected}, found {found}")]
pub struct BinaryError {
    /// 0-based byte offset of the offending field.
    pub offset: u64,
    /// What the format allows there.
    pub expected: String,
    /// What the file has there.
    pub found: String,
}

/// Loads a `.c3d` or `.trc` file by its extension (case-insensitive), naming the file in errors.
pub fn load_markers(path: &Path) -> Result<MarkerData, LoadError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    match ext.as_str() {
        "c3d" => {
            let bytes = std::fs::read(path).map_err(io)?;
            parse_c3d(&bytes).map_err(|e| LoadError::Binary {
                path: path.to_path_buf(),
                offset: e.offset,
                expected: e.expected,
                found: e.found,
            })
        }
        "trc" => {
            let text = std::fs::read_to_string(path).map_err(io)?;
            parse_trc(&text).map_err(|source| LoadError::Parse {
                path: path.to_path_buf(),
                source,
            })
        }
        _ => Err(LoadError::Format {
            path: path.to_path_buf(),
            message: "expected a marker file ending in .c3d or .trc".into(),
        }),
    }
}

/// Metres per unit for a unit name (`mm`, `cm`, `m`, `in`), case-insensitive.
pub(crate) fn unit_m(name: &str) -> Option<f64> {
    Some(match name.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeters" | "millimetres" => 0.001,
        "cm" | "centimeters" | "centimetres" => 0.01,
        "dm" => 0.1,
        "m" | "meters" | "metres" => 1.0,
        "in" | "inch" | "inches" => 0.0254,
        _ => return None,
    })
}

//! Animation samplers (glTF 2.0 §3.11 and Appendix C): a node's translation or rotation track
//! read from its accessors and evaluated at any time with LINEAR, STEP or CUBICSPLINE
//! interpolation.

use ::gltf::json::Root;
use glam::{DQuat, DVec3, DVec4};

use super::buffer::{get, read_accessor};
use super::invalid;
use super::nodes::NodePose;
use crate::ParseError;

/// How a sampler interpolates between keys.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Interpolation {
    Linear,
    Step,
    /// Hermite with in-tangent, value, out-tangent per key.
    CubicSpline,
}

/// Output values of one channel (three per key for CUBICSPLINE: in-tangent, value, out-tangent).
pub(super) enum Values {
    Translation(Vec<DVec3>),
    Rotation(Vec<DVec4>),
}

/// One translation or rotation channel with its sampler's data.
pub(super) struct Track {
    pub(super) node: usize,
    pub(super) times: Vec<f64>,
    interpolation: Interpolation,
    pub(super) values: Values,
}

pub(super) fn read_tracks(
    root: &Root,
    animation: &::gltf::json::Animation,
    index: usize,
    buffers: &[Vec<u8>],
) -> Result<Vec<Track>, ParseError> {
    use ::gltf::json::animation::{Interpolation as Interp, Property};
    use ::gltf::json::validation::Checked;
    let mut tracks = Vec::new();
    for (c, channel) in animation.channels.iter().enumerate() {
        let here = format!("animations[{index}].channels[{c}]");
        let property = match channel.target.path {
            Checked::Valid(p) => p,
            Checked::Invalid => return Err(invalid(format!("{here}.target.path is not known"))),
        };
        if !matches!(property, Property::Translation | Property::Rotation) {
            continue; // scale and morph weights are not part of a Clip
        }
        let node = channel.target.node.value();
        get(&root.nodes, node, &format!("{here}.target.node"))?;
        let s = channel.sampler.value();
        let sampler = get(&animation.samplers, s, &format!("{here}.sampler"))?;
        let where_ = format!("animations[{index}].samplers[{s}]");
        let interpolation = match sampler.interpolation {
            Checked::Valid(Interp::Linear) => Interpolation::Linear,
            Checked::Valid(Interp::Step) => Interpolation::Step,
            Checked::Valid(Interp::CubicSpline) => Interpolation::CubicSpline,
            Checked::Invalid => {
                return Err(invalid(format!("{where_}.interpolation is not known")));
            }
        };
        let input = sampler.input.value();
        let (times, dims) = read_accessor(root, input, buffers, &format!("{where_}.input"))?;
        if dims != 1 {
            return Err(invalid(format!("{where_}.input is not a SCALAR accessor")));
        }
        if times.is_empty() {
            return Err(invalid(format!("{where_}.input has no keys")));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
            return Err(invalid(format!(
                "{where_}.input: key times are not finite and increasing"
            )));
        }
        let output = sampler.output.value();
        let (raw, dims) = read_accessor(root, output, buffers, &format!("{where_}.output"))?;
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let want = if property == Property::Translation {
            3
        } else {
            4
        };
        if dims != want || raw.len() != times.len() * per_key * want {
            return Err(invalid(format!(
                "{where_}.output: expected {} VEC{want} values for {} keys, found {} VEC{dims}",
                times.len() * per_key,
                times.len(),
                raw.len() / dims.max(1)
            )));
        }
        if raw.iter().any(|v| !v.is_finite()) {
            return Err(invalid(format!("{where_}.output has a non-finite value")));
        }
        let values = if want == 3 {
            Values::Translation(
                raw.chunks_exact(3)
                    .map(|c| DVec3::new(c[0], c[1], c[2]))
                    .collect(),
            )
        } else {
            Values::Rotation(
                raw.chunks_exact(4)
                    .map(|c| DVec4::new(c[0], c[1], c[2], c[3]))
                    .collect(),
            )
        };
        tracks.push(Track {
            node,
            times,
            interpolation,
            values,
        });
    }
    Ok(tracks)
}

impl Track {
    /// Writes this channel's value at `t` into the node's local transform.
    pub(super) fn apply(&self, t: f64, pose: &mut NodePose) {
        let n = self.times.len();
        // Key k with times[k] ≤ t < times[k+1]; held at the ends.
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 1);
        let (k1, s, dt) = if k + 1 < n && t > self.times[k] {
            let dt = self.times[k + 1] - self.times[k];
            let s = if dt > 0.0 {
                ((t - self.times[k]) / dt).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (k + 1, s, dt)
        } else {
            (k, 0.0, 0.0)
        };
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value_at = |i: usize| if cubic { 3 * i + 1 } else { i };
        // Hermite basis (glTF Appendix C): p = h00 v_k + h10 dt b_k + h01 v_k+1 + h11 dt a_k+1.
        let (s2, s3) = (s * s, s * s * s);
        let h = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            (s3 - 2.0 * s2 + s) * dt,
            3.0 * s2 - 2.0 * s3,
            (s3 - s2) * dt,
        ];
        match &self.values {
            Values::Translation(v) => {
                pose.translation[self.node] = match self.interpolation {
                    Interpolation::Step => v[k],
                    Interpolation::Linear => v[k].lerp(v[k1], s),
                    Interpolation::CubicSpline => {
                        h[0] * v[value_at(k)]
                            + h[1] * v[3 * k + 2]
                            + h[2] * v[value_at(k1)]
                            + h[3] * v[3 * k1]
                    }
                };
            }
            Values::Rotation(v) => {
                let quat = |p: DVec4| DQuat::from_vec4(p.normalize_or(DVec4::W));
                pose.rotation[self.node] = match self.interpolation {
                    Interpolation::Step => quat(v[k]),
                    Interpolation::Linear => quat(v[k]).slerp(quat(v[k1]), s).normalize(),
                    Interpolation::CubicSpline => quat(
                        h[0] * v[value_at(k)]
                            + h[1] * v[3 * k + 2]
                            + h[2] * v[value_at(k1)]
                            + h[3] * v[3 * k1],
                    ),
                };
            }
        }
    }
}

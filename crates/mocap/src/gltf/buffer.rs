//! Buffers and accessors: the bytes of every buffer (GLB chunk, `data:` URI or external file)
//! and typed reads of accessor elements with every offset and length checked (glTF 2.0 §3.6).

use ::gltf::json::Root;
use base64::Engine as _;

use super::invalid;
use crate::ParseError;

/// Elements above which an accessor without a buffer view (all zeros) is rejected.
const MAX_ZERO_ELEMENTS: usize = 10_000_000;

/// The bytes of every buffer, checked against its declared `byteLength`.
pub(super) fn load_buffers(
    root: &Root,
    blob: Option<&[u8]>,
    external: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) -> Result<Vec<Vec<u8>>, ParseError> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let data = match buffer.uri.as_deref() {
            None => blob.map(<[u8]>::to_vec).ok_or_else(|| {
                invalid(format!(
                    "buffers[{i}] refers to the GLB binary chunk, which is missing"
                ))
            })?,
            Some(uri) if uri.starts_with("data:") => {
                let (_, payload) = uri.split_once(";base64,").ok_or_else(|| {
                    invalid(format!("buffers[{i}].uri is a data URI without ';base64,'"))
                })?;
                base64::engine::general_purpose::STANDARD
                    .decode(payload.trim_end())
                    .map_err(|e| invalid(format!("buffers[{i}].uri: bad base64: {e}")))?
            }
            Some(uri) => external(uri).map_err(|e| invalid(format!("buffers[{i}]: {e}")))?,
        };
        let declared = buffer.byte_length.0;
        if (data.len() as u64) < declared {
            return Err(invalid(format!(
                "buffers[{i}]: byteLength is {declared} but the data has {} bytes",
                data.len()
            )));
        }
        out.push(data);
    }
    Ok(out)
}

/// Element `i` of a top-level glTF array, or an error naming the referring field.
pub(super) fn get<'a, T>(items: &'a [T], i: usize, what: &str) -> Result<&'a T, ParseError> {
    items
        .get(i)
        .ok_or_else(|| invalid(format!("{what} refers to index {i}, which does not exist")))
}

/// A `u64` byte count or offset from the file as `usize`.
fn size(v: u64, what: &str) -> Result<usize, ParseError> {
    usize::try_from(v).map_err(|_| invalid(format!("{what} = {v} is too large")))
}

/// The elements of accessor `a` as `f64`s, `count × components` of them: floats as stored,
/// normalised integers mapped to [−1, 1] or [0, 1] (glTF §3.11, "animation samplers"), other
/// integers as their values.
pub(super) fn read_accessor(
    root: &Root,
    a: usize,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<(Vec<f64>, usize), ParseError> {
    read_elements(root, a, buffers, what, false)
}

/// [`read_accessor`] for a MAT4 accessor of FLOATs (check with [`accessor_format`] first):
/// 16 values per element, column-major as stored.
pub(super) fn read_mat4_accessor(
    root: &Root,
    a: usize,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<Vec<f64>, ParseError> {
    read_elements(root, a, buffers, what, true).map(|(values, _)| values)
}

/// The element type of an accessor (glTF 2.0 §3.6.2.2), for checking an attribute's format.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Format {
    /// SCALAR, VEC2 … MAT4.
    pub(super) type_: ::gltf::json::accessor::Type,
    /// BYTE … FLOAT.
    pub(super) component: ::gltf::json::accessor::ComponentType,
    /// Integers mapped to [0, 1] or [−1, 1].
    pub(super) normalized: bool,
}

impl std::fmt::Display for Format {
    /// As glTF spells it: `VEC4 of UNSIGNED_BYTE (normalized)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use ::gltf::json::accessor::{ComponentType as C, Type as T};
        let ty = match self.type_ {
            T::Scalar => "SCALAR",
            T::Vec2 => "VEC2",
            T::Vec3 => "VEC3",
            T::Vec4 => "VEC4",
            T::Mat2 => "MAT2",
            T::Mat3 => "MAT3",
            T::Mat4 => "MAT4",
        };
        let component = match self.component {
            C::I8 => "BYTE",
            C::U8 => "UNSIGNED_BYTE",
            C::I16 => "SHORT",
            C::U16 => "UNSIGNED_SHORT",
            C::U32 => "UNSIGNED_INT",
            C::F32 => "FLOAT",
        };
        let normalized = if self.normalized { " (normalized)" } else { "" };
        write!(f, "{ty} of {component}{normalized}")
    }
}

/// The element type of accessor `a`, or an error naming the referring field `what`.
pub(super) fn accessor_format(root: &Root, a: usize, what: &str) -> Result<Format, ParseError> {
    use ::gltf::json::accessor::GenericComponentType;
    use ::gltf::json::validation::Checked;
    let accessor = get(&root.accessors, a, what)?;
    match (accessor.type_, accessor.component_type) {
        (Checked::Valid(type_), Checked::Valid(GenericComponentType(component))) => Ok(Format {
            type_,
            component,
            normalized: accessor.normalized,
        }),
        _ => Err(invalid(format!(
            "{what}: accessors[{a}] has an unknown type or componentType"
        ))),
    }
}

fn read_elements(
    root: &Root,
    a: usize,
    buffers: &[Vec<u8>],
    what: &str,
    allow_mat4: bool,
) -> Result<(Vec<f64>, usize), ParseError> {
    use ::gltf::json::accessor::{ComponentType, GenericComponentType, Type};
    use ::gltf::json::validation::Checked;
    let accessor = get(&root.accessors, a, what)?;
    let dims = match accessor.type_ {
        Checked::Valid(Type::Scalar) => 1,
        Checked::Valid(Type::Vec2) => 2,
        Checked::Valid(Type::Vec3) => 3,
        Checked::Valid(Type::Vec4) => 4,
        // Only FLOAT matrices are read (callers check with `accessor_format`): their columns
        // are 4-byte aligned, so there is no column padding to skip.
        Checked::Valid(Type::Mat4) if allow_mat4 => 16,
        _ => return Err(invalid(format!("accessors[{a}]: type not expected here"))),
    };
    let Checked::Valid(GenericComponentType(ct)) = accessor.component_type else {
        return Err(invalid(format!("accessors[{a}]: unknown componentType")));
    };
    if dims == 16 && ct != ComponentType::F32 {
        return Err(invalid(format!(
            "accessors[{a}]: a MAT4 of integers is not supported"
        )));
    }
    if accessor.sparse.is_some() {
        return Err(invalid(format!(
            "accessors[{a}]: sparse accessors are not supported"
        )));
    }
    let count = size(accessor.count.0, &format!("accessors[{a}].count"))?;
    let Some(view_index) = accessor.buffer_view else {
        // No buffer view: all zeros (glTF §3.6.2.3).
        if count > MAX_ZERO_ELEMENTS {
            return Err(invalid(format!(
                "accessors[{a}]: count {count} is implausibly large"
            )));
        }
        return Ok((vec![0.0; count * dims], dims));
    };
    let v = view_index.value();
    let view = get(&root.buffer_views, v, &format!("accessors[{a}].bufferView"))?;
    let data = get(
        buffers,
        view.buffer.value(),
        &format!("bufferViews[{v}].buffer"),
    )?;
    let comp = match ct {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    };
    let elem = comp * dims;
    let stride = view.byte_stride.map_or(elem, |s| s.0);
    let view_offset = size(view.byte_offset.map_or(0, |o| o.0), "byteOffset")?;
    let view_len = size(view.byte_length.0, "byteLength")?;
    let offset = size(accessor.byte_offset.map_or(0, |o| o.0), "byteOffset")?;
    let view_bytes = view_offset
        .checked_add(view_len)
        .and_then(|end| data.get(view_offset..end))
        .ok_or_else(|| invalid(format!("bufferViews[{v}] lies outside its buffer")))?;
    let needed = match count {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem)),
    }
    .and_then(|x| x.checked_add(offset));
    if needed.is_none_or(|n| n > view_bytes.len()) || stride < elem {
        return Err(invalid(format!(
            "accessors[{a}]: {count} elements of {elem} bytes (stride {stride}, offset {offset}) \
             do not fit in bufferViews[{v}] of {} bytes",
            view_bytes.len()
        )));
    }
    let normalized = accessor.normalized;
    let mut out = Vec::with_capacity(count * dims);
    for i in 0..count {
        let base = offset + i * stride;
        for c in 0..dims {
            let at = base + c * comp;
            let b = &view_bytes[at..at + comp];
            let x = match ct {
                ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                ComponentType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                ComponentType::I8 if normalized => (f64::from(b[0] as i8) / 127.0).max(-1.0),
                ComponentType::U8 if normalized => f64::from(b[0]) / 255.0,
                ComponentType::I16 if normalized => {
                    (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
                }
                ComponentType::U16 if normalized => {
                    f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0
                }
                ComponentType::I8 => f64::from(b[0] as i8),
                ComponentType::U8 => f64::from(b[0]),
                ComponentType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                ComponentType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            };
            out.push(x);
        }
    }
    Ok((out, dims))
}

//! mocap integration tests: one binary, one module per concern.

mod acclaim;
mod bvh;
mod curve;
mod fuzz;
mod gltf;
mod malformed;
mod markers;
mod skin;

/// A small BVH in centimetres: a 6-channel root with one 3-channel child and an end site.
/// Line numbers are referred to by the malformed-input table.
pub const SMALL_BVH: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 90 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 -85 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 170 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 4 5 6 7 8 9
1 2 3 4 5 6 7 8 9
";

/// A two-bone ASF in CMU units (line numbers used by the malformed-input table).
pub const SMALL_ASF: &str = "# comment
:version 1.10
:name test
:units
  mass 1.0
  length 0.45
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name lfemur
    direction 0 -1 0
    length 7
    axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
    id 2
    name ltibia
    direction 0 -1 0
    length 7
    axis 0 0 20 XYZ
    dof rx
    limits (-10.0 170.0)
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
";

/// Two frames of motion for [`SMALL_ASF`]; line 1 holds a byte that is not UTF-8.
pub const SMALL_AMC: &[u8] = b"# comment \xe9 in Latin-1
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 4 5 6
lfemur 1 2 3
ltibia 4
2
root 1 2 3 4 5 6
lfemur 1 2 3
ltibia 4
";

/// Replaces line `line` (1-based) of `text` with `with` (`None` deletes it). Lines end in LF.
pub fn replace_line(text: &str, line: usize, with: Option<&str>) -> String {
    let mut out = String::new();
    for (i, l) in text.lines().enumerate() {
        if i + 1 == line {
            if let Some(w) = with {
                out.push_str(w);
                out.push('\n');
            }
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

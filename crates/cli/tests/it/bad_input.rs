//! Every bad-input class against every subcommand that reads or writes files (issue 10): each
//! must exit with status 2 and print exactly one line, `error: …`, naming the file; inputs are
//! left as they were and no output (or temporary file) is left behind.
//!
//! `cargo test --release -p puppetry --test it bad_input -- --nocapture` prints the table of
//! class → message.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{SMALL_BVH, idle_clip, puppetry, stderr, temp_dir, virtual_trc, write};

/// The first bytes of a PNG file: what a user gets by renaming a screenshot.
const PNG: &[u8] = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10\0\0\0\x10\x08\x06\0\0\0";

/// An ASF whose bones are not the ones its AMC names (the AMC moves `rfemur`).
const ASF: &str = ":version 1.10
:name mismatch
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
     axis 0 0 20  XYZ
    dof rx ry rz
  end
:hierarchy
  begin
    root lfemur
  end
";
const AMC: &str = ":FULLY-SPECIFIED
:DEGREES
1
root 0 17 0 0 0 0
rfemur 10 0 0
";

/// The fixture folder: every kind of file the cases read.
struct Files {
    dir: PathBuf,
}

impl Files {
    fn new() -> Files {
        let dir = temp_dir("bad-input");
        let idle = std::fs::read_to_string(idle_clip()).unwrap_or_else(|e| panic!("{e}"));
        write(&dir, "idle.bvh", &idle);
        write(&dir, "small.bvh", SMALL_BVH);
        for ext in ["bvh", "gltf", "c3d", "trc", "asf"] {
            let p = dir.join(format!("png.{ext}"));
            std::fs::write(&p, PNG).unwrap_or_else(|e| panic!("{e}"));
        }
        // CMU naming: 09_01.amc finds 09.asf beside it (bench has no --skeleton).
        write(&dir, "09.asf", ASF);
        write(&dir, "09_01.amc", AMC);
        virtual_trc(&dir);
        for d in ["folder.bvh", "folder.c3d", "folder.xml"] {
            std::fs::create_dir_all(dir.join(d)).unwrap_or_else(|e| panic!("{e}"));
        }
        let locked = write(&dir, "locked.bvh", &idle);
        set_mode(&locked, 0o000);
        Files { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// True when a file with mode 000 can still be read (running as root).
    fn locked_is_readable(&self) -> bool {
        std::fs::read(self.path("locked.bvh")).is_ok()
    }

    /// Name → contents of every file in the folder (folders as `None`).
    fn snapshot(&self) -> BTreeMap<String, Option<Vec<u8>>> {
        let mut out = BTreeMap::new();
        for e in std::fs::read_dir(&self.dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let p = e.path();
            let contents = if p.is_dir() {
                None
            } else {
                std::fs::read(&p).ok()
            };
            out.insert(name, contents);
        }
        out
    }
}

impl Drop for Files {
    fn drop(&mut self) {
        set_mode(&self.path("locked.bvh"), 0o644);
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[cfg(unix)]
fn set_mode(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode));
}

#[cfg(not(unix))]
fn set_mode(_: &Path, _: u32) {}

/// One bad input: its class, the command line (file names relative to the fixture folder,
/// written `@name`), the file the message must name and a part of the message.
struct Case {
    class: &'static str,
    args: &'static [&'static str],
    names: &'static str,
    says: &'static str,
}

const fn case(
    class: &'static str,
    args: &'static [&'static str],
    names: &'static str,
    says: &'static str,
) -> Case {
    Case {
        class,
        args,
        names,
        says,
    }
}

/// Short runs, so the cases that get as far as simulating end quickly.
const CASES: &[Case] = &[
    // inspect
    case(
        "missing file",
        &["inspect", "@nothing.bvh"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["inspect", "@locked.bvh"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["inspect", "@png.bvh"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "wrong format (PNG as .gltf)",
        &["inspect", "@png.gltf"],
        "png.gltf:1:1",
        "invalid glTF JSON",
    ),
    case(
        "wrong format (PNG as .asf)",
        &["inspect", "@png.asf"],
        "png.asf:1:1",
        "expected",
    ),
    case(
        "ASF/AMC mismatch",
        &["inspect", "@09_01.amc"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "ASF/AMC mismatch (--skeleton)",
        &["inspect", "@09_01.amc", "--skeleton", "@09.asf"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "directory instead of file",
        &["inspect", "@folder.bvh"],
        "folder.bvh",
        "Is a directory",
    ),
    // convert
    case(
        "missing file",
        &["convert", "@nothing.bvh", "-o", "@out.bvh"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["convert", "@locked.bvh", "-o", "@out.bvh"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["convert", "@png.bvh", "-o", "@out.bvh"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "ASF/AMC mismatch",
        &["convert", "@09_01.amc", "-o", "@out.bvh"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "directory instead of file",
        &["convert", "@folder.bvh", "-o", "@out.bvh"],
        "folder.bvh",
        "Is a directory",
    ),
    case(
        "output in a missing folder",
        &["convert", "@small.bvh", "-o", "@no/such/out.bvh"],
        "no/such/out.bvh",
        "the output folder does not exist",
    ),
    case(
        "output equal to the input",
        &["convert", "@small.bvh", "-o", "@small.bvh"],
        "small.bvh",
        "refusing to overwrite the input",
    ),
    case(
        "output is a directory",
        &["convert", "@small.bvh", "-o", "@folder.bvh"],
        "folder.bvh",
        "Is a directory",
    ),
    case(
        "output of an unknown format",
        &["convert", "@small.bvh", "-o", "@out.png"],
        "out.png",
        "unknown output format",
    ),
    // track
    case(
        "missing file",
        &["track", "@nothing.bvh", "--seconds", "0.01"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["track", "@locked.bvh", "--seconds", "0.01"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["track", "@png.bvh", "--seconds", "0.01"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "ASF/AMC mismatch",
        &["track", "@09_01.amc", "--seconds", "0.01"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "directory instead of file",
        &["track", "@folder.bvh", "--seconds", "0.01"],
        "folder.bvh",
        "Is a directory",
    ),
    case(
        "missing --parts file",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--parts",
            "@nothing.txt",
        ],
        "nothing.txt",
        "cannot read the part labels",
    ),
    case(
        "wrong format --parts (PNG)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--parts",
            "@png.bvh",
        ],
        "png.bvh",
        "cannot read the part labels",
    ),
    case(
        "output in a missing folder (--out)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--out",
            "@no/out.bvh",
        ],
        "no/out.bvh",
        "the output folder does not exist",
    ),
    case(
        "output in a missing folder (--trace)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--trace",
            "@no/t.csv",
        ],
        "no/t.csv",
        "the output folder does not exist",
    ),
    case(
        "output equal to the input (--out)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--out",
            "@idle.bvh",
        ],
        "idle.bvh",
        "refusing to overwrite the input",
    ),
    case(
        "output equal to the input (--trace)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--trace",
            "@idle.bvh",
        ],
        "idle.bvh",
        "refusing to overwrite the input",
    ),
    case(
        "output is a directory (--out)",
        &[
            "track",
            "@idle.bvh",
            "--seconds",
            "0.01",
            "--out",
            "@folder.bvh",
        ],
        "folder.bvh",
        "Is a directory",
    ),
    // solve-markers
    case(
        "missing file",
        &["solve-markers", "@nothing.c3d", "-o", "@out.bvh"],
        "nothing.c3d",
        "No such file",
    ),
    case(
        "wrong format (PNG as .c3d)",
        &["solve-markers", "@png.c3d", "-o", "@out.bvh"],
        "png.c3d: byte",
        "expected",
    ),
    case(
        "wrong format (PNG as .trc)",
        &["solve-markers", "@png.trc", "-o", "@out.bvh"],
        "png.trc",
        "UTF-8",
    ),
    case(
        "wrong format (PNG as --skeleton)",
        &[
            "solve-markers",
            "@take.trc",
            "--skeleton",
            "@png.bvh",
            "-o",
            "@out.bvh",
        ],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "wrong format (PNG as --markerset)",
        &[
            "solve-markers",
            "@take.trc",
            "--markerset",
            "@png.bvh",
            "-o",
            "@out.bvh",
        ],
        "png.bvh",
        "cannot read the marker set",
    ),
    case(
        "directory instead of file",
        &["solve-markers", "@folder.c3d", "-o", "@out.bvh"],
        "folder.c3d",
        "Is a directory",
    ),
    case(
        "output in a missing folder",
        &["solve-markers", "@take.trc", "-o", "@no/out.bvh"],
        "no/out.bvh",
        "the output folder does not exist",
    ),
    case(
        "output equal to the input (--skeleton)",
        &[
            "solve-markers",
            "@take.trc",
            "--skeleton",
            "@small.bvh",
            "-o",
            "@small.bvh",
        ],
        "small.bvh",
        "refusing to overwrite the input",
    ),
    // export-mjcf
    case(
        "missing file",
        &["export-mjcf", "@nothing.bvh", "-o", "@out.xml"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["export-mjcf", "@locked.bvh", "-o", "@out.xml"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["export-mjcf", "@png.bvh", "-o", "@out.xml"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "ASF/AMC mismatch",
        &["export-mjcf", "@09_01.amc", "-o", "@out.xml"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "directory instead of file",
        &["export-mjcf", "@folder.bvh", "-o", "@out.xml"],
        "folder.bvh",
        "Is a directory",
    ),
    case(
        "output in a missing folder",
        &["export-mjcf", "@idle.bvh", "-o", "@no/out.xml"],
        "no/out.xml",
        "the output folder does not exist",
    ),
    case(
        "output equal to the input",
        &["export-mjcf", "@idle.bvh", "-o", "@idle.bvh"],
        "idle.bvh",
        "refusing to overwrite the input",
    ),
    case(
        "output is a directory",
        &["export-mjcf", "@idle.bvh", "-o", "@folder.xml"],
        "folder.xml",
        "Is a directory",
    ),
    // bench --clip
    case(
        "missing file",
        &["bench", "--seconds", "0.01", "--clip", "@nothing.bvh"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["bench", "--seconds", "0.01", "--clip", "@locked.bvh"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["bench", "--seconds", "0.01", "--clip", "@png.bvh"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "ASF/AMC mismatch",
        &["bench", "--seconds", "0.01", "--clip", "@09_01.amc"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "directory instead of file",
        &["bench", "--seconds", "0.01", "--clip", "@folder.bvh"],
        "folder.bvh",
        "Is a directory",
    ),
    // stress CLIPS (a folder is searched for clips, so an empty one is the error)
    case(
        "missing file",
        &["stress", "--episodes", "1", "@nothing.bvh"],
        "nothing.bvh",
        "No such file",
    ),
    case(
        "unreadable file",
        &["stress", "--episodes", "1", "@locked.bvh"],
        "locked.bvh",
        "Permission denied",
    ),
    case(
        "wrong format (PNG as .bvh)",
        &["stress", "--episodes", "1", "@png.bvh"],
        "png.bvh:1:1",
        "expected 'HIERARCHY'",
    ),
    case(
        "ASF/AMC mismatch",
        &["stress", "--episodes", "1", "@09_01.amc"],
        "09_01.amc:5:1",
        "unknown bone 'rfemur'",
    ),
    case(
        "folder without clips",
        &["stress", "--episodes", "1", "@folder.bvh"],
        "folder.bvh",
        "no .bvh or .amc clips",
    ),
];

#[test]
fn every_bad_input_class_gives_one_error_line_naming_the_file_and_exit_2() {
    let files = Files::new();
    let root_reads_locked = files.locked_is_readable();
    if root_reads_locked {
        eprintln!(
            "unreadable-file cases skipped: a mode-000 file is readable here (running as root)"
        );
    }
    let mut failures = Vec::new();
    let mut table = Vec::new();
    for c in CASES {
        if c.class == "unreadable file" && root_reads_locked {
            continue;
        }
        let args: Vec<std::ffi::OsString> = c
            .args
            .iter()
            .map(|a| match a.strip_prefix('@') {
                Some(name) => files.path(name).into_os_string(),
                None => a.into(),
            })
            .collect();
        let argv: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        let before = files.snapshot();
        let o = puppetry(&argv);
        let err = stderr(&o);
        let label = format!("{} | {}", c.args[0], c.class);
        let line = err.trim_end_matches('\n');
        if o.status.code() != Some(2) {
            failures.push(format!(
                "{label}: exit {:?}, stderr {err:?}",
                o.status.code()
            ));
        }
        if line.lines().count() != 1 || !line.starts_with("error: ") {
            failures.push(format!("{label}: not one 'error: ' line: {err:?}"));
        }
        if !line.contains(c.names) || !line.contains(c.says) {
            failures.push(format!(
                "{label}: expected it to name '{}' and say '{}', got {line:?}",
                c.names, c.says
            ));
        }
        if files.snapshot() != before {
            failures.push(format!(
                "{label}: the folder changed (an input modified or an output left)"
            ));
        }
        let shown = line.replace(&format!("{}/", files.dir.display()), "");
        table.push(format!("| {} | {} | `{}` |", c.args[0], c.class, shown));
    }
    eprintln!("| command | bad input | message |\n|---|---|---|");
    for row in &table {
        eprintln!("{row}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

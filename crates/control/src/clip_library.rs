//! A library of clips on one skeleton, each with optional key-time annotations: the folder
//! `assets/clips/` holds `NAME.bvh` and, for example actions, `NAME.keys` beside it
//! ([`crate::clip_keys`]).

use std::path::{Path, PathBuf};

use mocap::{BvhOptions, Clip, LoadError, Skeleton};

use crate::clip_keys::{ClipKeys, Effector};

/// One clip of a library.
#[derive(Clone, Debug)]
pub struct LibraryClip {
    /// The file stem (`jab` for `jab.bvh`).
    pub name: String,
    /// The motion, on the library's skeleton.
    pub clip: Clip,
    /// Key times and effector, for example actions (`NAME.keys`); `None` for clips without.
    pub keys: Option<ClipKeys>,
}

/// Clips sharing one skeleton, in name order.
#[derive(Clone, Debug)]
pub struct ClipLibrary {
    /// The skeleton of every clip (that of the first file).
    pub skeleton: Skeleton,
    /// The clips, sorted by name.
    pub clips: Vec<LibraryClip>,
}

impl ClipLibrary {
    /// Loads every `.bvh` file of `dir` with its `.keys` file when there is one. Every clip must
    /// have the first one's joints (same names, same order); a `.keys` file without its clip,
    /// a parse error or keys beyond their clip's end is an error naming the file.
    pub fn load_dir(dir: &Path) -> Result<ClipLibrary, LoadError> {
        let io = |source| LoadError::Io {
            path: dir.to_path_buf(),
            source,
        };
        let mut bvh: Vec<PathBuf> = Vec::new();
        let mut keys: Vec<PathBuf> = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            match path.extension().and_then(|e| e.to_str()) {
                Some("bvh") => bvh.push(path),
                Some("keys") => keys.push(path),
                _ => {}
            }
        }
        bvh.sort();
        if let Some(orphan) = keys
            .iter()
            .find(|k| !bvh.contains(&k.with_extension("bvh")))
        {
            return Err(LoadError::Format {
                path: orphan.clone(),
                message: "a .keys file without its .bvh clip beside it".into(),
            });
        }
        let mut skeleton: Option<Skeleton> = None;
        let mut clips = Vec::with_capacity(bvh.len());
        for path in bvh {
            let animation = mocap::load_bvh(&path, &BvhOptions::default())?;
            match &skeleton {
                None => skeleton = Some(animation.skeleton),
                Some(s) => {
                    same_joints(s, &animation.skeleton).map_err(|message| LoadError::Format {
                        path: path.clone(),
                        message,
                    })?
                }
            }
            let keys = keys_beside(&path, animation.clip.duration_s())?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            clips.push(LibraryClip {
                name,
                clip: animation.clip,
                keys,
            });
        }
        let skeleton = skeleton.ok_or_else(|| LoadError::Format {
            path: dir.to_path_buf(),
            message: "no .bvh clip in the folder".into(),
        })?;
        Ok(ClipLibrary { skeleton, clips })
    }

    /// One example clip: the BVH at `path` and its `NAME.keys` beside it (required), checked
    /// against the clip's duration; the clip's skeleton comes with it. Errors name the file.
    pub fn load_example(path: &Path) -> Result<(Skeleton, LibraryClip), LoadError> {
        let animation = mocap::load_bvh(path, &BvhOptions::default())?;
        let keys =
            keys_beside(path, animation.clip.duration_s())?.ok_or_else(|| LoadError::Format {
                path: path.with_extension("keys"),
                message: "an example needs its .keys file beside the clip".into(),
            })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok((
            animation.skeleton,
            LibraryClip {
                name,
                clip: animation.clip,
                keys: Some(keys),
            },
        ))
    }

    /// The clip named `name`.
    pub fn get(&self, name: &str) -> Option<&LibraryClip> {
        self.clips.iter().find(|c| c.name == name)
    }

    /// The annotated examples using `effector`, in name order.
    pub fn examples(&self, effector: Effector) -> impl Iterator<Item = &LibraryClip> + '_ {
        self.clips
            .iter()
            .filter(move |c| c.keys.is_some_and(|k| k.effector == effector))
    }
}

/// The keys file beside the clip at `path` (`NAME.keys`), parsed and checked against the
/// clip's `duration_s`; `None` when there is none.
fn keys_beside(path: &Path, duration_s: f64) -> Result<Option<ClipKeys>, LoadError> {
    let keys_path = path.with_extension("keys");
    if !keys_path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&keys_path).map_err(|source| LoadError::Io {
        path: keys_path.clone(),
        source,
    })?;
    let parse = |source| LoadError::Parse {
        path: keys_path.clone(),
        source,
    };
    let k = ClipKeys::parse(&text).map_err(parse)?;
    k.check_duration(duration_s).map_err(parse)?;
    Ok(Some(k))
}

/// Whether `b` has `a`'s joints, in words when not.
pub(crate) fn same_joints(a: &Skeleton, b: &Skeleton) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!(
            "the clip has {} joints but the library's skeleton {}",
            b.len(),
            a.len()
        ));
    }
    for (ja, jb) in a.joints.iter().zip(&b.joints) {
        if ja.name != jb.name || ja.parent != jb.parent {
            return Err(format!(
                "joint '{}' where the library's skeleton has '{}'",
                jb.name, ja.name
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::Side;

    const BVH: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 95 0\n  CHANNELS 6 Xposition Yposition \
        Zposition Zrotation Xrotation Yrotation\n  JOINT Chest\n  {\n    OFFSET 0 40 0\n    \
        CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 30 0\n    \
        }\n  }\n}\nMOTION\nFrames: 3\nFrame Time: 0.5\n0 95 0 0 0 0 0 0 0\n0 95 0 0 0 0 10 0 0\n\
        0 95 0 0 0 0 20 0 0\n";

    /// A fresh folder in the system's temporary directory.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "puppetry-clip-library-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        dir
    }

    #[test]
    fn a_folder_loads_with_keys_and_reports_bad_keys_with_the_file() {
        let dir = scratch("keys");
        std::fs::write(dir.join("idle.bvh"), BVH).expect("write");
        std::fs::write(dir.join("jab.bvh"), BVH).expect("write");
        std::fs::write(
            dir.join("jab.keys"),
            "effector hand.l\nstart 0.1\nhit 0.4\nend 0.9\n",
        )
        .expect("write");
        let lib = ClipLibrary::load_dir(&dir).expect("loads");
        assert_eq!(lib.clips.len(), 2);
        assert!(lib.get("idle").expect("idle").keys.is_none());
        let jab = lib.get("jab").expect("jab");
        assert_eq!(jab.keys.map(|k| k.hit_s), Some(0.4));
        assert_eq!(lib.examples(Effector::Hand(Side::Left)).count(), 1);
        assert_eq!(lib.examples(Effector::Hand(Side::Right)).count(), 0);

        // The clip lasts 1 s (3 frames at 0.5 s): an end at 1.2 s is past it.
        std::fs::write(
            dir.join("jab.keys"),
            "effector hand.l\nstart 0.1\nhit 0.4\nend 1.2\n",
        )
        .expect("write");
        let e = ClipLibrary::load_dir(&dir)
            .expect_err("too long")
            .to_string();
        assert!(
            e.contains("jab.keys:4:5: expected an end time within the clip"),
            "{e}"
        );

        std::fs::write(dir.join("jab.keys"), "effector elbow.l\n").expect("write");
        let e = ClipLibrary::load_dir(&dir).expect_err("bad").to_string();
        assert!(
            e.contains("jab.keys:1:10: expected an effector label"),
            "{e}"
        );
        assert!(e.contains("found 'elbow.l'"), "{e}");

        std::fs::remove_file(dir.join("jab.bvh")).expect("remove");
        let e = ClipLibrary::load_dir(&dir).expect_err("orphan").to_string();
        assert!(e.contains("jab.keys: a .keys file without its .bvh"), "{e}");
    }

    #[test]
    fn clips_on_another_skeleton_and_empty_folders_are_errors() {
        let dir = scratch("mismatch");
        std::fs::write(dir.join("a.bvh"), BVH).expect("write");
        std::fs::write(dir.join("b.bvh"), BVH.replace("Chest", "Spine")).expect("write");
        let e = ClipLibrary::load_dir(&dir)
            .expect_err("mismatch")
            .to_string();
        assert!(e.contains("b.bvh: joint 'Spine'"), "{e}");
        let empty = scratch("empty");
        assert!(ClipLibrary::load_dir(&empty).is_err());
        assert!(ClipLibrary::load_dir(&empty.join("missing")).is_err());
    }
}

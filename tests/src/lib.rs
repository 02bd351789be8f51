//! Workspace-level integration tests. Shared helpers live here; the tests are in `tests/`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::{Path, PathBuf};

/// The mocap corpus: `PUPPETRY_CORPUS` if set, else `../shared/mocap` beside the workspace when it
/// exists. `None` means the corpus is absent; tests that need it say so and return.
pub fn corpus_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("PUPPETRY_CORPUS") {
        let dir = PathBuf::from(dir);
        let dir = if dir.is_relative() {
            workspace_root().join(dir)
        } else {
            dir
        };
        return dir.is_dir().then_some(dir);
    }
    let dir = workspace_root().join("../shared/mocap");
    dir.is_dir().then_some(dir)
}

/// The corpus, or a message on stderr saying the test is skipped because it is missing.
pub fn corpus_or_skip(test: &str) -> Option<PathBuf> {
    let dir = corpus_dir();
    if dir.is_none() {
        eprintln!("{test}: mocap corpus not found (set PUPPETRY_CORPUS); skipping");
    }
    dir
}

/// The corpus clip at `relative` (a path inside the corpus, with an ASF beside an AMC), or
/// `None` with the skip message of [`corpus_or_skip`] when the corpus is missing. A clip that
/// does not load fails the test, naming its error.
pub fn corpus_clip(test: &str, relative: &str) -> Option<mocap::Animation> {
    let path = corpus_or_skip(test)?.join(relative);
    match mocap::load_any(&path, None) {
        Ok(loaded) => Some(loaded.animation),
        Err(e) => panic!("{test}: {e}"),
    }
}

/// The workspace root (the parent of this crate's folder).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The project's own assets folder.
pub fn assets_dir() -> PathBuf {
    workspace_root().join("assets")
}

/// Every file under `dir` (recursively) whose extension is one of `extensions`, sorted.
pub fn corpus_files(dir: &Path, extensions: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| extensions.contains(&x))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

//! The "Open…" dialog: a small file browser drawn with egui (no native dialog, so it works
//! the same on every desktop and under kittest). It lists a folder's subfolders and the clips
//! the viewer reads (BVH, ASF/AMC, glTF/GLB); a folder opens on click, a clip is chosen on
//! click. An ASF clicked first is kept as the skeleton of the AMC chosen next.

use std::path::{Path, PathBuf};

use eframe::egui;

/// Extensions of the files listed, lower case.
pub const CLIP_EXTENSIONS: [&str; 5] = ["bvh", "amc", "asf", "gltf", "glb"];

/// One listed entry.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Entry {
    name: String,
    path: PathBuf,
    folder: bool,
}

/// The dialog's state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileDialog {
    /// Whether the window is open.
    pub open: bool,
    /// The folder listed.
    pub dir: PathBuf,
    /// An ASF chosen as the skeleton of the next AMC.
    pub skeleton: Option<PathBuf>,
    entries: Vec<Entry>,
    /// Why the folder could not be listed.
    error: Option<String>,
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

impl FileDialog {
    /// A closed dialog that lists `dir` when opened.
    pub fn new(dir: PathBuf) -> FileDialog {
        FileDialog {
            open: false,
            dir,
            skeleton: None,
            entries: Vec::new(),
            error: None,
        }
    }

    /// Opens the window on its folder, listed afresh.
    pub fn show_window(&mut self) {
        self.open = true;
        self.list(self.dir.clone());
    }

    /// Lists `dir`: folders first, then clips, each by name; hidden entries left out.
    fn list(&mut self, dir: PathBuf) {
        self.entries.clear();
        self.error = None;
        match std::fs::read_dir(&dir) {
            Ok(read) => {
                for e in read.flatten() {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let path = e.path();
                    if name.starts_with('.') {
                        continue;
                    }
                    let folder = path.is_dir();
                    let clip =
                        extension(&path).is_some_and(|x| CLIP_EXTENSIONS.contains(&x.as_str()));
                    if folder || clip {
                        self.entries.push(Entry { name, path, folder });
                    }
                }
                self.entries
                    .sort_by(|a, b| b.folder.cmp(&a.folder).then(a.name.cmp(&b.name)));
            }
            Err(e) => self.error = Some(format!("{}: {e}", dir.display())),
        }
        self.dir = dir;
    }

    /// Draws the window while open; returns the files chosen this frame (a clip, with the
    /// ASF chosen before it for an AMC).
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<Vec<PathBuf>> {
        if !self.open {
            return None;
        }
        let mut chosen = None;
        let mut go = None;
        let mut open = self.open;
        egui::Window::new("Open a clip")
            .open(&mut open)
            .default_size([420.0, 360.0])
            .show(ctx, |ui| {
                ui.label(self.dir.display().to_string());
                if let Some(asf) = &self.skeleton {
                    ui.label(format!(
                        "skeleton for the next AMC: {}",
                        asf.file_name().unwrap_or_default().to_string_lossy()
                    ));
                }
                if let Some(e) = &self.error {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), e);
                }
                egui::ScrollArea::vertical().show(ui, |ui| {
                    if let Some(parent) = self.dir.parent()
                        && ui.button(".. (up)").clicked()
                    {
                        go = Some(parent.to_path_buf());
                    }
                    for e in &self.entries {
                        let label = if e.folder {
                            format!("{}/", e.name)
                        } else {
                            e.name.clone()
                        };
                        if ui.button(label).clicked() {
                            if e.folder {
                                go = Some(e.path.clone());
                            } else {
                                chosen = Some(e.path.clone());
                            }
                        }
                    }
                });
            });
        self.open = open;
        if let Some(dir) = go {
            self.list(dir);
        }
        let path = chosen?;
        if extension(&path).as_deref() == Some("asf") {
            self.skeleton = Some(path);
            return None;
        }
        self.open = false;
        let mut files = vec![path];
        if extension(&files[0]).as_deref() == Some("amc") {
            files.extend(self.skeleton.take());
        }
        Some(files)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_lists_subfolders_first_then_clips_only() {
        let dir = std::env::temp_dir().join(format!("puppetry-dialog-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).expect("folder");
        for f in ["b.bvh", "a.AMC", "notes.txt", ".hidden.bvh", "c.gltf"] {
            std::fs::write(dir.join(f), "x").expect("file");
        }
        let mut d = FileDialog::new(dir.clone());
        d.show_window();
        let names: Vec<&str> = d.entries.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["sub", "a.AMC", "b.bvh", "c.gltf"]);
        assert!(d.error.is_none());
        d.list(dir.join("missing"));
        assert!(d.error.as_deref().is_some_and(|e| e.contains("missing")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

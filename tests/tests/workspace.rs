//! Workspace-level checks that need no corpus.

#[test]
fn assets_folder_exists_and_is_documented() {
    let readme = puppetry_tests::assets_dir().join("README.md");
    let text = std::fs::read_to_string(&readme).expect("assets/README.md is readable");
    assert!(
        text.contains("licensed"),
        "assets/README.md states the licence of the clips"
    );
}

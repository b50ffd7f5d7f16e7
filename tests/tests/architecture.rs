//! Enforces what ARCHITECTURE.md promises and a test can check.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') && name != "runs" {
                rust_files(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

fn crate_dirs() -> Vec<PathBuf> {
    ["core", "sim", "evals", "planes", "models", "seeding", "tests"]
        .iter()
        .map(|c| workspace().join(c))
        .filter(|p| p.join("Cargo.toml").exists())
        .collect()
}

#[test]
fn core_depends_on_no_heavy_crate() {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "xmmm-core",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(workspace())
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    for heavy in [
        "candle-core",
        "candle-nn",
        "rapier2d",
        "hnsw_rs",
        "usearch",
        "reqwest",
        "tokenizers",
        "rayon",
    ] {
        assert!(
            !tree.lines().any(|l| l.starts_with(&format!("{heavy} "))),
            "xmmm-core must not depend on {heavy}:\n{tree}"
        );
    }
    assert!(
        tree.lines().any(|l| l.starts_with("serde ")),
        "sanity: the tree lists core's real dependencies"
    );
}

#[test]
fn every_rust_file_starts_with_a_module_doc() {
    let mut files = Vec::new();
    for dir in crate_dirs() {
        rust_files(&dir, &mut files);
    }
    assert!(files.len() > 20, "found the sources");
    let missing: Vec<_> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            !text.trim_start().starts_with("//!")
        })
        .collect();
    assert!(missing.is_empty(), "files without a //! module doc: {missing:?}");
}

fn library_sources(krate: &str) -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    rust_files(&workspace().join(krate).join("src"), &mut files);
    files
        .into_iter()
        .map(|f| (f.clone(), std::fs::read_to_string(&f).unwrap()))
        .collect()
}

/// The text of a file before its `#[cfg(test)]` module.
fn non_test(text: &str) -> &str {
    text.split("#[cfg(test)]").next().unwrap_or(text)
}

#[test]
fn only_evals_prints() {
    for krate in ["core", "sim", "planes", "models", "seeding"] {
        for (path, text) in library_sources(krate) {
            for bad in ["println!", "eprintln!", "print!(", "dbg!("] {
                assert!(
                    !non_test(&text).contains(bad),
                    "{} prints ({bad}); only evals prints",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn sim_knows_nothing_of_associations_or_drives() {
    for (path, text) in library_sources("sim") {
        for bad in [
            "xmmm_core::association",
            "xmmm_core::agent",
            "xmmm_core::drive",
            "xmmm_core::Agent",
            "AssociationDb",
        ] {
            assert!(
                !text.contains(bad),
                "{} uses {bad}; sim may use only xmmm_core::world",
                path.display()
            );
        }
    }
}

#[test]
fn core_does_no_io() {
    for (path, text) in library_sources("core") {
        for bad in ["std::fs", "std::net", "std::process", "File::"] {
            assert!(!non_test(&text).contains(bad), "{} does IO ({bad})", path.display());
        }
    }
}

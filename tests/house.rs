//! The house rules that are kept by checking, not by habit (issue 17): the crate's top-level
//! modules import only from layers below their own, and every `unsafe` block says why it is
//! sound in a `// SAFETY:` comment just above it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The crate's top-level modules by layer, lowest first: a module may import from its own
/// layer's siblings only where listed in `SIDEWAYS`, and from any layer below.
const LAYERS: &[&[&str]] = &[
    // Ground: the validation rules, the state format's plumbing, the telemetry writer.
    &["rule", "state", "telemetry"],
    // The robot and the networks.
    &["model", "nets"],
    &["sensors"],
    // Between sensors and torques.
    &["estimation", "laws"],
    &["control"],
    // The scenario format, above everything it configures.
    &["config"],
    // What a run records (samples, figures of merit, telemetry files), whichever face ran it.
    &["record"],
    // The faces, which do not import each other: the simulator, the FMU, the CAN gateway.
    &["sim", "fmi", "can"],
    // The campaign, which runs the simulator.
    &["campaign"],
    // The binary's commands (src/main.rs and src/cli/): above everything.
    &["cli"],
];

/// Imports across one layer, each with the reason it is allowed.
const SIDEWAYS: &[(&str, &str, &str)] = &[];

/// Arrows that break the layering and are known: each names the issue that removes it. The
/// test fails when one is gone (so the list shrinks) or a new one appears.
const KNOWN_BREAKS: &[(&str, &str, &str)] = &[];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules `crate::X` named outside comments in `text`.
fn imports(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                .collect();
            if !name.is_empty() {
                found.insert(name);
            }
        }
    }
    found
}

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

#[test]
fn no_module_imports_from_a_layer_above_its_own() {
    let mut modules = BTreeSet::new();
    for entry in std::fs::read_dir(src()).unwrap().flatten() {
        let name = entry
            .file_name()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_owned();
        if name != "lib" && name != "main" {
            modules.insert(name);
        }
    }
    for m in &modules {
        assert!(layer_of(m).is_some(), "module `{m}` has no layer in LAYERS");
    }
    let mut breaks = BTreeSet::new();
    for m in &modules {
        let mut files = Vec::new();
        let dir = src().join(m);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
        let file = src().join(format!("{m}.rs"));
        if file.is_file() {
            files.push(file);
        }
        let here = layer_of(m).unwrap();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for used in imports(&text) {
                if &used == m || !modules.contains(&used) {
                    continue;
                }
                let there = layer_of(&used).unwrap();
                let sideways = SIDEWAYS.iter().any(|(a, b, _)| a == m && *b == used);
                if there > here || (there == here && !sideways) {
                    breaks.insert((m.clone(), used, f.display().to_string()));
                }
            }
        }
    }
    let found: BTreeSet<(String, String)> = breaks
        .iter()
        .map(|(a, b, _)| (a.clone(), b.clone()))
        .collect();
    let known: BTreeSet<(String, String)> = KNOWN_BREAKS
        .iter()
        .map(|(a, b, _)| ((*a).to_owned(), (*b).to_owned()))
        .collect();
    let new: Vec<_> = breaks
        .iter()
        .filter(|(a, b, _)| !known.contains(&(a.clone(), b.clone())))
        .collect();
    assert!(
        new.is_empty(),
        "imports from a layer above (module, imported, file): {new:#?}"
    );
    let gone: Vec<_> = known.difference(&found).collect();
    assert!(
        gone.is_empty(),
        "known breaks now fixed, remove them from KNOWN_BREAKS: {gone:?}"
    );
}

#[test]
fn every_unsafe_block_says_why_it_is_sound() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches", "fmu", "python/src"] {
        let d = root.join(dir);
        if d.is_dir() {
            rust_files(&d, &mut files);
        }
    }
    let mut missing = Vec::new();
    let mut blocks = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            // A block, not an `unsafe fn`, `unsafe impl` or `unsafe extern` declaration.
            let Some(at) = code.find("unsafe {") else {
                continue;
            };
            if code[..at].trim_end().ends_with("fn") || code[..at].ends_with('"') {
                continue;
            }
            blocks += 1;
            // The comment may sit on the lines just above, or end the statement's first line.
            let above = lines[i.saturating_sub(6)..i]
                .iter()
                .any(|l| l.trim_start().starts_with("// SAFETY:"));
            if !(above || line.contains("// SAFETY:")) {
                missing.push(format!("{}:{}", f.display(), i + 1));
            }
        }
    }
    assert!(
        blocks > 50,
        "found only {blocks} unsafe blocks: the scan is broken"
    );
    assert!(
        missing.is_empty(),
        "unsafe blocks without a `// SAFETY:` comment: {missing:#?}"
    );
}

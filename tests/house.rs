//! The house rules that are kept by checking, not by habit (issue 17): the crate's top-level
//! modules import only from layers below their own, no two files of src/ import each other
//! (directly or round a longer circle), every `unsafe` block says why it is sound in a
//! `// SAFETY:` comment just above it, and the public modules are the declared ones.

use std::collections::{BTreeMap, BTreeSet};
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

/// Files that import each other (directly or round a longer loop), each with what keeps them
/// so. The test fails when a circle not listed appears, or a listed one is gone or changed.
const KNOWN_CIRCLES: &[(&[&str], &str)] = &[];

/// One `use` path of a file: the path, what it is known as in the file (its alias or last
/// segment), and whether the file re-exports it (`pub use`, `pub(crate) use`).
struct Use {
    path: Vec<String>,
    name: String,
    public: bool,
}

/// A source file: its module path (`can/protocol/plan.rs` is `can::protocol::plan`, a `mod.rs`
/// its folder's module, `lib.rs` the crate), its `use` paths, and the other `crate::`,
/// `super::` and `self::` paths its code names.
struct SourceFile {
    module: Vec<String>,
    uses: Vec<Use>,
    paths: Vec<Vec<String>>,
}

/// `text` without its `//` comments and its unit tests (`mod tests { … }`, which see their own
/// file through `super::`).
fn code_of(text: &str) -> String {
    let mut code = String::new();
    let mut test_depth: Option<i64> = None;
    for line in text.lines() {
        let line = line.split("//").next().unwrap_or("");
        if test_depth.is_none() && line.trim_start().starts_with("mod tests") {
            test_depth = Some(0);
        }
        if let Some(depth) = &mut test_depth {
            *depth += line.matches('{').count() as i64 - line.matches('}').count() as i64;
            if *depth <= 0 && line.contains('}') {
                test_depth = None;
            }
            continue;
        }
        code.push_str(line);
        code.push('\n');
    }
    code
}

/// Splits `code` into its `use` declarations (each with whether it is a re-export, and the
/// tree after `use`) and the rest.
fn split_uses(code: &str) -> (Vec<(bool, String)>, String) {
    let (mut uses, mut rest) = (Vec::new(), String::new());
    let mut open: Option<(bool, String)> = None;
    for line in code.lines() {
        let trimmed = line.trim_start();
        if open.is_none() {
            let public = trimmed.starts_with("pub ") || trimmed.starts_with("pub(");
            let after_pub = if trimmed.starts_with("pub(") {
                trimmed.split_once(')').map_or("", |(_, r)| r.trim_start())
            } else {
                trimmed.strip_prefix("pub ").unwrap_or(trimmed)
            };
            match after_pub.strip_prefix("use ") {
                Some(tree) => open = Some((public, String::new() + tree)),
                None => {
                    rest.push_str(line);
                    rest.push('\n');
                    continue;
                }
            }
        } else if let Some((_, tree)) = &mut open {
            tree.push_str(trimmed);
        }
        if let Some((public, tree)) = open.take_if(|(_, t)| t.contains(';')) {
            uses.push((public, tree.split(';').next().unwrap_or("").to_owned()));
        }
    }
    (uses, rest)
}

/// The top-level comma-separated parts of `list` (the inside of a `{…}`).
fn top_level_parts(list: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, c) in list.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&list[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&list[start..]);
    parts.into_iter().filter(|p| !p.trim().is_empty()).collect()
}

/// The paths of the use tree `tree` under `prefix`, each with the name it is known by.
fn expand(prefix: &[String], tree: &str, out: &mut Vec<(Vec<String>, String)>) {
    let tree = tree.trim();
    if let Some(inner) = tree.strip_prefix('{') {
        for part in top_level_parts(inner.strip_suffix('}').unwrap_or(inner)) {
            expand(prefix, part, out);
        }
        return;
    }
    if let Some((head, tail)) = tree.split_once("::")
        && !head.contains('{')
    {
        let mut longer = prefix.to_vec();
        longer.push(head.trim().to_owned());
        return expand(&longer, tail, out);
    }
    let (segment, alias) = tree.split_once(" as ").unwrap_or((tree, tree));
    let mut path = prefix.to_vec();
    if segment.trim() != "self" {
        path.push(segment.trim().to_owned());
    }
    let name = if segment.trim() == "self" {
        prefix.last().cloned().unwrap_or_default()
    } else {
        alias.trim().to_owned()
    };
    out.push((path, name));
}

/// The `crate::…`, `super::…` and `self::…` paths named in `code` (outside `use`).
fn inline_paths(code: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    for start in ["crate::", "super::", "self::"] {
        for (at, _) in code.match_indices(start) {
            let before = code[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let path: String = code[at..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            found.push(
                path.split("::")
                    .filter(|s| !s.is_empty())
                    .map(str::to_owned)
                    .collect(),
            );
        }
    }
    found
}

/// Every file of src/ but the binary's (main.rs and cli/, above everything), by path under
/// src/ (`can/protocol/plan.rs`).
fn source_files() -> BTreeMap<String, SourceFile> {
    let mut paths = Vec::new();
    rust_files(&src(), &mut paths);
    let mut files = BTreeMap::new();
    for path in paths {
        let rel = path
            .strip_prefix(src())
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "main.rs" || rel.starts_with("cli/") {
            continue;
        }
        let mut module: Vec<String> = rel
            .trim_end_matches(".rs")
            .split('/')
            .map(str::to_owned)
            .collect();
        if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
            module.pop();
        }
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        let (declarations, rest) = split_uses(&code);
        let mut uses = Vec::new();
        for (public, tree) in declarations {
            let mut expanded = Vec::new();
            expand(&[], &tree, &mut expanded);
            uses.extend(
                expanded
                    .into_iter()
                    .map(|(path, name)| Use { path, name, public }),
            );
        }
        let paths = inline_paths(&rest);
        files.insert(
            rel,
            SourceFile {
                module,
                uses,
                paths,
            },
        );
    }
    files
}

/// The file of module `module`, if it is one.
fn file_of(files: &BTreeMap<String, SourceFile>, module: &[String]) -> Option<String> {
    if module.is_empty() {
        return Some("lib.rs".into());
    }
    let base = module.join("/");
    [format!("{base}.rs"), format!("{base}/mod.rs")]
        .into_iter()
        .find(|f| files.contains_key(f))
}

/// The module `name` in `module`.
fn child(module: &[String], name: &str) -> Vec<String> {
    let mut path = module.to_vec();
    path.push(name.to_owned());
    path
}

/// The file that defines what `path`, written in `from`, names: the deepest module the path
/// walks into, and from there through that module's `use` of the item (a re-export) to where
/// it is defined. None for another crate's path.
fn resolve(files: &BTreeMap<String, SourceFile>, from: &str, path: &[String]) -> Option<String> {
    let mut module = files[from].module.clone();
    let mut rest = path;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            module.clear();
            rest = &rest[1..];
        }
        Some("super" | "self") => {
            while let Some(head) = rest.first().filter(|h| *h == "super" || *h == "self") {
                if head == "super" {
                    module.pop();
                }
                rest = &rest[1..];
            }
        }
        // A path from a child module (`use codec::Values` in a mod.rs), else another crate's.
        Some(head) if file_of(files, &child(&module, head)).is_some() => {}
        _ => return None,
    }
    while let Some(head) = rest.first() {
        let deeper = child(&module, head);
        if file_of(files, &deeper).is_none() {
            break;
        }
        module = deeper;
        rest = &rest[1..];
    }
    let file = file_of(files, &module)?;
    // The item is imported there (re-exported, or seen by a child through `super::`): follow.
    let through = rest.first().and_then(|name| {
        files[&file]
            .uses
            .iter()
            .find(|u| &u.name == name && u.path != path)
            .and_then(|u| resolve(files, &file, &u.path))
    });
    Some(through.unwrap_or(file))
}

/// Which files each file imports from, each with a path that does it: its `use` paths but its
/// re-exports (a `pub use` makes the item visible, it does not use it), and the paths its code
/// names. An import through a re-export is one of the file that defines the item.
fn import_graph() -> BTreeMap<String, BTreeMap<String, String>> {
    let files = source_files();
    let mut graph = BTreeMap::new();
    for (name, file) in &files {
        let used = file.uses.iter().filter(|u| !u.public).map(|u| &u.path);
        let mut edges = BTreeMap::new();
        for path in used.chain(&file.paths) {
            if let Some(target) = resolve(&files, name, path).filter(|t| t != name) {
                edges.entry(target).or_insert_with(|| path.join("::"));
            }
        }
        graph.insert(name.clone(), edges);
    }
    graph
}

/// The files `start` reaches by its imports, directly or through others.
fn reachable(graph: &BTreeMap<String, BTreeMap<String, String>>, start: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![start.to_owned()];
    while let Some(file) = todo.pop() {
        for next in graph[&file].keys() {
            if seen.insert(next.clone()) {
                todo.push(next.clone());
            }
        }
    }
    seen
}

/// The circles of `graph`: the groups of files each of which reaches every other.
fn circles(graph: &BTreeMap<String, BTreeMap<String, String>>) -> BTreeSet<BTreeSet<String>> {
    let reach: BTreeMap<&String, BTreeSet<String>> =
        graph.keys().map(|f| (f, reachable(graph, f))).collect();
    graph
        .keys()
        .filter(|f| reach[f].contains(*f))
        .map(|f| {
            reach[f]
                .iter()
                .filter(|g| reach[g].contains(f))
                .cloned()
                .collect()
        })
        .collect()
}

#[test]
fn no_two_files_import_each_other() {
    let graph = import_graph();
    let edges: usize = graph.values().map(|e| e.len()).sum();
    assert!(
        edges > 300,
        "found only {edges} imports: the scan is broken"
    );
    // The scan follows a direct import, and one through a re-export to the defining file.
    let codec = &graph["can/protocol/codec.rs"];
    assert!(
        codec.contains_key("can/protocol/plan.rs") && codec.contains_key("can/frame.rs"),
        "the scan does not see the codec's imports of the plan and the frame: {codec:?}"
    );
    assert!(
        !codec.contains_key("can/mod.rs"),
        "the scan stops at a re-export: {codec:?}"
    );
    let found = circles(&graph);
    let known: BTreeSet<BTreeSet<String>> = KNOWN_CIRCLES
        .iter()
        .map(|(files, _)| files.iter().map(|f| (*f).to_owned()).collect())
        .collect();
    let describe = |circle: &BTreeSet<String>| -> Vec<String> {
        circle
            .iter()
            .flat_map(|f| {
                graph[f]
                    .iter()
                    .filter(|(to, _)| circle.contains(*to))
                    .map(move |(to, path)| format!("{f} -> {to} (`{path}`)"))
            })
            .collect()
    };
    let new: Vec<Vec<String>> = found.difference(&known).map(describe).collect();
    assert!(
        new.is_empty(),
        "files that import each other (move what both need where it belongs): {new:#?}"
    );
    let gone: Vec<_> = known.difference(&found).collect();
    assert!(
        gone.is_empty(),
        "known circles now broken or changed, update KNOWN_CIRCLES: {gone:?}"
    );
}

/// The CAN face's rooms by layer, lowest first: a file of one room imports only from its own
/// room and from rooms of a layer below (issue 16: profiles below the gateway, emulated drives
/// apart from the masters, one registration of both).
const CAN_LAYERS: &[&[&str]] = &[
    &["frame"],
    // The frames one event sends, the real-time setup, SocketCAN.
    &["tx", "rt", "socket"],
    &["protocol"],
    // Input supervision; candump lines.
    &["supervision", "log"],
    // The drive profiles' masters (the gateway's side).
    &["profile"],
    // Their emulated drives (the robot node's side).
    &["robot/drives"],
    // The one registration of every profile's two sides.
    &["drives"],
    // Frames ↔ the core's measurement; what sensor models ask of the bus.
    &["mapping", "sensing"],
    &["gateway", "robot"],
    &["replay"],
];

/// The room of a file under src/can/ (`can/robot/drives/odrive.rs` → `robot/drives`); None for
/// the face's own mod.rs (its re-exports) and for files elsewhere.
fn can_room(file: &str) -> Option<String> {
    let rel = file.strip_prefix("can/")?;
    if rel == "mod.rs" {
        return None;
    }
    if rel.starts_with("robot/drives/") {
        return Some("robot/drives".into());
    }
    Some(rel.split('/').next()?.trim_end_matches(".rs").to_owned())
}

fn can_layer_of(room: &str) -> Option<usize> {
    CAN_LAYERS.iter().position(|l| l.contains(&room))
}

#[test]
fn can_rooms_import_only_from_rooms_below() {
    let graph = import_graph();
    let mut rooms = BTreeSet::new();
    let mut breaks = Vec::new();
    for (file, edges) in &graph {
        let Some(here) = can_room(file) else {
            continue;
        };
        rooms.insert(here.clone());
        let layer = can_layer_of(&here).unwrap_or_else(|| panic!("room `{here}` has no layer"));
        for (target, path) in edges {
            let Some(there) = can_room(target).filter(|t| *t != here) else {
                continue;
            };
            if can_layer_of(&there).is_none_or(|l| l >= layer) {
                breaks.push(format!("{file} ({here}) → {target} ({there}) by `{path}`"));
            }
        }
    }
    assert!(
        rooms.len() >= 12 && rooms.contains("robot/drives") && rooms.contains("profile"),
        "the scan found too few rooms: {rooms:?}"
    );
    assert!(
        breaks.is_empty(),
        "imports from a CAN room of the same or a higher layer: {breaks:#?}"
    );
}

// ----------------------------------------------------------------------------- public API

/// Every `pub mod` of the library, by path: the modules a user of the library, of the FMU
/// binary (fmu/), of the Python extension (python/) or of the CAN face names. Everything else
/// is `pub(crate)` or private (`mod x;` with a `pub use` of what is public); `unreachable_pub`
/// in Cargo.toml turns a `pub` item no user can reach into a warning, which the clippy stage of
/// scripts/test makes an error. The rule for tests/, benches/ and python/: they use this API
/// only, no back door into internals; what they need is public, documented API
/// (docs/layout.md, "The public API").
/// A new public module is a decision: add it here.
const PUBLIC_MODULES: &[&str] = &[
    // The core: what a researcher scripts.
    "campaign",
    "config",
    "control",
    "estimation",
    "laws",
    "model",
    "nets",
    "sensors",
    "sim",
    "sim::claims",
    "sim::json",
    "state",
    // The CAN face: the gateway, the robot node, the profiles and their emulated drives, the
    // bus (SocketCAN, candump logs and their replay, the protocol and its supervision).
    "can",
    "can::drives",
    "can::gateway",
    "can::log",
    "can::profile",
    "can::profile::cia402",
    "can::profile::odrive",
    "can::profile::wmr",
    "can::protocol",
    "can::replay",
    "can::robot",
    "can::robot::drives",
    "can::robot::drives::cia402",
    "can::robot::drives::odrive",
    "can::robot::drives::wmr",
    "can::socket",
    "can::supervision",
    // The FMU face: the models' instances and variable tables (the Python extension steps
    // them), the C types and functions (the FMU binary exports them), the packaging.
    "fmi",
    "fmi::error",
    "fmi::fmi2",
    "fmi::fmi2::exports",
    "fmi::fmi2::types",
    "fmi::fmi3",
    "fmi::fmi3::exports",
    "fmi::fmi3::types",
    "fmi::identity",
    "fmi::instance",
    "fmi::package",
    "fmi::scenario",
    "fmi::variables",
    "fmi::variables::controller",
    "fmi::variables::controller::input",
    "fmi::variables::controller::output",
    "fmi::variables::raw",
    "fmi::variables::robot",
    "fmi::variables::robot::input",
    "fmi::variables::robot::output",
    "fmi::variables::robot::state",
];

#[test]
fn the_public_modules_are_the_declared_ones() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut found = BTreeSet::new();
    for f in &files {
        let rel = f.strip_prefix(src()).unwrap().with_extension("");
        let mut module: Vec<String> = rel
            .iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        // The binary's modules (src/main.rs, src/cli/) are not the library's.
        if module[0] == "main" || module[0] == "cli" {
            continue;
        }
        if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
            module.pop();
        }
        let text = std::fs::read_to_string(f).unwrap();
        for line in text.lines() {
            let Some(rest) = line.trim_start().strip_prefix("pub mod ") else {
                continue;
            };
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let mut path = module.clone();
            path.push(name);
            found.insert(path.join("::"));
        }
    }
    let declared: BTreeSet<String> = PUBLIC_MODULES.iter().map(|m| m.to_string()).collect();
    let new: Vec<_> = found.difference(&declared).collect();
    let gone: Vec<_> = declared.difference(&found).collect();
    assert!(
        new.is_empty() && gone.is_empty(),
        "public modules not in PUBLIC_MODULES (make them `pub(crate)` or private, or declare \
         them): {new:?}; declared but not public (remove them): {gone:?}"
    );
}

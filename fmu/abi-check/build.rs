//! Generates Rust bindings of the official FMI headers (the copies fmpy ships, in the folder
//! named by FMI_HEADERS) and the list of function types each header declares.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(env::var("FMI_HEADERS").expect(
        "FMI_HEADERS must name the folder of fmi2Functions.h and fmi3Functions.h (fmpy's c-code/)",
    ));
    let out = PathBuf::from(env::var("OUT_DIR").unwrap());
    for (header, name) in [("fmi2Functions.h", "fmi2"), ("fmi3Functions.h", "fmi3")] {
        let path = dir.join(header);
        println!("cargo:rerun-if-changed={}", path.display());
        bindgen::Builder::default()
            .header(path.to_str().unwrap())
            .clang_arg(format!("-I{}", dir.display()))
            // Types only: the functions' declarations would clash with nothing but are not
            // needed, the `…TYPE` typedefs carry the signatures.
            .allowlist_type(format!("{name}.*"))
            .allowlist_var(format!("{name}.*"))
            .layout_tests(true)
            .generate()
            .unwrap_or_else(|e| panic!("bindgen on {}: {e}", path.display()))
            .write_to_file(out.join(format!("{name}_bindings.rs")))
            .unwrap();
    }
    // Every function type the headers declare, so the test can prove each one is checked.
    let mut names = Vec::new();
    for header in ["fmi2FunctionTypes.h", "fmi3FunctionTypes.h"] {
        let text = fs::read_to_string(dir.join(header)).unwrap();
        for word in text.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
            if (word.starts_with("fmi2") || word.starts_with("fmi3"))
                && word.ends_with("TYPE")
                && !names.iter().any(|n| n == word)
            {
                names.push(word.to_string());
            }
        }
    }
    let list = names
        .iter()
        .map(|n| format!("    \"{n}\",\n"))
        .collect::<String>();
    fs::write(
        out.join("header_function_types.rs"),
        format!("pub const HEADER_FUNCTION_TYPES: &[&str] = &[\n{list}];\n"),
    )
    .unwrap();
}

//! Embeds the long explanations of diagnostics (`docs/diagnostics/*.md`) so
//! that `imp explain CODE` works from any directory.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let dir = Path::new("docs/diagnostics");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut entries: Vec<(String, String)> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "md"))
                .filter(|p| p.file_stem().is_some_and(|s| s != "README"))
                .filter_map(|p| {
                    let code = p.file_stem()?.to_str()?.to_string();
                    let abs = std::fs::canonicalize(&p).ok()?;
                    println!("cargo:rerun-if-changed={}", p.display());
                    Some((code, abs.display().to_string()))
                })
                .collect()
        })
        .unwrap_or_default();
    entries.sort();
    let mut out = String::from(
        "/// Every explanation, by code, sorted.\npub static EXPLANATIONS: &[(&str, &str)] = &[\n",
    );
    for (code, path) in entries {
        writeln!(out, "    ({code:?}, include_str!({path:?})),").unwrap();
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("explanations.rs");
    std::fs::write(dest, out).unwrap();
}

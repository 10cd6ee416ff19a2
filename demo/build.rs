//! Lists the car files in `cars/` for the web build, which has no file system to read them from.

use std::io::Write;
use std::path::Path;

fn main() -> std::io::Result<()> {
    let dir = Path::new(&std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default()).join("../cars");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| format!("cars/{n}"))
        .collect();
    names.sort();
    let out = Path::new(&std::env::var("OUT_DIR").unwrap_or_default()).join("cars.rs");
    let mut f = std::fs::File::create(out)?;
    writeln!(f, "/// The car files in `cars/` when the demo was built.")?;
    writeln!(f, "pub const CAR_FILES: &[&str] = &{names:?};")?;
    Ok(())
}

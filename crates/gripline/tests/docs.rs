//! The docs name what exists: every code path (`step::tyres::tyre_setup`, `World::step`,
//! `ValidCarSpec::drive_share`), test (`powertrain::every_layout_drives_its_own_wheels`,
//! `gripline-bevy/tests/app.rs::a_parked_car_*`) and file (`docs/tuning.md`) that the README,
//! ARCHITECTURE.md and docs/*.md name in backticks is in the repository. A rename that leaves a
//! doc behind fails here.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                rust_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The crates: (name as in `use`, folder).
fn crates() -> Vec<(String, PathBuf)> {
    let mut v = vec![("gripline_demo".to_string(), root().join("demo"))];
    for e in fs::read_dir(root().join("crates")).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().replace('-', "_");
        v.push((name, e.path()));
    }
    v
}

/// The source file of module path `segs` in crate folder `dir` (src/a/b.rs or src/a/b/mod.rs),
/// with how many segments it took; the crate root (lib.rs or main.rs) takes none.
fn module_file(dir: &Path, segs: &[&str]) -> (PathBuf, usize) {
    let src = dir.join("src");
    let mut file = if src.join("lib.rs").exists() {
        src.join("lib.rs")
    } else {
        src.join("main.rs")
    };
    let mut base = src.clone();
    let mut used = 0;
    for s in segs {
        let (a, b) = (base.join(format!("{s}.rs")), base.join(s).join("mod.rs"));
        if a.exists() {
            file = a;
        } else if b.exists() {
            file = b;
        } else {
            break;
        }
        base = base.join(s);
        used += 1;
    }
    (file, used)
}

/// Whether `text` defines `name` (a `*` at its end matches any rest of a name): a function,
/// type, constant, module, field or enum variant.
fn defines(text: &str, name: &str) -> bool {
    let (stem, wild) = match name.strip_suffix('*') {
        Some(s) => (s, true),
        None => (name, false),
    };
    if stem.is_empty() {
        return true;
    }
    let kinds = [
        "fn ", "struct ", "enum ", "trait ", "type ", "const ", "mod ", "static ",
    ];
    for line in text.lines() {
        let t = line.trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub(super) "))
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        let t = t.strip_prefix("async ").unwrap_or(t);
        let mut cands: Vec<&str> = kinds.iter().filter_map(|k| t.strip_prefix(k)).collect();
        // A field (`name: T`) or an enum variant (`Name,`, `Name(..)`, `Name {`).
        cands.push(t);
        for c in cands {
            let Some(rest) = c.strip_prefix(stem) else {
                continue;
            };
            let next = rest.chars().next();
            let boundary = next.is_none_or(|ch| !(ch.is_alphanumeric() || ch == '_'));
            let is_def = c.len() < t.len()
                || rest.starts_with(':')
                || rest.starts_with(',')
                || rest.starts_with('(')
                || rest.starts_with(" {")
                || rest.starts_with(" =");
            if is_def && (wild || boundary) {
                return true;
            }
        }
    }
    false
}

/// Test files named `file` (or at `path`, relative to `crates/` or the root) in any crate.
fn test_files(spec: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if spec.contains('/') {
        for base in [root().join("crates"), root()] {
            let p = base.join(spec);
            if p.exists() {
                out.push(p);
            }
        }
        return out;
    }
    for (_, dir) in crates() {
        let p = dir.join("tests").join(spec);
        if p.exists() {
            out.push(p);
        }
    }
    out
}

/// Whether the path (already without braces) names something that exists.
fn resolves(path: &str) -> bool {
    let segs: Vec<&str> = path.split("::").collect();
    let (last, head) = segs.split_last().unwrap();
    // A test file, by file name or path: `physics.rs::name`, `gripline-bevy/tests/app.rs::name`.
    if head.len() == 1 && head[0].ends_with(".rs") {
        return test_files(head[0])
            .iter()
            .any(|f| defines(&fs::read_to_string(f).unwrap(), last));
    }
    // A crate's own name first: `gripline::sandbox::reference_drive`.
    let mut crates_to_try = crates();
    let mut segs = &segs[..];
    if let Some(pos) = crates_to_try.iter().position(|(n, _)| n == segs[0]) {
        crates_to_try = vec![crates_to_try.remove(pos)];
        segs = &segs[1..];
    }
    if segs.is_empty() {
        return true;
    }
    for (_, dir) in &crates_to_try {
        // A test file named by its stem: `paper::drag_by_hand`, `wheels::on_split_mu_*`.
        if segs.len() == 2 {
            let f = dir.join("tests").join(format!("{}.rs", segs[0]));
            if f.exists() && defines(&fs::read_to_string(&f).unwrap(), segs[1]) {
                return true;
            }
        }
        // A module path, then items: `step::tyres::tyre_setup`, `drivetrain::DrivetrainState::plan`.
        let (file, used) = module_file(dir, segs);
        let items = &segs[used..];
        if items.is_empty() {
            if used > 0 {
                return true;
            }
            continue;
        }
        let mut files = vec![file];
        if used == 0 {
            // A type named at the crate's root: look in every file of the crate.
            files.clear();
            rust_files(&dir.join("src"), &mut files);
        }
        let all_defined = files.iter().any(|f| {
            let text = fs::read_to_string(f).unwrap();
            items.iter().all(|i| defines(&text, i))
        });
        // `Type::method` with the method in another file of the crate (an `impl` elsewhere).
        let split = {
            let mut all = Vec::new();
            rust_files(&dir.join("src"), &mut all);
            let texts: Vec<String> = all.iter().map(|f| fs::read_to_string(f).unwrap()).collect();
            items.iter().all(|i| texts.iter().any(|t| defines(t, i)))
                && texts.iter().any(|t| defines(t, items[0]))
        };
        if all_defined || (used == 0 && split) {
            return true;
        }
    }
    false
}

/// `a::{b, c}` → `a::b`, `a::c` (one level of braces).
fn expand(token: &str) -> Vec<String> {
    match (token.find('{'), token.rfind('}')) {
        (Some(a), Some(b)) if a < b => token[a + 1..b]
            .split(',')
            .map(|part| format!("{}{}{}", &token[..a], part.trim(), &token[b + 1..]))
            .collect(),
        _ => vec![token.to_string()],
    }
}

/// Names from other projects the docs compare with, not gripline's.
const ELSEWHERE: [&str; 8] = [
    "Transform::",
    // bevy_rapier3d's and avian3d's own.
    "Collider::",
    "RapierPhysicsPlugin::",
    "PhysicsPlugins::",
    "VehicleEngineSettings::",
    "PhysicsSet::",
    "PhysicsStepSystems::",
    "TimestepMode::",
];

fn docs() -> Vec<PathBuf> {
    let mut v = vec![root().join("README.md"), root().join("ARCHITECTURE.md")];
    for e in fs::read_dir(root().join("crates")).unwrap().flatten() {
        if e.path().join("README.md").exists() {
            v.push(e.path().join("README.md"));
        }
    }
    for e in fs::read_dir(root().join("docs")).unwrap().flatten() {
        if e.path().extension().is_some_and(|x| x == "md") {
            v.push(e.path());
        }
    }
    v
}

/// Every backticked span of a Markdown text, outside fenced code blocks.
fn spans(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut parts = line.split('`');
        parts.next();
        while let (Some(inside), Some(_)) = (parts.next(), parts.next()) {
            out.push(inside.to_string());
        }
    }
    out
}

#[test]
fn every_code_path_and_test_the_docs_name_exists() {
    let mut missing = BTreeSet::new();
    let mut checked = 0;
    for doc in docs() {
        let text = fs::read_to_string(&doc).unwrap();
        let name = doc.file_name().unwrap().to_string_lossy().into_owned();
        for span in spans(&text) {
            // The path part of a span such as `CarOptions::rest = false` or `World::step(dt)`.
            let token = match (span.find('{'), span.find('}')) {
                // `StepOutput::{forces, total_torque}`: the braces hold a list.
                (Some(a), Some(b)) if a < b && !span[..a].contains(' ') => &span[..=b],
                _ => span
                    .split([' ', '(', '='])
                    .next()
                    .unwrap_or("")
                    .trim_end_matches("()"),
            };
            if !token.contains("::") || ELSEWHERE.iter().any(|e| token.starts_with(e)) {
                continue;
            }
            if !token
                .chars()
                .all(|c| c.is_alphanumeric() || "_:*{},. /-".contains(c))
            {
                continue;
            }
            for path in expand(token) {
                checked += 1;
                if !resolves(&path) {
                    missing.insert(format!("{name}: `{path}`"));
                }
            }
        }
    }
    assert!(checked > 80, "only {checked} paths checked");
    assert!(
        missing.is_empty(),
        "the docs name {} path(s) the code does not have:\n{}",
        missing.len(),
        missing.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn every_file_the_docs_name_exists() {
    let mut missing = BTreeSet::new();
    let mut all = Vec::new();
    for dir in ["crates", "demo", "docs", "cars", "scripts", "web", "fuzz"] {
        let mut files = Vec::new();
        fn walk(d: &Path, out: &mut Vec<PathBuf>) {
            for e in fs::read_dir(d).into_iter().flatten().flatten() {
                let p = e.path();
                if p.is_dir() {
                    walk(&p, out);
                } else {
                    out.push(p);
                }
            }
        }
        walk(&root().join(dir), &mut files);
        all.extend(files);
    }
    for doc in docs() {
        let text = fs::read_to_string(&doc).unwrap();
        let name = doc.file_name().unwrap().to_string_lossy().into_owned();
        for span in spans(&text) {
            // A span that is a path alone (not an error message quoting a file name).
            if span.contains(' ') {
                continue;
            }
            let token = span.split([':', '#']).next().unwrap_or("");
            let is_file = [".rs", ".md", ".toml", ".sh", ".html", ".png"]
                .iter()
                .any(|x| token.ends_with(x))
                && !token.contains('*')
                && !token.starts_with("~")
                && !token.contains("x.toml")
                && !token.starts_with("my-")
                && !token.starts_with("out")
                && !token.starts_with("shot");
            if !is_file {
                continue;
            }
            let found = if token.contains('/') {
                root().join(token).exists()
                    || root().join("crates").join(token).exists()
                    || all.iter().any(|f| f.to_string_lossy().ends_with(token))
            } else {
                all.iter()
                    .any(|f| f.file_name().is_some_and(|n| n == token))
                    || root().join(token).exists()
            };
            if !found {
                missing.insert(format!("{name}: `{token}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "the docs name {} file(s) the repository does not have:\n{}",
        missing.len(),
        missing.into_iter().collect::<Vec<_>>().join("\n")
    );
}

/// Every 64-bit hash the docs quote (`0x` and 16 hex digits) is the reference drive's golden
/// hash the crate publishes, which `robustness.rs` pins: a physics change that updates it
/// fails here until the docs quote the new one.
#[test]
fn every_hash_the_docs_quote_is_the_golden_one() {
    let golden = format!("{:#018x}", gripline::sandbox::REFERENCE_DRIVE_HASH);
    // The one other hash the docs may quote: the same drive in a scalar-maths build.
    let scalar = format!("{:#018x}", gripline::sandbox::SCALAR_MATH_REFERENCE_HASH);
    let mut wrong = Vec::new();
    let mut found = 0;
    for doc in docs() {
        let text = fs::read_to_string(&doc).unwrap();
        let b = text.as_bytes();
        for (i, _) in text.match_indices("0x") {
            let hex = &b[i + 2..(i + 18).min(b.len())];
            let next = b.get(i + 18).copied().unwrap_or(b' ');
            if hex.len() == 16 && hex.iter().all(u8::is_ascii_hexdigit) && !next.is_ascii_hexdigit()
            {
                found += 1;
                let quoted = &text[i..i + 18];
                if quoted != golden && quoted != scalar {
                    wrong.push(format!("{}: {quoted}", doc.display()));
                }
            }
        }
    }
    assert!(found >= 1, "no doc quotes the golden hash");
    assert!(
        wrong.is_empty(),
        "the golden hash is {golden}; the docs quote:\n{}",
        wrong.join("\n")
    );
}

/// The README's `[dependencies]` lines name the crates as they are (name, folder) and the
/// version it states is the workspace's.
#[test]
fn the_readme_dependencies_are_the_crates_as_they_are() {
    let readme = fs::read_to_string(root().join("README.md")).unwrap();
    let workspace = fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let version = workspace
        .lines()
        .find_map(|l| l.strip_prefix("version = \""))
        .and_then(|v| v.strip_suffix('"'))
        .unwrap();
    assert!(
        readme.contains(&format!("version {version}")),
        "README does not state version {version}"
    );
    let block = readme.split("```toml\n[dependencies]\n").nth(1).unwrap();
    let block = block.split("```").next().unwrap();
    let mut named = 0;
    for line in block.lines() {
        let Some((name, rest)) = line.split_once(" = ") else {
            continue;
        };
        if let Some(path) = rest.split("path = \"../gripline/").nth(1) {
            let folder = path.split('"').next().unwrap();
            let manifest = fs::read_to_string(root().join(folder).join("Cargo.toml")).unwrap();
            assert!(
                manifest.contains(&format!("name = \"{name}\"")),
                "{folder} is not the crate {name}"
            );
            named += 1;
        } else {
            // An outside crate: the version the workspace uses.
            let want = rest.trim_matches('"');
            let ours = workspace
                .lines()
                .find(|l| l.starts_with(&format!("{name} = ")))
                .unwrap_or_else(|| panic!("the workspace does not use {name}"));
            assert!(
                ours.contains(&format!("\"{want}\"")),
                "README: {name} = {want}; workspace: {ours}"
            );
        }
    }
    assert_eq!(named, 3, "{block}");
}

/// The bench rows the README quotes are rows of docs/speed.md's table (one measurement, quoted).
#[test]
fn the_readme_speed_rows_are_the_speed_pages() {
    let readme = fs::read_to_string(root().join("README.md")).unwrap();
    let speed = fs::read_to_string(root().join("docs/speed.md")).unwrap();
    let section = readme.split("## Speed").nth(1).unwrap();
    let rows: Vec<&str> = section.lines().filter(|l| l.starts_with("| ")).collect();
    assert!(rows.len() >= 3, "{section}");
    for row in rows {
        assert!(
            speed.lines().any(|l| l == row),
            "README row not in docs/speed.md: {row}"
        );
    }
}

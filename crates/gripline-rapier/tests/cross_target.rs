//! Cross-target determinism (issue 32): the digests of `crates/gripline-xtarget` — the core's
//! golden reference drive, every saved state of a 60 s drive, and every step's `World::checksum`
//! of a Rapier world where a car hits a crate and another scrapes a wall — are the same natively
//! (this machine's x86_64) and in wasm32 (the bare module under Node's WebAssembly), in the
//! default build and with Rapier's `enhanced-determinism` (the `rapier-determinism` feature).
//!
//! It builds that crate four times (two targets, two feature sets) into its own target folder
//! (`$CARGO_TARGET_DIR/xtarget`), so it runs only when asked: `GRIPLINE_XTARGET_TEST=1` (`.ci/run`
//! sets it). It needs Node and the wasm32-unknown-unknown target (`rustup target add
//! wasm32-unknown-unknown`; `scripts/web.sh` adds it too).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
        .join("xtarget")
}

/// `cargo build` (or `run`) of the check crate; its stdout.
fn cargo(args: &[&str]) -> String {
    let manifest = root().join("crates/gripline-xtarget/Cargo.toml");
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(args)
        .arg("--manifest-path")
        .arg(&manifest)
        .env("CARGO_TARGET_DIR", target_dir())
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The three digests, natively and in wasm32, for a feature set.
fn digests(features: &[&str]) -> (String, String) {
    let mut native = vec!["run", "--release", "--quiet"];
    native.extend_from_slice(features);
    let native = cargo(&native).trim().to_string();
    let mut wasm = vec![
        "build",
        "--release",
        "--quiet",
        "--lib",
        "--target",
        "wasm32-unknown-unknown",
    ];
    wasm.extend_from_slice(features);
    cargo(&wasm);
    let module = target_dir().join("wasm32-unknown-unknown/release/gripline_xtarget.wasm");
    let out = Command::new("node")
        .arg(root().join("crates/gripline-xtarget/run.mjs"))
        .arg(&module)
        .output()
        .expect("node runs (Debian: apt-get install nodejs)");
    assert!(
        out.status.success(),
        "node failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        native,
        String::from_utf8(out.stdout).unwrap().trim().to_string(),
    )
}

fn field<'a>(json: &'a str, key: &str) -> &'a str {
    let at = json.find(&format!("\"{key}\": \"")).expect(key) + key.len() + 5;
    &json[at..at + 18]
}

#[test]
fn the_digests_are_the_same_natively_and_in_wasm32() {
    if std::env::var("GRIPLINE_XTARGET_TEST").ok().as_deref() != Some("1") {
        eprintln!("skipped: set GRIPLINE_XTARGET_TEST=1 (.ci/run does)");
        return;
    }
    // The default build's golden hash, and with Rapier's enhanced-determinism (whose glam does
    // its maths without SIMD) the scalar one.
    let golden = format!("{:#018x}", gripline::sandbox::REFERENCE_DRIVE_HASH);
    let scalar = format!("{:#018x}", gripline::sandbox::SCALAR_MATH_REFERENCE_HASH);
    for (features, reference) in [
        (&[][..], golden),
        (&["--features", "rapier-determinism"][..], scalar),
    ] {
        let (native, wasm) = digests(features);
        println!("{features:?}\n  x86_64 {native}\n  wasm32 {wasm}");
        assert_eq!(native, wasm, "{features:?}: the targets differ");
        assert_eq!(
            field(&native, "core_reference_hash"),
            reference,
            "{features:?}"
        );
    }
}

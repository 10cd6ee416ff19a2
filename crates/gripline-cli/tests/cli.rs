//! The `gripline` command end to end: every subcommand, its JSON, its error paths, and the
//! published figures the issue requires.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn gripline(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gripline"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_prints_the_derived_figures() {
    let (ok, out, _) = gripline(&["check", "cars/boxster-s-2004.toml"]);
    assert!(ok);
    assert!(out.contains("valid"));
    assert!(
        out.contains("static wheel loads: front 3159 N, rear 3708 N"),
        "{out}"
    );
    assert!(out.contains("peak power 190.9 kW"), "{out}");
    assert!(out.contains("1: 66 2: 114 3: 165"), "{out}");
    assert!(out.contains("drag-limited top speed"), "{out}");
}

#[test]
fn errors_are_one_clear_line_and_a_failure_exit() {
    for (args, expect) in [
        (
            vec!["check", "cars/nope.toml"],
            "error: cars/nope.toml: cannot read the file",
        ),
        (vec!["test", "Cargo.toml"], "error: Cargo.toml:"),
        (vec!["validate", "README.md"], "error: README.md:"),
        (
            vec!["test", "cars/mustang-gt-2015.toml", "--scenario", "donuts"],
            "error: --scenario: unknown scenario `donuts`",
        ),
        (
            vec!["test", "cars/mustang-gt-2015.toml", "--dt", "0"],
            "error: --dt: 0 is not a time step",
        ),
    ] {
        let (ok, out, err) = gripline(&args);
        assert!(!ok, "{args:?} succeeded: {out}");
        assert!(err.starts_with(expect), "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("backtrace"),
            "{err}"
        );
    }
}

#[test]
fn an_invalid_car_names_the_field() {
    let dir = std::env::temp_dir().join(format!("gripline-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text.replace("mass_kg = 1761.0", "mass_kg = -5.0")).unwrap();
    let path = bad.to_str().unwrap();
    for cmd in ["check", "test", "validate"] {
        let (ok, _, err) = gripline(&[cmd, path]);
        assert!(!ok);
        assert_eq!(
            err.trim(),
            format!("error: {path}: chassis.mass_kg: -5 must be positive")
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn test_json_has_every_scenario_and_metric() {
    let dir = std::env::temp_dir().join(format!("gripline-cli-{}", std::process::id()));
    let (ok, out, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("exactly one JSON object");
    assert_eq!(v["car"], "Ford Mustang GT (S550, 2015, PP)");
    // dt as a short decimal, not the f32's widened digits.
    assert_eq!(v["dt"].as_f64().unwrap(), 0.016667);
    let s = &v["scenarios"];
    for (scenario, metric) in [
        ("accel", "zero_to_100_kmh_s"),
        ("accel", "zero_to_60_mph_s"),
        ("accel", "quarter_mile_s"),
        ("top-speed", "top_speed_kmh"),
        ("braking", "braking_100_0_m"),
        ("skidpad", "skidpad_g"),
        ("step-steer", "steady_yaw_rate_deg_s"),
        ("slope-hold", "creep_m"),
        ("bumps", "ramp_max_pitch_deg"),
    ] {
        assert!(
            s[scenario][metric].as_f64().is_some(),
            "{scenario}.{metric} missing in {out}"
        );
    }
    assert!(s["slope-hold"]["creep_m"].as_f64().unwrap() < 0.01);
    // The arcade scenarios' keys (issue 33); `flip.upright_s_*` may be null (never upright).
    for (scenario, metric) in [
        ("drift", "target_deg"),
        ("drift", "held_s"),
        ("drift", "held_s_off"),
        ("lift-off-oversteer", "spun_at_0"),
        ("lift-off-oversteer", "spun_at_1"),
        ("flip", "upright_s_from_90"),
        ("flip", "upright_s_from_180"),
        ("jump", "landing_pitch_deg_on"),
        ("jump", "landing_pitch_deg_off"),
        ("jump", "four_wheels_s_on"),
        ("coast", "max_energy_rise_j"),
    ] {
        assert!(
            s[scenario].get(metric).is_some(),
            "{scenario}.{metric} missing in {out}"
        );
    }
    // Measured over the dial: an array of eleven, the first value the dial 0's.
    let slips = s["lift-off-oversteer"]["max_body_slip_deg"]
        .as_array()
        .expect("max_body_slip_deg is an array");
    assert_eq!(slips.len(), 11);
    assert_eq!(
        slips[0].as_f64(),
        s["lift-off-oversteer"]["max_body_slip_deg_0_0"].as_f64()
    );
    assert_eq!(
        s["lift-off-oversteer"]["recover_s"]
            .as_array()
            .map(Vec::len),
        Some(11)
    );
    for name in [
        "accel",
        "top-speed",
        "braking",
        "skidpad",
        "step-steer",
        "slope-hold",
        "bumps",
    ] {
        let csv = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        assert!(
            csv.starts_with("t_s,speed_kmh,rpm,gear") && csv.lines().count() > 10,
            "{name}.csv"
        );
        let png = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{name}.png");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn test_prints_a_table_for_one_scenario() {
    let (ok, out, _) = gripline(&[
        "test",
        "cars/boxster-s-2004.toml",
        "--scenario",
        "braking",
        "--dt",
        "0.01",
    ]);
    assert!(ok);
    assert!(out.contains("| braking | braking_100_0_m |"), "{out}");
    assert!(!out.contains("accel"));
}

fn validate(car: &str) -> serde_json::Value {
    let (ok, out, err) = gripline(&["validate", car, "--json"]);
    assert!(ok, "{err}");
    serde_json::from_str(out.trim()).expect("exactly one JSON object")
}

fn error_of(v: &serde_json::Value, name: &str) -> f64 {
    let m = v["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == name)
        .unwrap();
    let (s, p, e) = (
        m["simulated"].as_f64().unwrap(),
        m["published"].as_f64().unwrap(),
        m["error_pct"].as_f64().unwrap(),
    );
    assert!(((s - p) / p * 100.0 - e).abs() < 1e-3);
    e
}

#[test]
fn the_boxster_lands_within_10_percent_of_its_0_100_and_top_speed() {
    let v = validate("cars/boxster-s-2004.toml");
    for name in ["zero_to_100_kmh_s", "top_speed_kmh"] {
        let e = error_of(&v, name);
        assert!(e.abs() < 10.0, "{name}: {e:+.1} %");
    }
}

#[test]
fn the_mustang_lands_within_10_percent_of_its_0_60_braking_and_skidpad() {
    let v = validate("cars/mustang-gt-2015.toml");
    for name in ["zero_to_60_mph_s", "braking_100_0_m", "skidpad_g"] {
        let e = error_of(&v, name);
        assert!(e.abs() < 10.0, "{name}: {e:+.1} %");
    }
}

#[test]
fn bench_json_has_a_row_per_mix_ground_and_count() {
    let (ok, out, err) = gripline(&[
        "bench", "--cars", "1,3", "--steps", "3", "--reps", "1", "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("exactly one JSON object");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    let mixes: Vec<&str> = rows.iter().map(|r| r["mix"].as_str().unwrap()).collect();
    assert_eq!(mixes[..4], ["driving"; 4]);
    assert_eq!(mixes[4..8], ["parked"; 4]);
    assert_eq!(mixes[8..], ["mixed"; 4]);
    for r in rows {
        for k in [
            "core_ns",
            "full_ns",
            "rapier_controller_ns",
            "rapier_world_ns",
            "ratio",
        ] {
            assert!(r[k].as_f64().is_some_and(|x| x > 0.0), "{k} in {r}");
        }
    }
    assert_eq!(rows[0]["ground"], "flat");
    assert_eq!(rows[3]["ground"], "heightfield");
    let (ok, _, err) = gripline(&["bench", "--cars", "0"]);
    assert!(!ok && err.starts_with("error: --cars:"), "{err}");
    let (ok, _, err) = gripline(&["bench", "--plot", "/nonexistent/dir/bench.png"]);
    assert!(
        !ok && err.starts_with(
            "error: /nonexistent/dir/bench.png: cannot write the plot: No such file or directory"
        ),
        "{err}"
    );
    let (ok, _, err) = gripline(&["test", "cars/mustang-gt-2015.toml", "--dt", "-1"]);
    assert!(
        !ok && err.starts_with("error: --dt: -1 is not a time step"),
        "{err}"
    );
    let (ok, _, err) = gripline(&["bench", "--mix", "idle"]);
    assert!(
        !ok && err.starts_with("error: --mix: unknown mix `idle`"),
        "{err}"
    );
    let (ok, out, _) = gripline(&[
        "bench", "--cars", "2", "--steps", "2", "--reps", "1", "--mix", "parked", "--ground",
        "flat", "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(ok && v["rows"].as_array().unwrap().len() == 1 && v["rows"][0]["mix"] == "parked");
    // Issue 36's traffic: three cars in ten drive; a row says what a frame of car updates costs
    // (ms) and on how many threads: the per-car cost times the cars.
    let (ok, out, err) = gripline(&[
        "bench", "--cars", "10", "--steps", "2", "--reps", "1", "--mix", "traffic", "--ground",
        "flat", "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let r = &v["rows"][0];
    assert_eq!(r["mix"], "traffic");
    assert!(r["threads"].as_u64().is_some_and(|t| t >= 1), "{r}");
    let per_car = r["full_parallel_ns"]
        .as_f64()
        .or_else(|| r["full_ns"].as_f64())
        .unwrap();
    let frame = r["car_updates_ms_per_frame"].as_f64().unwrap();
    // (The JSON rounds to a millionth.)
    assert!((frame - per_car * 10.0 / 1e6).abs() <= 1e-6, "{r}");
}

#[test]
fn fit_writes_the_fitted_car_and_prints_the_json_the_readme_describes() {
    let dir = std::env::temp_dir().join(format!("gripline-cli-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("fitted.toml");
    let out_arg = out.to_str().unwrap();
    let (ok, stdout, err) = gripline(&[
        "fit",
        "cars/boxster-s-palmer.toml",
        "--max-evals",
        "40",
        "--cross-validate",
        "--json",
        "--out",
        out_arg,
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["car"], "Boxster S - Palmer model (seed paper)");
    let figures = v["figures"].as_array().unwrap();
    let names: Vec<&str> = figures
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["zero_to_100_kmh_s", "top_speed_kmh"]);
    for f in figures {
        for k in ["target", "before", "after"] {
            assert!(f[k].as_f64().is_some(), "{f}");
        }
    }
    // The default set for an acceleration and a top-speed figure.
    let paths: Vec<&str> = v["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["path"].as_str().unwrap())
        .collect();
    assert_eq!(
        paths,
        ["transmission.drivetrain_loss", "aero.drag_coefficient"]
    );
    for p in v["parameters"].as_array().unwrap() {
        let (lo, hi, x) = (
            p["lo"].as_f64().unwrap(),
            p["hi"].as_f64().unwrap(),
            p["fitted"].as_f64().unwrap(),
        );
        assert!(lo <= x && x <= hi && p["at_bound"].is_boolean(), "{p}");
    }
    assert!(v["evaluations"].as_u64().unwrap() > 40);
    let cv = v["cross_validation"].as_array().unwrap();
    assert_eq!(cv.len(), 2);
    for c in cv {
        for k in ["left_out", "predicted", "target", "error_pct"] {
            assert!(!c[k].is_null(), "{c}");
        }
    }
    let fitted = std::fs::read_to_string(&out).unwrap();
    assert!(fitted.contains("# fitted by `gripline fit`"), "{fitted}");
    let (ok, _, err) = gripline(&["validate", out_arg]);
    assert!(ok, "the fitted file validates: {err}");

    let (ok, table, _) = gripline(&["fit", "cars/boxster-s-palmer.toml", "--max-evals", "20"]);
    assert!(ok);
    assert!(
        table.contains("| figure | target | before | after |"),
        "{table}"
    );
    assert!(
        table.contains("| parameter | start | fitted | ± | bounds |"),
        "{table}"
    );
    assert!(
        table.contains("(--out FILE writes the fitted car file)"),
        "{table}"
    );

    for (args, expect) in [
        (
            vec![
                "fit",
                "cars/boxster-s-palmer.toml",
                "--vary",
                "tyres.front.max_gripp",
            ],
            "error: --vary tyres.front.max_gripp: unknown path",
        ),
        (
            vec![
                "fit",
                "cars/boxster-s-palmer.toml",
                "--target",
                "top_speed_kmh=fast",
            ],
            "error: --target top_speed_kmh: `fast` is not a number",
        ),
        (
            vec!["fit", "cars/boxster-s-palmer.toml", "--max-evals", "0"],
            "error: --max-evals: must be at least 1",
        ),
    ] {
        let (ok, _, err) = gripline(&args);
        assert!(!ok && err.starts_with(expect), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `sweep` generates its cars, writes them with `--out`, prints the promise table (and JSON),
/// and names a bad `--cars` or `--scenario`.
#[test]
fn sweep_runs_a_generated_fleet_and_says_what_held() {
    let dir = std::env::temp_dir().join(format!("gripline-sweep-{}", std::process::id()));
    let out_dir = dir.to_string_lossy().into_owned();
    let (ok, out, err) = gripline(&[
        "sweep",
        "--cars",
        "3",
        "--scenario",
        "slope-hold,washboard",
        "--out",
        &out_dir,
    ]);
    assert!(ok, "{out}\n{err}");
    assert!(
        out.starts_with(
            "3 generated cars (seed 1), 2 scenarios each at 1/20, 1/30, 1/60 and 1/240 s"
        ),
        "{out}"
    );
    // 3 cars × 2 scenarios × 4 time steps, and a parked check per car and step.
    assert!(out.contains("| finite | 24 | 0 |"), "{out}");
    assert!(
        out.contains("| parked: holds, or says why not | 12 | 0 |"),
        "{out}"
    );
    assert!(out.contains("| kart | 1 | 0 |"), "{out}");
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(files.len(), 3);
    for f in files {
        let path = f.unwrap().path();
        gripline::load_car_file(&path).unwrap_or_else(|e| panic!("{e}"));
    }
    std::fs::remove_dir_all(&dir).ok();

    let (ok, json, _) = gripline(&["sweep", "--cars", "1", "--scenario", "braking", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["cars"], 1);
    assert_eq!(v["failures"].as_array().map(Vec::len), Some(0));
    assert_eq!(v["checked"][0]["checked"], 4);

    let (ok, _, err) = gripline(&["sweep", "--cars", "0"]);
    assert!(!ok);
    assert!(err.contains("--cars: 0 cars"), "{err}");
    let (ok, _, err) = gripline(&["sweep", "--cars", "1", "--scenario", "nope"]);
    assert!(!ok);
    assert!(err.contains("nope"), "{err}");
}

/// `test --record` writes a replay that `replay` drives again bit for bit; an input changed
/// (with the file's digest made to match) ends elsewhere and fails; a hand edit fails its digest.
#[test]
fn a_recorded_drive_replays_bit_for_bit_and_an_edit_is_caught() {
    let dir = std::env::temp_dir().join(format!("gripline-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("turn.json");
    let f = file.to_string_lossy().into_owned();
    let (ok, _, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--scenario",
        "handbrake-turn",
        "--dt",
        "0.0333333",
        "--record",
        &f,
    ]);
    assert!(ok, "{err}");
    let (ok, json, err) = gripline(&["replay", &f, "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["replay"]["checksum_ok"], true);
    assert_eq!(v["replay"]["runs"], 1);
    assert!(v["replay"]["steps"].as_u64().unwrap() > 50, "{v}");

    // One input changed, the digest recomputed: the drive ends elsewhere.
    let text = std::fs::read_to_string(&file).unwrap();
    let mut r = gripline_cli::replay::from_json(&text).unwrap();
    // (The turn is at full lock: a steer of 0 for one step.)
    r.tape.runs[0].inputs[10].steer = 0.0;
    let forged = dir.join("forged.json");
    std::fs::write(
        &forged,
        gripline_cli::replay::to_json(&r.car_file, r.scenario, r.dt, &r.tape),
    )
    .unwrap();
    let (ok, out, err) = gripline(&["replay", &forged.to_string_lossy()]);
    assert!(!ok);
    assert!(out.contains("MISMATCH: run 1: checksum"), "{out}");
    assert!(err.contains("the replay does not match"), "{err}");

    // Edited by hand: the digest says so.
    let edited = dir.join("edited.json");
    let hand = text.replacen("0.0333333", "0.0333334", 1);
    std::fs::write(&edited, hand).unwrap();
    let (ok, _, err) = gripline(&["replay", &edited.to_string_lossy()]);
    assert!(!ok);
    assert!(
        err.contains("digest: the file was changed after it was recorded"),
        "{err}"
    );

    // One scenario per recording.
    let (ok, _, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--scenario",
        "accel,braking",
        "--record",
        &f,
    ]);
    assert!(!ok);
    assert!(err.contains("--record: records one scenario"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

//! What a newcomer meets in the first hour with the `gripline` command: a manual car that
//! shifts in the test drivers' hands, `validate` usable in CI (a figure never reached fails,
//! `--fail-above`), and the rough edges of the other subcommands.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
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

/// A car file in a temporary folder: the Mustang's with `edit` applied to its text.
fn car_file(name: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gripline-newcomer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// `text` with `from` replaced, which must be in it.
fn swap(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the car file");
    text.replace(from, to)
}

/// The Mustang is a manual (its file says `automatic = false`): the test driver shifts it at
/// the best points, so it reaches its top speed in a top gear and 0–60 mph in the 4 s range
/// (before, a manual car sat in first gear at 60 km/h and nothing said so).
#[test]
fn a_manual_car_shifts_through_its_gears_in_the_test_drivers_hands() {
    let (ok, out, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--scenario",
        "top-speed",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let top = &v["scenarios"]["top-speed"];
    assert!(top["top_speed_kmh"].as_f64().unwrap() > 240.0, "{top}");
    assert!(top["gear"].as_f64().unwrap() >= 5.0, "{top}");
}

/// `validate` fails (exit 1, naming the figure) when the car never reaches a figure, and
/// prints `-` with what it means; a one-gear car geared for 40 km/h never sees 60 mph.
#[test]
fn validate_fails_when_a_figure_is_never_reached() {
    let slow = car_file("slow.toml", |t| {
        t.replace(
            "gear_ratios = [3.66, 2.43, 1.69, 1.32, 1.00, 0.65]",
            "gear_ratios = [6.0]",
        )
    });
    let (ok, out, err) = gripline(&["validate", slow.to_str().unwrap()]);
    assert!(!ok, "{out}");
    assert!(err.contains("never reached: zero_to_60_mph_s"), "{err}");
    assert!(
        out.contains("| zero_to_60_mph_s | - | 4.400 | - |"),
        "{out}"
    );
    assert!(out.contains("- : the car never reached it"), "{out}");
}

/// `--fail-above PCT` makes `validate` a CI check: the Mustang's braking misses by about 8.5 %
/// (and its top speed, governed, by under 1 %), so 5 % fails naming the one and not the other,
/// and 50 % passes; a bad percentage is refused.
#[test]
fn validate_fail_above_turns_the_table_into_a_check() {
    let (ok, _, err) = gripline(&["validate", "cars/mustang-gt-2015.toml", "--fail-above", "5"]);
    assert!(!ok);
    assert!(
        err.contains("over 5 %:")
            && err.contains("braking_100_0_m")
            && !err.contains("top_speed_kmh"),
        "{err}"
    );
    let (ok, _, err) = gripline(&[
        "validate",
        "cars/mustang-gt-2015.toml",
        "--fail-above",
        "50",
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = gripline(&[
        "validate",
        "cars/mustang-gt-2015.toml",
        "--fail-above",
        "-3",
    ]);
    assert!(
        !ok && err.contains("--fail-above: -3 is not a percentage"),
        "{err}"
    );
}

/// `check --json` prints one object with the derived figures and the warnings; a car no real
/// car resembles (a final drive of 10⁶) is valid but warned about by `check`, `validate` and
/// `test`, in text and in JSON, naming the field.
#[test]
fn check_json_and_warnings_for_an_implausible_car() {
    let (ok, out, err) = gripline(&["check", "cars/mustang-gt-2015.toml", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["mass_kg"].as_f64().unwrap(), 1761.0);
    assert_eq!(v["gear_top_speeds_kmh"].as_array().unwrap().len(), 6);
    assert_eq!(v["automatic"], false);
    assert_eq!(v["dual_clutch"], false);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0, "{v}");
    // A dual-clutch box says so.
    let dct = car_file("dct.toml", |t| {
        swap(
            &t,
            "[transmission]\n",
            "[transmission]\ndual_clutch = true\n",
        )
    });
    let (ok, out, err) = gripline(&["check", dct.to_str().unwrap()]);
    assert!(
        ok && out.contains("gearbox: manual") && out.contains("dual-clutch"),
        "{out}{err}"
    );
    // No car the repository ships is warned about.
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cars")).unwrap() {
        let path = entry.unwrap().path();
        let (ok, out, err) = gripline(&["check", path.to_str().unwrap()]);
        assert!(
            ok && !out.contains("warning:"),
            "{}: {out}{err}",
            path.display()
        );
    }

    let silly = car_file("silly.toml", |t| {
        swap(&t, "final_drive = 3.73", "final_drive = 1e6")
    });
    let silly = silly.to_str().unwrap();
    let (ok, out, err) = gripline(&["check", silly]);
    assert!(ok, "{err}");
    assert!(
        out.contains("warning: transmission.gear_ratios[0]: gear 1 tops out at"),
        "{out}"
    );
    let (ok, out, err) = gripline(&["check", silly, "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let paths: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["path"].as_str().unwrap())
        .collect();
    assert!(paths.contains(&"transmission.gear_ratios[5]"), "{v}");
    let (_, out, _) = gripline(&["test", silly, "--scenario", "slope-hold"]);
    assert!(
        out.contains("warning: transmission.gear_ratios[0]"),
        "{out}"
    );
    let (_, out, _) = gripline(&["test", silly, "--scenario", "slope-hold", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(!v["warnings"].as_array().unwrap().is_empty(), "{v}");
}

/// Car-file errors a newcomer meets first name the duplicate key and say "a number".
#[test]
fn load_errors_name_the_duplicate_key_and_speak_plainly() {
    let dup = car_file("dup.toml", |t| {
        swap(&t, "mass_kg = 1761.0", "mass_kg = 1761.0\nmass_kg = 1800.0")
    });
    let (ok, _, err) = gripline(&["check", dup.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("chassis.mass_kg: duplicate key `mass_kg`"),
        "{err}"
    );
    let text = car_file("text.toml", |t| {
        swap(&t, "mass_kg = 1761.0", "mass_kg = \"heavy\"")
    });
    let (ok, _, err) = gripline(&["check", text.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("expected a number"), "{err}");
    assert!(!err.contains("f32"), "{err}");
}

/// `--scenario` takes a comma-separated list (each once, in the order given) and names the
/// scenarios when one is unknown; `test --help` lists every scenario; whole numbers print
/// without decimals and `-` is explained.
#[test]
fn test_takes_a_list_of_scenarios_and_prints_plainly() {
    let (ok, out, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--scenario",
        "slope-hold, launch,slope-hold",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names: Vec<&String> = v["scenarios"].as_object().unwrap().keys().collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(v["scenarios"]["launch"].is_object() && v["scenarios"]["slope-hold"].is_object());

    let (ok, _, err) = gripline(&[
        "test",
        "cars/mustang-gt-2015.toml",
        "--scenario",
        "accel,brakeing",
    ]);
    assert!(!ok);
    assert!(
        err.contains("unknown scenario `brakeing`") && err.contains("split-mu"),
        "{err}"
    );

    let (_, help, _) = gripline(&["test", "--help"]);
    for name in gripline_cli::scenarios::Scenario::ALL.map(|s| s.name()) {
        assert!(
            help.contains(name),
            "`test --help` does not list {name}: {help}"
        );
    }

    // A one-gear car geared for 40 km/h: 0–100 km/h is never reached (`-`, explained), and
    // `grade_pct` prints as 30, not 30.000.
    let slow = car_file("slow-test.toml", |t| {
        t.replace(
            "gear_ratios = [3.66, 2.43, 1.69, 1.32, 1.00, 0.65]",
            "gear_ratios = [6.0]",
        )
    });
    let (_, out, _) = gripline(&[
        "test",
        slow.to_str().unwrap(),
        "--scenario",
        "launch,slope-hold",
    ]);
    assert!(out.contains("| slope-hold | grade_pct | 30 |"), "{out}");
    assert!(out.contains("| launch | zero_to_100_kmh_s | - |"), "{out}");
    assert!(
        out.contains("- : not measured, the car never got there"),
        "{out}"
    );
}

/// `fit --out` refuses to overwrite the input car file without `--force`, and a fit whose
/// budget runs out says so.
#[test]
fn fit_guards_its_input_and_reports_a_spent_budget() {
    let car = car_file("fit-me.toml", |t| t);
    let car = car.to_str().unwrap();
    let before = std::fs::read_to_string(car).unwrap();
    let (ok, _, err) = gripline(&["fit", car, "--vary", "aero.drag_coefficient", "--out", car]);
    assert!(!ok);
    assert!(err.contains("--out:") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(car).unwrap(), before);

    let (ok, out, err) = gripline(&[
        "fit",
        car,
        "--vary",
        "aero.drag_coefficient,tyres.*.max_grip",
        "--target",
        "top_speed_kmh=240,skidpad_g=0.9",
        "--max-evals",
        "4",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("stopped on its budget") && out.contains("--max-evals"),
        "{out}"
    );
    assert!(out.contains("by the fit,"), "{out}");
}

/// `bench` run outside the repository, where its default car is not, says to pass `--car`.
#[test]
fn bench_outside_the_repository_mentions_car() {
    let out = Command::new(env!("CARGO_BIN_EXE_gripline"))
        .args(["bench", "--cars", "1", "--steps", "1", "--reps", "1"])
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--car FILE"), "{err}");
}

/// Every scenario writes its telemetry and a plot with `--out`: `platform` (which wrote a
/// header-only CSV) logs its four cases on the deck, `handbrake-turn` logs yaw and body slip.
#[test]
fn every_scenario_writes_its_telemetry_and_plot() {
    let dir = std::env::temp_dir().join(format!("gripline-newcomer-out-{}", std::process::id()));
    let (ok, _, err) = gripline(&[
        "test",
        "cars/boxster-s-2004.toml",
        "--scenario",
        "platform,handbrake-turn",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    for (name, rows) in [("platform", 1000), ("handbrake-turn", 50)] {
        let csv = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let n = lines.clone().count();
        assert!(n >= rows, "{name}: {n} rows");
        let yaw = header.iter().position(|h| *h == "yaw_deg").unwrap();
        let last: Vec<f64> = lines
            .last()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        if name == "handbrake-turn" {
            // The turn ends turned around: the log's heading says so.
            assert!(last[yaw].abs() > 90.0, "{name}: yaw {}", last[yaw]);
        } else {
            // On the deck: within a centimetre of where it parked.
            let x = header.iter().position(|h| *h == "x_m").unwrap();
            assert!(last[x].abs() < 0.01, "{name}: x {}", last[x]);
        }
        let png = std::fs::metadata(dir.join(format!("{name}.png"))).unwrap();
        assert!(png.len() > 50_000, "{name}.png is {} bytes", png.len());
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A newcomer who knows the car's tyres but not their curves names the category. The Mustang
/// with touring all-season tyres instead of its summer ones (its own μ and cornering stiffness
/// lines taken out): the skidpad's limit is the tyres' μ, so it falls by their ratio,
/// 0.95/1.1 = 0.864 (the same load transfer and load sensitivity scale with it), within 3 %.
#[test]
fn a_tyre_category_sets_the_grip_the_skidpad_measures() {
    use gripline_cli::scenarios::{run, Scenario};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let on = |category: &str| {
        let edited: String = text
            .lines()
            .filter(|l| !l.starts_with("max_grip") && !l.starts_with("cornering_stiffness"))
            .map(|l| {
                if l.starts_with("category =") {
                    format!("category = \"{category}\"\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let spec = gripline::load_car_str(&edited, "car.toml").unwrap();
        let o = run(Scenario::Skidpad, &spec, 1.0 / 60.0, &mut |_| {});
        assert!(o.status.ok(), "{category}: {}", o.status.words());
        o.metric("skidpad_g").unwrap()
    };
    let (summer, touring) = (on("max_performance_summer"), on("touring_all_season"));
    let ratio = touring / summer;
    println!("skidpad {summer:.3} g on summer tyres, {touring:.3} g on touring ones: {ratio:.3}");
    assert!((ratio - 0.95 / 1.1).abs() < 0.03, "ratio {ratio}");
}

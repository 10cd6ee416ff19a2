//! `gripline fit`: a synthetic round trip, bounds, errors and determinism.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use gripline::load_car_str;
use gripline_cli::fit::{parse_targets, parse_vary, FitOptions, Fitter};
use gripline_cli::validate::{measure, MEASURES};

const BOXSTER: &str = include_str!("../../../cars/boxster-s-2004.toml");

/// The Boxster without its `[published]` table, so a test's targets are the only figures.
fn boxster_unpublished() -> String {
    let text = BOXSTER
        .split("[published]")
        .next()
        .expect("text before [published]");
    assert!(text.len() + 200 < BOXSTER.len());
    text.to_string()
}

fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the car file");
    text.replace(from, to)
}

/// Change three parameters of the Boxster to known values, simulate that car's six figures,
/// and fit the original car to them: the fitter must find the three values again.
#[test]
fn a_fit_recovers_three_changed_parameters_from_the_figures_they_produce() {
    let truth = replace(
        BOXSTER,
        "drivetrain_loss = 0.12 ",
        "drivetrain_loss = 0.135 ",
    );
    let truth = replace(
        &truth,
        "drag_coefficient = 0.32 ",
        "drag_coefficient = 0.34 ",
    );
    let truth = replace(&truth, "max_grip = 1.1 ", "max_grip = 1.05 ");
    let truth = replace(&truth, "max_grip = 1.1\n", "max_grip = 1.05\n");
    let spec = load_car_str(&truth, "truth.toml").expect("the changed car is valid");
    let names: Vec<&str> = MEASURES.iter().map(|(n, _)| *n).collect();
    let figures = measure(&spec, 1.0 / 60.0, &names, &mut |_, _| {});
    let targets: Vec<(&'static str, f64)> = MEASURES.iter().map(|(n, _)| *n).zip(figures).collect();
    for (n, v) in &targets {
        assert!(v.is_finite(), "{n} of the changed car: {v}");
    }
    let vary = parse_vary("transmission.drivetrain_loss,aero.drag_coefficient,tyres.*.max_grip")
        .expect("valid --vary");
    let fitter = Fitter::new(BOXSTER, "boxster.toml", &vary, &targets).expect("a valid fit");
    let report = fitter.run(&FitOptions::default(), &mut |_, _| {});
    eprintln!("{}", report.table());
    // Well posed: nothing on a bound, nothing flat, nothing trading off.
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    let truth_values = [0.135, 0.34, 1.05];
    for (p, want) in report.parameters.iter().zip(truth_values) {
        let err = (p.fitted - want) / want * 100.0;
        assert!(
            err.abs() < 2.0,
            "{}: fitted {} against {want} ({err:+.2} %)",
            p.path,
            p.fitted
        );
    }
    for f in &report.figures {
        let err = (f.after - f.target) / f.target * 100.0;
        assert!(
            err.abs() < 0.5,
            "{}: {} against {} ({err:+.2} %)",
            f.name,
            f.after,
            f.target
        );
    }
}

fn fit_report(
    car: &str,
    vary: &str,
    targets: &str,
    options: &FitOptions,
) -> gripline_cli::fit::FitReport {
    let vary = parse_vary(vary).expect("valid --vary");
    let targets = parse_targets(targets).expect("valid --target");
    Fitter::new(car, "car.toml", &vary, &targets)
        .expect("a valid fit")
        .run(options, &mut |_, _| {})
}

/// A skidpad of 2.3 g needs a tyre μ near 2.5: the fit stops on the class range's top (1.4)
/// and says so, and a bound beyond what any road tyre reaches is refused.
#[test]
fn a_target_beyond_the_range_stops_on_the_bound_and_says_so() {
    let options = FitOptions {
        max_evals: 40,
        ..FitOptions::default()
    };
    let r = fit_report(BOXSTER, "tyres.*.max_grip", "skidpad_g=2.3", &options);
    let p = &r.parameters[0];
    assert_eq!((p.lo, p.hi), (0.85, 1.4));
    assert!(p.at_bound && p.fitted == 1.4, "{p:?}");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("tyres.*.max_grip stopped on the class range's upper bound 1.4")),
        "{:?}",
        r.warnings
    );
    let f = &r.figures.last().expect("skidpad figure");
    assert_eq!(f.name, "skidpad_g");
    assert!(f.after < 1.5 && f.after > f.before, "{f:?}");
    // The written file holds the bound, on both axles.
    let fitted = load_car_str(&r.fitted_toml, "fitted.toml").expect("the fitted car loads");
    assert_eq!(fitted.spec().tyres.front.max_grip, 1.4);
    assert_eq!(fitted.spec().tyres.rear.max_grip, 1.4);

    let vary = parse_vary("tyres.*.max_grip=1.0..2.5").expect("parses");
    let err = Fitter::new(BOXSTER, "car.toml", &vary, &[]).expect_err("beyond the physical limit");
    assert_eq!(err.field, "--vary tyres.*.max_grip");
    assert!(
        err.reason
            .contains("the upper bound 2.5 is outside the physical limits 0.05..2"),
        "{err}"
    );
}

#[test]
fn bad_requests_are_clear_errors_naming_what_is_wrong() {
    let fit_err = |car: &str, vary: &str, targets: &str| {
        let vary = parse_vary(vary)?;
        let targets = parse_targets(targets)?;
        Fitter::new(car, "car.toml", &vary, &targets).map(|_| ())
    };
    let no_published = boxster_unpublished();
    for (car, vary, targets, field, reason) in [
        (BOXSTER, "tyres.front.max_gripp", "", "--vary tyres.front.max_gripp", "unknown path `tyres.front.max_gripp`"),
        (BOXSTER, "drivetrain.layout", "", "--vary drivetrain.layout", "`drivetrain.layout` is a string in the car file, not a number"),
        (BOXSTER, "engine", "", "--vary engine", "`engine` is a table in the car file, not a number"),
        (BOXSTER, "engine.cylinders=4..8", "", "--vary engine.cylinders", "`engine.cylinders` does not take a fractional number"),
        (BOXSTER, "chassis.length_m", "", "--vary chassis.length_m", "has no class range; give bounds"),
        (BOXSTER, "aero.drag_coefficient=0.4..0.3", "", "--vary aero.drag_coefficient", "the lower bound 0.4 is not below the upper bound 0.3"),
        (BOXSTER, "aero.drag_coefficient=0.3", "", "--vary aero.drag_coefficient", "bounds `0.3` are not LO..HI"),
        (BOXSTER, "aero.drag_coefficient=a..0.3", "", "--vary aero.drag_coefficient", "`a` is not a number"),
        (BOXSTER, "aero.drag_coefficient,aero.drag_coefficient", "", "--vary aero.drag_coefficient", "is given twice"),
        (BOXSTER, "chassis.mass_kg=-5..1500", "", "--vary chassis.mass_kg", "outside the physical limits"),
        (BOXSTER, "tyres.front.pressure_bar=0.1..3", "", "--vary tyres.front.pressure_bar", "the car is not valid at the bound 0.1: car.toml: tyres.front.pressure_bar: 0.1 is outside 0.3..=20"),
        (BOXSTER, "", "skidpad=1.0", "--target skidpad", "unknown figure; expected one of zero_to_100_kmh_s"),
        (BOXSTER, "", "skidpad_g=abc", "--target skidpad_g", "`abc` is not a number"),
        (BOXSTER, "", "skidpad_g=-1", "--target skidpad_g", "-1 is not a positive figure"),
        (BOXSTER, "", "skidpad_g", "--target skidpad_g", "is not NAME=VALUE"),
        (no_published.as_str(), "", "", "car.toml", "no figures to fit"),
        (BOXSTER, "published.top_speed_kmh=200..300", "", "--vary published.top_speed_kmh", "is a published figure"),
        (BOXSTER, "tyres.*.*", "", "--vary tyres.*.*", "has more than one `*`"),
    ] {
        let err = fit_err(car, vary, targets).expect_err(vary);
        assert_eq!(err.field, field, "{vary} {targets}: {err}");
        assert!(err.reason.contains(reason), "{vary} {targets}: {err}");
    }
}

/// The same fit twice gives the same file; the file keeps every comment and line it had,
/// marks what it changed, and simulates to the figures the report gives.
#[test]
fn a_fit_is_deterministic_and_keeps_the_car_file_as_written() {
    let options = FitOptions {
        max_evals: 60,
        ..FitOptions::default()
    };
    let car = boxster_unpublished();
    let run = || {
        fit_report(
            &car,
            "transmission.drivetrain_loss,engine.inertia_kg_m2",
            "zero_to_100_kmh_s=6.0,braking_100_0_m=34",
            &options,
        )
    };
    let (a, b) = (run(), run());
    assert_eq!(a.fitted_toml, b.fitted_toml);
    assert_eq!(a.to_json(), b.to_json());

    let changed: Vec<&str> = a
        .fitted_toml
        .lines()
        .filter(|l| !BOXSTER.lines().any(|o| o == *l))
        .collect();
    // Two lines changed in place, their old comments kept.
    assert_eq!(changed.len(), 2, "{changed:#?}");
    let loss =
        "  # fitted by `gripline fit` to zero_to_100_kmh_s 6, braking_100_0_m 34, from 0.12 \
                (parameters.md §7: crank-to-wheel manual RWD 0.82-0.92, typical 0.88)";
    assert!(
        changed
            .iter()
            .any(|l| l.starts_with("drivetrain_loss = 0.") && l.ends_with(loss.trim_start())),
        "{changed:#?}"
    );
    let inertia =
        "  # fitted by `gripline fit` to zero_to_100_kmh_s 6, braking_100_0_m 34, from 0.2 \
                   ([E] class value: engine, flywheel and clutch (parameters.md))";
    assert!(
        changed
            .iter()
            .any(|l| l.starts_with("inertia_kg_m2 = 0.") && l.ends_with(inertia.trim_start())),
        "{changed:#?}"
    );
    for line in car.lines() {
        let kept = a.fitted_toml.lines().any(|l| l == line);
        assert!(
            kept || line.starts_with("drivetrain_loss = ") || line.starts_with("inertia_kg_m2 = "),
            "lost: {line}"
        );
    }
    let spec = load_car_str(&a.fitted_toml, "fitted.toml").expect("the fitted car loads");
    assert_eq!(
        f64::from(spec.drivetrain_loss()),
        a.parameters[0].fitted as f32 as f64
    );
    let names = ["zero_to_100_kmh_s", "braking_100_0_m"];
    let again = measure(&spec, 1.0 / 60.0, &names, &mut |_, _| {});
    for (f, v) in a.figures.iter().zip(again) {
        assert_eq!(f.after, v, "{}", f.name);
    }
}

/// On a car the model itself produced, every figure left out is predicted from the others.
#[test]
fn cross_validation_predicts_each_left_out_figure_of_a_self_consistent_car() {
    let truth = replace(
        BOXSTER,
        "drivetrain_loss = 0.12 ",
        "drivetrain_loss = 0.14 ",
    );
    let truth = replace(
        &truth,
        "drag_coefficient = 0.32 ",
        "drag_coefficient = 0.345 ",
    );
    let spec = load_car_str(&truth, "truth.toml").expect("valid");
    let names = ["zero_to_100_kmh_s", "quarter_mile_s", "top_speed_kmh"];
    let figures = measure(&spec, 1.0 / 60.0, &names, &mut |_, _| {});
    let targets = names
        .iter()
        .zip(&figures)
        .map(|(n, v)| format!("{n}={v}"))
        .collect::<Vec<_>>()
        .join(",");
    let options = FitOptions {
        cross_validate: true,
        ..FitOptions::default()
    };
    let r = fit_report(
        &boxster_unpublished(),
        "transmission.drivetrain_loss,aero.drag_coefficient",
        &targets,
        &options,
    );
    eprintln!("{}", r.table());
    assert_eq!(r.cross_validation.len(), 3);
    for c in &r.cross_validation {
        assert!(c.error_pct.abs() < 0.5, "{c:?}");
    }
}

/// docs/tuning.md lists every known parameter with the ranges the code uses.
#[test]
fn the_tuning_guide_lists_every_class_range_the_fitter_uses() {
    use gripline_cli::fit::{Range, KNOWN};
    let doc = include_str!("../../../docs/tuning.md");
    for k in KNOWN {
        let range = match k.class_range {
            Range::Absolute(lo, hi) => format!("{lo} to {hi}"),
            Range::Relative(lo, hi) => format!("{lo} to {hi} × the start"),
        };
        let row = format!(
            "| `{}` | {range} | {} to {} | {} |",
            k.path, k.limits.0, k.limits.1, k.basis
        );
        assert!(doc.contains(&row), "docs/tuning.md lacks the row\n{row}");
    }
}

/// Mass and drivetrain loss both set the power per kilogram, which is all 0–100 km/h and the
/// quarter mile see: the fit says the two trade off; with one figure for two parameters it
/// says neither is determined.
#[test]
fn parameters_the_figures_cannot_tell_apart_are_reported() {
    let car = boxster_unpublished();
    let options = FitOptions::default();
    let vary = "chassis.mass_kg,transmission.drivetrain_loss";
    let r = fit_report(
        &car,
        vary,
        "zero_to_100_kmh_s=6.3,quarter_mile_s=14.2",
        &options,
    );
    assert!(
        r.warnings.iter().any(|w| w.starts_with(
            "chassis.mass_kg and transmission.drivetrain_loss trade off against each other (correlation -"
        )),
        "{:?}",
        r.warnings
    );
    let r = fit_report(&car, vary, "zero_to_100_kmh_s=6.3", &options);
    for w in [
        "2 parameters for 1 figures",
        "chassis.mass_kg is not determined by these figures",
        "transmission.drivetrain_loss is not determined by these figures",
    ] {
        assert!(
            r.warnings.iter().any(|x| x.starts_with(w)),
            "{w}: {:?}",
            r.warnings
        );
    }
    assert!((r.figures[0].after - 6.3).abs() < 0.03, "{:?}", r.figures);
}

const MUSTANG: &str = include_str!("../../../cars/mustang-gt-2015.toml");

/// Issue 34's reproduction: the (ungoverned) Mustang with C_d 0.42 and a loss of 0.16 gives its
/// 0–60 mph, quarter mile and top speed; the original file, its published braking and skidpad
/// left in, is fitted to them over the drag and the loss. Neither parameter moves the braking or
/// the skidpad, so those two are left out of the fit and named; the fit recovers both values
/// within 1 % (it stopped at 0.410 and 0.1725, ±0.068 and ±0.091, when they swamped it).
#[test]
fn figures_no_parameter_moves_are_left_out_and_named() {
    let ungoverned = replace(
        MUSTANG,
        "top_speed_limit_kmh = 249.0   # [M] Ford: governed to 155 mph\n",
        "",
    );
    let truth = replace(
        &ungoverned,
        "drag_coefficient = 0.35 ",
        "drag_coefficient = 0.42 ",
    );
    let truth = replace(&truth, "drivetrain_loss = 0.12 ", "drivetrain_loss = 0.16 ");
    let spec = load_car_str(&truth, "truth.toml").expect("the changed car is valid");
    let names = ["zero_to_60_mph_s", "quarter_mile_s", "top_speed_kmh"];
    let figures = measure(&spec, 1.0 / 60.0, &names, &mut |_, _| {});
    let targets: Vec<(&'static str, f64)> = names.iter().copied().zip(figures).collect();
    let vary = parse_vary("aero.drag_coefficient,transmission.drivetrain_loss").expect("valid");
    let fitter = Fitter::new(&ungoverned, "mustang.toml", &vary, &targets).expect("a valid fit");
    assert_eq!(
        fitter.targets().len(),
        5,
        "the published braking and skidpad stay in"
    );
    let report = fitter.run(&FitOptions::default(), &mut |_, _| {});
    eprintln!("{}", report.table());
    assert_eq!(report.unmoved, vec!["braking_100_0_m", "skidpad_g"]);
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("braking_100_0_m, skidpad_g") && w.contains("left out")),
        "{:?}",
        report.warnings
    );
    assert!(report.table().contains("skidpad_g (not fitted)"));
    for (p, want) in report.parameters.iter().zip([0.42, 0.16]) {
        let err = (p.fitted - want) / want * 100.0;
        assert!(
            err.abs() < 1.0,
            "{}: fitted {} against {want} ({err:+.2} %)",
            p.path,
            p.fitted
        );
        assert!(
            p.uncertainty < 0.01 * want * 5.0,
            "{}: ±{} is not tight",
            p.path,
            p.uncertainty
        );
    }
    let json = report.to_json().to_string();
    assert!(
        json.contains(r#""unmoved_figures":["braking_100_0_m","skidpad_g"]"#),
        "{json}"
    );
}

//! The `gripline` command.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use gripline::{load_car_file, ValidCarSpec};
use gripline_cli::report::{cell as fmt, figure, json_number as num};
use gripline_cli::scenarios::{run, Outcome, Scenario};
use gripline_cli::{check, plot, validate};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Map, Value};

/// Car physics for games: check a car file, test it on the standard road tests, validate it
/// against the real car's published figures.
#[derive(Parser)]
#[command(name = "gripline", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a car file and print what it implies (loads, power, gear and drag-limited top speeds).
    Check {
        /// The car file (TOML).
        car: PathBuf,
        /// Print one JSON object instead of the text.
        #[arg(long)]
        json: bool,
    },
    /// Run scenarios in a headless Rapier world and print a results table.
    Test {
        /// The car file (TOML).
        car: PathBuf,
        /// Scenarios, comma-separated, or all: accel, top-speed, braking, skidpad, step-steer,
        /// slope-hold, bumps, kerb, washboard, launch, burnout, handbrake-turn,
        /// abs-brake-in-turn, split-mu, platform, flip, jump, coast, drift, lift-off-oversteer.
        #[arg(long, default_value = "all")]
        scenario: String,
        /// Time step (s).
        #[arg(long, default_value_t = 1.0 / 60.0, allow_negative_numbers = true)]
        dt: f32,
        /// Folder for each scenario's telemetry CSV and PNG plot.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Record the drive into this replay file (one scenario only): `gripline replay` drives
        /// it again and checks it ends bit for bit where it did.
        #[arg(long, value_name = "FILE")]
        record: Option<PathBuf>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Drive a replay file again (`gripline test --record`) and check that every run ends
    /// with the world's recorded checksum, bit for bit. Exits with 1 on a mismatch or a file
    /// changed by hand.
    Replay {
        /// The replay file.
        file: PathBuf,
        /// Print one JSON object instead of the text.
        #[arg(long)]
        json: bool,
    },
    /// Run the scenarios behind the car file's `[published]` figures and compare. Exits with 1
    /// when a figure is never reached (the car never got to 100 km/h, say) or, with
    /// `--fail-above`, when an error is larger than that: usable in CI.
    Validate {
        /// The car file (TOML).
        car: PathBuf,
        /// Time step (s).
        #[arg(long, default_value_t = 1.0 / 60.0, allow_negative_numbers = true)]
        dt: f32,
        /// Fail (exit 1) when any figure's error is larger than this many percent.
        #[arg(long, value_name = "PCT", allow_negative_numbers = true)]
        fail_above: Option<f64>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Find the values of uncertain parameters that make the car match its published figures
    /// (or design targets), and write the fitted car file.
    Fit {
        /// The car file (TOML).
        car: PathBuf,
        /// Parameters to vary, `PATH[=LO..HI]` comma-separated (`tyres.*.max_grip=0.9..1.3`);
        /// without bounds, the class range of docs/tuning.md. Default: chosen by the figures.
        #[arg(long, value_name = "PATH[=LO..HI],...", allow_hyphen_values = true)]
        vary: Vec<String>,
        /// Figures to match, `NAME=VALUE` comma-separated; they override or add to `[published]`.
        #[arg(long, value_name = "NAME=VALUE,...")]
        target: Vec<String>,
        /// Write the fitted car file here (comments and layout kept, fitted values marked); the
        /// input file itself only with --force.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Allow --out to overwrite the input car file.
        #[arg(long)]
        force: bool,
        /// Also fit leaving each figure out in turn, and report how well it is predicted.
        #[arg(long)]
        cross_validate: bool,
        /// Budget of the fit's minimiser, in simulated cars (the figures before and after and
        /// the uncertainties take 2 + 2 per varied parameter more; each cross-validation fit
        /// has the same budget). The output says when a fit stopped on it.
        #[arg(long, default_value_t = 300)]
        max_evals: usize,
        /// Time step (s).
        #[arg(long, default_value_t = 1.0 / 60.0, allow_negative_numbers = true)]
        dt: f32,
        /// Print one JSON object instead of the tables.
        #[arg(long)]
        json: bool,
    },
    /// Cost per car per step of gripline and of Rapier's DynamicRayCastVehicleController, side by side.
    Bench {
        /// Car counts, comma-separated.
        #[arg(long, default_value = "1,10,100,1000,10000")]
        cars: String,
        /// flat, heightfield, or both.
        #[arg(long, default_value = "both")]
        ground: String,
        /// driving, parked, mixed (one car in ten driving), traffic (three in ten), comma-separated,
        /// or all (the first three).
        #[arg(long, default_value = "all")]
        mix: String,
        /// Car file for gripline's cars (the Rapier cars copy its mass, size and wheel positions).
        #[arg(long, default_value = DEFAULT_BENCH_CAR)]
        car: PathBuf,
        /// Measured steps per repetition.
        #[arg(long, default_value_t = 60)]
        steps: usize,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Also draw the cost per car against the number of cars into this PNG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Run every scenario for a generated fleet of plausible cars (karts to 5 t vans) at 1/20,
    /// 1/30, 1/60 and 1/240 s and check the promises every car gets; prints a summary table.
    Sweep {
        /// How many cars (they cycle through the classes).
        #[arg(long, default_value_t = 300)]
        cars: usize,
        /// The fleet's seed: the same seed gives the same cars.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Scenarios, comma-separated, or all.
        #[arg(long, default_value = "all")]
        scenario: String,
        /// Write each generated car file into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object instead of the tables.
        #[arg(long)]
        json: bool,
    },
}

/// The bench's car unless `--car` says otherwise, relative to the repository's root.
const DEFAULT_BENCH_CAR: &str = "cars/mustang-gt-2015.toml";

/// A progress bar that appears only once a run has taken more than a second, and only on a terminal.
struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    enabled: bool,
}

impl Progress {
    fn new() -> Self {
        Self {
            bar: None,
            start: Instant::now(),
            enabled: std::io::stderr().is_terminal(),
        }
    }
    fn update(&mut self, label: &str, fraction: f32) {
        if !self.enabled || self.start.elapsed() < Duration::from_secs(1) {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let b = ProgressBar::new(1000);
            if let Ok(style) = ProgressStyle::with_template("{msg:>12} [{bar:40}] {percent:>3}%") {
                b.set_style(style.progress_chars("=> "));
            }
            b
        });
        bar.set_message(label.to_string());
        bar.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }
    fn done(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

fn load(path: &PathBuf) -> Result<ValidCarSpec, String> {
    load_car_file(path).map_err(|e| e.to_string())
}

fn check_dt(dt: f32) -> Result<f32, String> {
    if dt.is_finite() && dt > 0.0 && dt <= 0.1 {
        Ok(dt)
    } else {
        Err(format!("--dt: {dt} is not a time step in (0, 0.1] s"))
    }
}

fn cmd_replay(file: PathBuf, as_json: bool) -> Result<(), String> {
    use gripline_cli::{replay, scenarios};
    let text = std::fs::read_to_string(&file)
        .map_err(|e| format!("{}: cannot read the file: {e}", file.display()))?;
    let r = replay::from_json(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let spec = gripline::load_car_str(&r.car_file, &file.display().to_string())
        .map_err(|e| e.to_string())?;
    let steps: usize = r.tape.runs.iter().map(|t| t.inputs.len()).sum();
    let mut progress = Progress::new();
    let mut cb = |f: f32| progress.update(r.scenario.name(), f);
    let result = scenarios::run_replaying(r.scenario, &spec, r.dt, &r.tape, &mut cb);
    progress.done();
    let ok = result.is_ok();
    if as_json {
        let why = result.as_ref().err().cloned();
        println!(
            "{}",
            json!({"replay": {"car": spec.name(), "scenario": r.scenario.name(), "dt": num(f64::from(r.dt)),
                   "runs": r.tape.runs.len(), "steps": steps, "checksum_ok": ok, "mismatch": why}})
        );
    } else {
        println!(
            "{}: {} at dt {:.5} s, {} run(s), {steps} steps: {}",
            spec.name(),
            r.scenario.name(),
            r.dt,
            r.tape.runs.len(),
            match &result {
                Ok(_) => "every run ends where it did, bit for bit".to_string(),
                Err(e) => format!("MISMATCH: {e}"),
            }
        );
    }
    result
        .map(|_| ())
        .map_err(|e| format!("{}: the replay does not match: {e}", file.display()))
}

fn cmd_test(
    car: PathBuf,
    scenario: String,
    dt: f32,
    out: Option<PathBuf>,
    record: Option<PathBuf>,
    as_json: bool,
) -> Result<(), String> {
    let spec = load(&car)?;
    let dt = check_dt(dt)?;
    let list = scenario_list(&scenario)?;
    if let Some(file) = &record {
        let [one] = list[..] else {
            return Err(format!(
                "--record: records one scenario; --scenario gives {}",
                list.len()
            ));
        };
        let text = std::fs::read_to_string(&car)
            .map_err(|e| format!("{}: cannot read the file: {e}", car.display()))?;
        let (_, tape) = gripline_cli::scenarios::run_recording(one, &spec, dt, &mut |_| {});
        if tape.runs.is_empty() {
            return Err(format!(
                "--record: the {} scenario drives its worlds itself, not through the recorded runner",
                one.name()
            ));
        }
        std::fs::write(file, gripline_cli::replay::to_json(&text, one, dt, &tape))
            .map_err(|e| format!("{}: cannot write: {e}", file.display()))?;
    }
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
    }
    let mut progress = Progress::new();
    let mut outcomes: Vec<Outcome> = Vec::new();
    for s in list {
        let mut cb = |f: f32| progress.update(s.name(), f);
        let o = run(s, &spec, dt, &mut cb);
        if let Some(dir) = &out {
            let csv = dir.join(format!("{}.csv", s.name()));
            plot::write_csv(&o, &csv).map_err(|e| format!("{}: {e}", csv.display()))?;
            let png = dir.join(format!("{}.png", s.name()));
            plot::write_png(&o, spec.name(), &png)
                .map_err(|e| format!("{}: {e}", png.display()))?;
        }
        outcomes.push(o);
    }
    progress.done();
    if as_json {
        let mut scenarios = Map::new();
        for o in &outcomes {
            let mut m = Map::new();
            // A metric measured at each dial value (`name_0_0` … `name_1_0`) also comes as one
            // array under `name`, in the dial's order.
            let mut series: Vec<(&str, Vec<Value>)> = Vec::new();
            for (k, v) in &o.metrics {
                m.insert((*k).to_string(), num(*v));
                if let Some(name) = dial_series(k) {
                    match series.iter_mut().find(|s| s.0 == name) {
                        Some(s) => s.1.push(num(*v)),
                        None => series.push((name, vec![num(*v)])),
                    }
                }
            }
            for (name, values) in series {
                m.entry(name.to_string()).or_insert(Value::Array(values));
            }
            m.insert(
                "status".to_string(),
                json!({"on_course": o.status.on_course, "on_wheels": o.status.on_wheels,
                       "upright": o.status.upright, "what_happened": o.status.words()}),
            );
            scenarios.insert(o.scenario.name().to_string(), Value::Object(m));
        }
        let v = json!({"car": spec.name(), "dt": num(f64::from(dt)), "scenarios": scenarios, "warnings": check::warnings_json(&spec)});
        println!("{v}");
    } else {
        println!("{} (dt = {:.5} s)", spec.name(), dt);
        println!("| scenario | metric | value |");
        println!("|---|---|---|");
        for o in &outcomes {
            for (k, v) in &o.metrics {
                println!("| {} | {} | {} |", o.scenario.name(), k, fmt(*v));
            }
            println!("| {} | status | {} |", o.scenario.name(), o.status.words());
        }
        if outcomes
            .iter()
            .any(|o| o.metrics.iter().any(|(_, v)| !v.is_finite()))
        {
            println!("- : not measured, the car never got there (a speed never reached, say)");
        }
        if let Some(dir) = &out {
            println!("telemetry and plots in {}", dir.display());
        }
        print!("{}", check::warning_lines(&spec));
    }
    Ok(())
}

/// The series name of a metric measured at a dial value: `max_body_slip_deg` for
/// `max_body_slip_deg_0_3`.
fn dial_series(key: &str) -> Option<&str> {
    let b = key.as_bytes();
    let n = b.len();
    (n > 4
        && b[n - 4] == b'_'
        && b[n - 3].is_ascii_digit()
        && b[n - 2] == b'_'
        && b[n - 1].is_ascii_digit())
    .then(|| &key[..n - 4])
}

/// `--scenario`: `all` or a comma-separated list, each once, in the order given.
fn scenario_list(scenario: &str) -> Result<Vec<Scenario>, String> {
    if scenario == "all" {
        return Ok(Scenario::ALL.to_vec());
    }
    let mut list = Vec::new();
    for name in scenario.split(',').map(str::trim) {
        let s = Scenario::from_name(name).ok_or_else(|| {
            format!(
                "--scenario: unknown scenario `{name}`; expected all or a comma-separated list of {}",
                Scenario::ALL.map(|s| s.name()).join(", ")
            )
        })?;
        if !list.contains(&s) {
            list.push(s);
        }
    }
    Ok(list)
}

fn cmd_sweep(
    cars: usize,
    seed: u64,
    scenario: String,
    out: Option<PathBuf>,
    as_json: bool,
) -> Result<(), String> {
    use gripline_cli::{fleet, sweep};
    if cars == 0 {
        return Err("--cars: 0 cars; give at least 1".into());
    }
    let list = scenario_list(&scenario)?;
    let fleet = fleet::generate(seed, cars);
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("--out {}: cannot create: {e}", dir.display()))?;
        for c in &fleet {
            let file = dir.join(format!("{}.toml", c.name.replace([' ', '(', ')'], "-")));
            std::fs::write(&file, &c.toml)
                .map_err(|e| format!("{}: cannot write: {e}", file.display()))?;
        }
    }
    let mut progress = Progress::new();
    let mut runs = Vec::with_capacity(fleet.len());
    for (i, car) in fleet.iter().enumerate() {
        progress.update(&car.name, i as f32 / fleet.len() as f32);
        runs.push(sweep::run_car(car, &list)?);
    }
    progress.done();
    let broken: usize = runs.iter().map(|r| r.failures.len()).sum();
    if as_json {
        let v: Vec<Value> = runs
            .iter()
            .flat_map(|r| &r.failures)
            .map(|f| json!({"car": f.car, "promise": f.promise, "detail": f.detail}))
            .collect();
        let checked: Vec<Value> = sweep::PROMISES
            .iter()
            .enumerate()
            .map(|(k, p)| json!({"promise": p, "checked": runs.iter().map(|r| r.checked[k]).sum::<usize>()}))
            .collect();
        println!(
            "{}",
            json!({"seed": seed, "cars": cars, "time_steps_s": sweep::DTS, "checked": checked, "failures": v})
        );
    } else {
        println!(
            "{cars} generated cars (seed {seed}), {} scenarios each at 1/20, 1/30, 1/60 and 1/240 s",
            list.len()
        );
        print!("{}", sweep::summary(&runs));
    }
    if broken > 0 {
        return Err(format!("{broken} broken promise(s)"));
    }
    Ok(())
}

fn cmd_validate(
    car: PathBuf,
    dt: f32,
    fail_above: Option<f64>,
    as_json: bool,
) -> Result<(), String> {
    let spec = load(&car)?;
    let dt = check_dt(dt)?;
    if let Some(p) = fail_above {
        if !(p.is_finite() && p >= 0.0) {
            return Err(format!("--fail-above: {p} is not a percentage (0 or more)"));
        }
    }
    if spec.published().is_none() {
        return Err(format!(
            "{}: has no [published] table to validate against",
            car.display()
        ));
    }
    let mut progress = Progress::new();
    let rows = validate::validate(&spec, dt, &mut |name, f| progress.update(name, f));
    progress.done();
    if as_json {
        let metrics: Vec<Value> = rows
            .iter()
            .map(|r| {
                json!({"name": r.name, "simulated": num(r.simulated), "published": num(r.published), "error_pct": num(r.error_pct)})
            })
            .collect();
        println!(
            "{}",
            json!({"car": spec.name(), "metrics": metrics, "warnings": check::warnings_json(&spec)})
        );
    } else {
        println!("{}", spec.name());
        println!("| figure | simulated | published | error |");
        println!("|---|---|---|---|");
        for r in &rows {
            let error = if r.error_pct.is_finite() {
                format!("{:+.1} %", r.error_pct)
            } else {
                "-".to_string()
            };
            println!(
                "| {} | {} | {} | {error} |",
                r.name,
                figure(r.simulated),
                figure(r.published)
            );
        }
        if rows.iter().any(|r| !r.simulated.is_finite()) {
            println!("- : the car never reached it in the scenario (see `gripline test`)");
        }
        print!("{}", check::warning_lines(&spec));
    }
    let never: Vec<&str> = rows
        .iter()
        .filter(|r| !r.simulated.is_finite())
        .map(|r| r.name)
        .collect();
    if !never.is_empty() {
        return Err(format!("never reached: {}", never.join(", ")));
    }
    if let Some(limit) = fail_above {
        let over: Vec<String> = rows
            .iter()
            .filter(|r| r.error_pct.abs() > limit)
            .map(|r| format!("{} {:+.1} %", r.name, r.error_pct))
            .collect();
        if !over.is_empty() {
            return Err(format!("over {limit} %: {}", over.join(", ")));
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn cmd_fit(
    car: PathBuf,
    vary: Vec<String>,
    target: Vec<String>,
    (out, force): (Option<PathBuf>, bool),
    cross_validate: bool,
    max_evals: usize,
    dt: f32,
    as_json: bool,
) -> Result<(), String> {
    use gripline_cli::fit::{parse_targets, parse_vary, FitOptions, Fitter};
    let dt = check_dt(dt)?;
    if max_evals == 0 {
        return Err("--max-evals: must be at least 1".into());
    }
    let text = std::fs::read_to_string(&car)
        .map_err(|e| format!("{}: cannot read the car file: {e}", car.display()))?;
    if let (Some(path), false) = (&out, force) {
        let same = match (std::fs::canonicalize(path), std::fs::canonicalize(&car)) {
            (Ok(a), Ok(b)) => a == b,
            _ => path == &car,
        };
        if same {
            return Err(format!(
                "--out: {} is the input car file; pass --force to overwrite it, or write elsewhere",
                path.display()
            ));
        }
    }
    let vary = parse_vary(&vary.join(",")).map_err(|e| e.to_string())?;
    let targets = parse_targets(&target.join(",")).map_err(|e| e.to_string())?;
    let file = car.display().to_string();
    let fitter = Fitter::new(&text, &file, &vary, &targets).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut progress = Progress::new();
    let options = FitOptions {
        dt,
        max_evals,
        cross_validate,
    };
    let report = fitter.run(&options, &mut |label, f| progress.update(label, f));
    progress.done();
    if let Some(path) = &out {
        std::fs::write(path, &report.fitted_toml)
            .map_err(|e| format!("{}: cannot write the fitted car file: {e}", path.display()))?;
    }
    if as_json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.table());
        println!(
            "\n{} cars simulated in {:.1} s",
            report.evaluations,
            start.elapsed().as_secs_f64()
        );
        match &out {
            Some(path) => println!("fitted car written to {}", path.display()),
            None => println!("(--out FILE writes the fitted car file)"),
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn cmd_bench(
    cars: String,
    ground: String,
    mix: String,
    car: PathBuf,
    steps: usize,
    reps: usize,
    as_json: bool,
    plot_path: Option<PathBuf>,
) -> Result<(), String> {
    use gripline_cli::bench::{row, Ground, Mix};
    let spec = load(&car).map_err(|e| {
        if car == std::path::Path::new(DEFAULT_BENCH_CAR) && !car.exists() {
            format!("{e} (the default --car, relative to the repository's root: run from there or pass --car FILE)")
        } else {
            e
        }
    })?;
    let counts: Vec<usize> = cars
        .split(',')
        .map(|c| {
            c.trim()
                .parse::<usize>()
                .ok()
                .filter(|&n| n > 0 && n <= 100_000)
        })
        .collect::<Option<_>>()
        .ok_or_else(|| {
            format!("--cars: `{cars}` is not a comma-separated list of car counts (1..=100000)")
        })?;
    let grounds = match ground.as_str() {
        "flat" => vec![Ground::Flat],
        "heightfield" => vec![Ground::Heightfield],
        "both" => vec![Ground::Flat, Ground::Heightfield],
        g => {
            return Err(format!(
                "--ground: unknown ground `{g}`; expected flat, heightfield or both"
            ))
        }
    };
    let mixes: Vec<Mix> = if mix == "all" {
        vec![Mix::Driving, Mix::Parked, Mix::Mixed]
    } else {
        mix.split(',')
            .map(|m| match m.trim() {
                "driving" => Ok(Mix::Driving),
                "parked" => Ok(Mix::Parked),
                "mixed" => Ok(Mix::Mixed),
                "traffic" => Ok(Mix::Traffic),
                other => Err(format!(
                    "--mix: unknown mix `{other}`; expected driving, parked, mixed, traffic or all"
                )),
            })
            .collect::<Result<_, _>>()?
    };
    if steps == 0 || reps == 0 {
        return Err("--steps and --reps must be at least 1".into());
    }
    // Before minutes of measuring: can the plot be written at all?
    if let Some(path) = &plot_path {
        std::fs::File::create(path)
            .map_err(|e| format!("{}: cannot write the plot: {e}", path.display()))?;
    }
    let mut rows = Vec::new();
    let mut progress = Progress::new();
    let total = (mixes.len() * grounds.len() * counts.len()) as f32;
    for &m in &mixes {
        for g in &grounds {
            for &n in &counts {
                progress.update("bench", rows.len() as f32 / total);
                rows.push(row(&spec, *g, m, n, steps, reps));
            }
        }
    }
    progress.done();
    if let Some(path) = &plot_path {
        let title = format!(
            "{}: cost per car per step, {} ({} threads)",
            spec.name(),
            gripline_cli::bench::machine(),
            std::thread::available_parallelism().map_or(1, |n| n.get())
        );
        plot::write_bench_png(&rows, &title, path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if as_json {
        let v: Vec<Value> = rows
            .iter()
            .map(|r| json!({"mix": r.mix.name(), "ground": r.ground.name(), "cars": r.cars, "core_ns": num(r.core_ns), "full_ns": num(r.full_ns),
                "full_min_ns": num(r.full_spread.0), "full_max_ns": num(r.full_spread.1),
                "full_query_reuse_ns": num(r.full_reuse_ns), "full_parallel_ns": r.full_parallel_ns.map_or(Value::Null, num),
                "threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
                "car_updates_ms_per_frame": num(r.full_parallel_ns.unwrap_or(r.full_ns) * r.cars as f64 / 1e6),
                "rapier_controller_ns": num(r.rapier_controller_ns), "rapier_controller_min_ns": num(r.rapier_spread.0),
                "rapier_controller_max_ns": num(r.rapier_spread.1),
                "rapier_world_ns": num(r.rapier_world_ns), "ratio": num(r.ratio)}))
            .collect();
        println!("{}", json!({"rows": v}));
    } else {
        println!(
            "ns per car per step, median of {reps} x {steps} steps (spread min-max), {}, on {}",
            spec.name(),
            gripline_cli::bench::machine()
        );
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let par = rows.iter().any(|r| r.full_parallel_ns.is_some());
        let par_head = if par {
            format!(" gripline full, parallel ({threads} threads) |")
        } else {
            String::new()
        };
        println!("| mix | ground | cars | gripline core | gripline full | full, query reuse {} |{par_head} Rapier controller | Rapier world step | full / controller |", gripline_cli::bench::REUSE_STEPS);
        println!(
            "|---|---|---|---|---|---|{}---|---|---|",
            if par { "---|" } else { "" }
        );
        for r in &rows {
            let par_cell = r
                .full_parallel_ns
                .map_or(String::new(), |p| format!(" {p:.0} |"));
            println!(
                "| {} | {} | {} | {:.0} | {:.0} ({:.0}-{:.0}) | {:.0} |{par_cell} {:.0} ({:.0}-{:.0}) | {:.0} | {:.2} |",
                r.mix.name(),
                r.ground.name(),
                r.cars,
                r.core_ns,
                r.full_ns,
                r.full_spread.0,
                r.full_spread.1,
                r.full_reuse_ns,
                r.rapier_controller_ns,
                r.rapier_spread.0,
                r.rapier_spread.1,
                r.rapier_world_ns,
                r.ratio
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { car, json } => load(&car).map(|spec| {
            if json {
                println!("{}", check::to_json(&spec));
            } else {
                print!("{}", check::report(&spec));
            }
        }),
        Command::Test {
            car,
            scenario,
            dt,
            out,
            record,
            json,
        } => cmd_test(car, scenario, dt, out, record, json),
        Command::Replay { file, json } => cmd_replay(file, json),
        Command::Validate {
            car,
            dt,
            fail_above,
            json,
        } => cmd_validate(car, dt, fail_above, json),
        Command::Fit {
            car,
            vary,
            target,
            out,
            force,
            cross_validate,
            max_evals,
            dt,
            json,
        } => cmd_fit(
            car,
            vary,
            target,
            (out, force),
            cross_validate,
            max_evals,
            dt,
            json,
        ),
        Command::Sweep {
            cars,
            seed,
            scenario,
            out,
            json,
        } => cmd_sweep(cars, seed, scenario, out, json),
        Command::Bench {
            cars,
            ground,
            mix,
            car,
            steps,
            reps,
            json,
            plot,
        } => cmd_bench(cars, ground, mix, car, steps, reps, json, plot),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

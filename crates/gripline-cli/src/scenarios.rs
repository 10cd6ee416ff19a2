//! The standard road tests, each in its own headless Rapier world with a scripted driver.
//! How each figure is measured is documented on its [`Scenario`] variant and in `docs/tuning.md`.

use glam::{Quat, Vec3};
use gripline::{engine::rpm, DriverInput, Selector, ValidCarSpec};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, World};

/// Standard gravity used to express accelerations in g.
const G: f32 = gripline::STANDARD_GRAVITY;
/// 100 km/h in m/s.
const V100: f32 = 100.0 / 3.6;
/// 60 mph in m/s.
const V60MPH: f32 = 60.0 * 0.44704;
/// One foot (m): the US magazines' rollout.
const ROLLOUT: f32 = 0.3048;
/// A quarter mile (m).
const QUARTER_MILE: f32 = 402.336;
/// The 200 ft skidpad's radius (m).
pub const SKIDPAD_RADIUS: f32 = 30.5;

/// One of the standard tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// Full throttle from standstill in Drive, straight, the driver feathering the throttle as a
    /// test driver does when the driven wheels spin past twice the tyre's peak slip (with
    /// traction control the car does it). `zero_to_100_kmh_s` is timed from the first step with
    /// throttle; `zero_to_60_mph_s` and `quarter_mile_s` start after the first
    /// foot of travel (the US magazines' 1-ft rollout). Ends at the quarter mile.
    Accel,
    /// Full throttle on a 14 km straight until the speed gains less than 0.2 km/h in 10 s.
    TopSpeed,
    /// From 100 km/h on level ground, full brake pedal, no steering, until standstill.
    Braking,
    /// A 200 ft skidpad (30.5 m radius), turning left: a pure-pursuit driver holds the circle
    /// while a speed controller raises the target lateral acceleration by 0.02 g/s, until the car
    /// runs 1.5 m wide. `skidpad_g` is the best 2 s mean of v²/(R·g) with the car within 0.5 m of
    /// the circle.
    Skidpad,
    /// At 80 km/h, a step of steering to 1.5° of road-wheel angle: steady yaw rate, time to 90 %
    /// and overshoot of the yaw-rate response.
    StepSteer,
    /// Parked facing uphill on a 30 % grade with the handbrake, engine idling: creep over 60 s.
    SlopeHold,
    /// At 50 km/h over eight symmetric 8 cm bumps square on, the driver holding the line (roll,
    /// lateral drift and the wheels' time on the ground there), then off a 0.8 m ramp: flight and
    /// recovery. `upright` is 1 if the car ends on its four wheels, upright, on the test ground.
    Bumps,
    /// A 10 cm kerb under the left wheels at 20 km/h, square and at 45° (roll, the largest
    /// sideways speed), then a 15 cm deep pothole under the left wheels at 50 km/h driven
    /// straight with no steering (how far off its line it goes).
    Kerb,
    /// 200 m of washboard gravel (3 cm ripples every 0.5 m) at 80 km/h: the body's heave (RMS
    /// vertical speed) in its second and last quarters, and how far off the line it goes.
    Washboard,
    /// Full throttle from standstill with no feathering, traction control off and then on (on
    /// even for a car without it): the driven wheels' peak slip ratio in the first 3 s of each,
    /// and 0–100 km/h with it on and off.
    Launch,
    /// A line-lock burnout: the brake pedal on the front axle only, full throttle, assists off,
    /// 3 s: the driven wheels' surface speed ω·r at the end and how far the car moved.
    Burnout,
    /// At 60 km/h, full left lock, handbrake and clutch in, assists off, 2 s: the yaw change,
    /// the peak body slip angle (the angle between heading and travel) and the speed when the
    /// car has turned 90°.
    HandbrakeTurn,
    /// Full braking from 100 km/h while steering along a 60 m radius (pure pursuit), with and
    /// without ABS (stability control off): stopping distance and the largest distance from the
    /// circle.
    AbsBrakeInTurn,
    /// 0–50 km/h with the left wheels on ice (μ 0.1) and the right on asphalt, assists off, the
    /// driver feathering the throttle to hold the driven wheels at the asphalt's peak slip and
    /// holding a straight line (lifting while the car yaws); 60 s at most; `max_off_line_m` is
    /// the farthest any of the three runs strayed sideways: once with open differentials, once with
    /// limited-slip ones (the car's own if it has them, else preload 50 N·m, lock 0.4) and once
    /// with locked ones.
    SplitMu,
    /// Parked with the handbrake on a 12 × 12 m kinematic platform that starts moving (its
    /// speed eased from 0 in 1 s) along the car at 0.1, 0.3 and 1 m/s, then on one turning at
    /// 10°/s with the car 2 m off its axis, 10 s each: `relative_drift_m` is the farthest the
    /// car's centre of gravity moved relative to the platform in any of the four.
    Platform,
    /// Self-righting (the arcade dial at 1): the car laid on its side (90° of roll) and on its
    /// roof (180°) on flat ground, 8 s each: `upright_s_from_90` and `upright_s_from_180`, the
    /// time until it is within 5° of upright on four wheels (`-` if never), and the largest
    /// distance its centre moved in one step.
    Flip,
    /// Air control: the car leaves a 2 m ledge at 15 m/s pitched 20° nose down, once with the
    /// dial at 1 and once at 0: the pitch when the first wheel touches (`landing_pitch_deg_on`,
    /// `_off`), the time from it to all four (`four_wheels_s_on`) and whether the car without
    /// air control ended upright (`upright_off`; the status is the run with it).
    Jump,
    /// Every arcade assist at its maximum (dial 1), no input, coasting in neutral from 100 km/h
    /// on flat ground for 10 s: `max_energy_rise_j`, the largest rise of the body's energy
    /// (kinetic, rotational and potential) in one step, which no assist may make positive.
    Coast,
    /// Drift assist (the arcade dial at 1, the car's other assists off): from 50 km/h, a second
    /// of full lock and the handbrake throws the car sideways, then no steering and a steady
    /// throttle for 6 s, once with the assist and once without: `target_deg`, `held_s` and
    /// `held_s_off` (seconds from the third on with the body slip within ±5° of the target),
    /// `max_deviation_deg` and `lost_after_s_off`.
    Drift,
    /// Stability (issue 33): at 80 km/h, one second of full lock, then the throttle off and the
    /// wheel straight, the car's own assists off, at the arcade dial 0, 0.1, …, 1:
    /// `max_body_slip_deg_D_D` and `recover_s_D_D` for each dial value D.D (back within 2° with
    /// the yaw rate under 0.1 rad/s; `-` if never), `spun_at_0` and `spun_at_1` (the body slip
    /// past 90°).
    LiftOffOversteer,
}

impl Scenario {
    /// Every scenario, in report order.
    pub const ALL: [Scenario; 20] = [
        Scenario::Accel,
        Scenario::TopSpeed,
        Scenario::Braking,
        Scenario::Skidpad,
        Scenario::StepSteer,
        Scenario::SlopeHold,
        Scenario::Bumps,
        Scenario::Kerb,
        Scenario::Washboard,
        Scenario::Launch,
        Scenario::Burnout,
        Scenario::HandbrakeTurn,
        Scenario::AbsBrakeInTurn,
        Scenario::SplitMu,
        Scenario::Platform,
        Scenario::Flip,
        Scenario::Jump,
        Scenario::Coast,
        Scenario::Drift,
        Scenario::LiftOffOversteer,
    ];
    /// Command-line name (`top-speed`).
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Accel => "accel",
            Scenario::TopSpeed => "top-speed",
            Scenario::Braking => "braking",
            Scenario::Skidpad => "skidpad",
            Scenario::StepSteer => "step-steer",
            Scenario::SlopeHold => "slope-hold",
            Scenario::Bumps => "bumps",
            Scenario::Kerb => "kerb",
            Scenario::Washboard => "washboard",
            Scenario::Launch => "launch",
            Scenario::Burnout => "burnout",
            Scenario::HandbrakeTurn => "handbrake-turn",
            Scenario::AbsBrakeInTurn => "abs-brake-in-turn",
            Scenario::SplitMu => "split-mu",
            Scenario::Platform => "platform",
            Scenario::Flip => "flip",
            Scenario::Jump => "jump",
            Scenario::Coast => "coast",
            Scenario::Drift => "drift",
            Scenario::LiftOffOversteer => "lift-off-oversteer",
        }
    }
    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Scenario> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name || s.name().replace('-', "_") == name)
    }
}

/// One telemetry sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time since the scenario started (s).
    pub t: f32,
    /// Forward speed (km/h).
    pub speed_kmh: f32,
    /// Engine speed (rpm).
    pub rpm: f32,
    /// Gear (−1 reverse, 0 neutral).
    pub gear: i32,
    /// Throttle 0..1.
    pub throttle: f32,
    /// Brake 0..1.
    pub brake: f32,
    /// Steering −1..1 (positive left).
    pub steer: f32,
    /// Lateral acceleration from the tyres (g, positive left).
    pub lat_g: f32,
    /// Longitudinal acceleration from tyres and drag (g, positive forward).
    pub long_g: f32,
    /// Yaw rate (rad/s, positive left).
    pub yaw_rate: f32,
    /// Heading (°, positive left, 0 facing −Z; unwrapped, so a turn past 180° reads 200°).
    pub yaw_deg: f32,
    /// Body slip: the angle from the heading to the velocity over the ground (°, positive
    /// when the car slides to its right, the tail out to the left; 0 below 0.5 m/s).
    pub body_slip_deg: f32,
    /// Pitch (°, nose up positive).
    pub pitch_deg: f32,
    /// Roll (°, positive when the right side is higher).
    pub roll_deg: f32,
    /// Position x (m).
    pub x: f32,
    /// Position y (m).
    pub y: f32,
    /// Position z (m).
    pub z: f32,
    /// Suspension compression from rest per wheel (mm).
    pub compression_mm: [f32; 4],
    /// Wheel loads (N).
    pub load_n: [f32; 4],
    /// Slip ratio per wheel.
    pub slip_ratio: [f32; 4],
    /// Wheel spin per wheel (rad/s).
    pub spin_rad_s: [f32; 4],
    /// Wheels on the ground.
    pub grounded: u8,
}

/// What a scenario measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The scenario.
    pub scenario: Scenario,
    /// Named figures, in order.
    pub metrics: Vec<(&'static str, f64)>,
    /// The telemetry log.
    pub samples: Vec<Sample>,
    /// Spans of the log to mark on its plot: (from s, to s, what), e.g. the bumps and the ramp.
    pub marks: Vec<(f32, f32, &'static str)>,
    /// Whether the car stayed on the course, on its wheels and upright, and what happened if not.
    pub status: Status,
}

/// How a scenario's car ended: every scenario reports it beside its figures, so a car that slid
/// off a slope or rolled over is never reported as a bare distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The car never left the ground the scenario built (horizontally, or by falling below it).
    pub on_course: bool,
    /// All four wheels on the ground at the end.
    pub on_wheels: bool,
    /// The body's up axis within 25° of the vertical at the end, and never upside down.
    pub upright: bool,
    /// What went wrong, in words (`None`: nothing did).
    pub note: Option<String>,
}

impl Default for Status {
    fn default() -> Self {
        Self {
            on_course: true,
            on_wheels: true,
            upright: true,
            note: None,
        }
    }
}

impl Status {
    /// Nothing went wrong.
    pub fn ok(&self) -> bool {
        self.on_course && self.on_wheels && self.upright && self.note.is_none()
    }
    /// Both runs' verdicts: each flag holds only if it held in both, the notes are joined.
    pub fn merge(self, other: Status) -> Status {
        Status {
            on_course: self.on_course && other.on_course,
            on_wheels: self.on_wheels && other.on_wheels,
            upright: self.upright && other.upright,
            note: match (self.note, other.note) {
                (Some(a), Some(b)) if a == b => Some(a),
                (Some(a), Some(b)) => Some(format!("{a}; {b}")),
                (a, b) => a.or(b),
            },
        }
    }
    /// Adds a note (keeping any earlier one).
    pub fn with_note(mut self, note: String) -> Status {
        self.note = Some(match self.note {
            Some(a) => format!("{a}; {note}"),
            None => note,
        });
        self
    }
    /// `ok`, or what happened.
    pub fn words(&self) -> String {
        if self.ok() {
            "ok".to_string()
        } else {
            let mut parts = Vec::new();
            if let Some(n) = &self.note {
                parts.push(n.clone());
            }
            if !self.on_course && !self.note.as_deref().unwrap_or("").contains("course") {
                parts.push("left the course".to_string());
            }
            if !self.upright && !self.note.as_deref().unwrap_or("").contains("upright") {
                parts.push("not upright at the end".to_string());
            }
            if !self.on_wheels && !self.note.as_deref().unwrap_or("").contains("wheels") {
                parts.push("not on its four wheels at the end".to_string());
            }
            parts.join("; ")
        }
    }
}

impl Outcome {
    /// A metric by name.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }
}

/// A scenario's drive, for a replay: per run of the scenario (most have one; `launch`,
/// `abs-brake-in-turn`, `split-mu` and `platform` have several), the car's state as the run
/// started ([`gripline::Car::save`]), the driver's input at every step, and the world's
/// checksum when the run ended ([`World::checksum`]). [`run_recording`] makes one;
/// [`run_replaying`] drives the scenario with it and checks every run ends where it did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tape {
    /// The runs, in order.
    pub runs: Vec<TapeRun>,
}

/// One run of a [`Tape`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TapeRun {
    /// The car's state as the run started (its snapshot bytes).
    pub start: Vec<u8>,
    /// The input of every step.
    pub inputs: Vec<DriverInput>,
    /// The world's checksum at the run's end.
    pub checksum: u64,
}

/// What the runs of the scenario being run do with a tape.
enum TapeMode {
    Record(Tape),
    Play {
        tape: Tape,
        run: usize,
        step: usize,
        /// Checksums found at each run's end.
        found: Vec<u64>,
        error: Option<String>,
    },
}

thread_local! {
    /// The tape of the scenario running on this thread, if it records or plays one (a scenario
    /// runs on one thread, and its runs one after another).
    static TAPE: std::cell::RefCell<Option<TapeMode>> = const { std::cell::RefCell::new(None) };
}

/// [`run`], recording its tape.
pub fn run_recording(
    scenario: Scenario,
    spec: &ValidCarSpec,
    dt: f32,
    progress: &mut dyn FnMut(f32),
) -> (Outcome, Tape) {
    TAPE.with(|t| *t.borrow_mut() = Some(TapeMode::Record(Tape::default())));
    let outcome = run(scenario, spec, dt, progress);
    let tape = match TAPE.with(|t| t.borrow_mut().take()) {
        Some(TapeMode::Record(tape)) => tape,
        _ => Tape::default(),
    };
    (outcome, tape)
}

/// [`run`] with the driver's inputs taken from `tape`, checking that each run starts from the
/// state it recorded and ends with the checksum it recorded: the checksums found, or what
/// differed (the first difference).
pub fn run_replaying(
    scenario: Scenario,
    spec: &ValidCarSpec,
    dt: f32,
    tape: &Tape,
    progress: &mut dyn FnMut(f32),
) -> Result<(Outcome, Vec<u64>), String> {
    TAPE.with(|t| {
        *t.borrow_mut() = Some(TapeMode::Play {
            tape: tape.clone(),
            run: 0,
            step: 0,
            found: Vec::new(),
            error: None,
        })
    });
    let outcome = run(scenario, spec, dt, progress);
    match TAPE.with(|t| t.borrow_mut().take()) {
        Some(TapeMode::Play { error: Some(e), .. }) => Err(e),
        Some(TapeMode::Play { run, found, .. }) if run == tape.runs.len() => Ok((outcome, found)),
        Some(TapeMode::Play { run, .. }) => Err(format!(
            "the scenario drove {run} run(s), the replay holds {}",
            tape.runs.len()
        )),
        _ => Err("no tape was played".into()),
    }
}

/// The tape, at the start of a run: records the car's state, or checks it.
fn tape_start(world: &World, car: CarId) {
    TAPE.with(|t| match t.borrow_mut().as_mut() {
        Some(TapeMode::Record(tape)) => tape.runs.push(TapeRun {
            start: world.car(car).runtime().car().save(),
            ..TapeRun::default()
        }),
        Some(TapeMode::Play {
            tape,
            run,
            step,
            error,
            ..
        }) => {
            *step = 0;
            let now = world.car(car).runtime().car().save();
            match tape.runs.get(*run) {
                None if error.is_none() => {
                    *error = Some(format!(
                        "the replay holds {} run(s), the scenario drives more",
                        tape.runs.len()
                    ))
                }
                Some(r) if r.start != now && error.is_none() => {
                    *error = Some(format!(
                    "run {}: the car does not start where the replay's did (another build or car?)",
                    *run + 1
                ))
                }
                _ => {}
            }
        }
        None => {}
    });
}

/// The tape, at a step: records the input, or gives the recorded one.
fn tape_input(input: DriverInput) -> DriverInput {
    TAPE.with(|t| match t.borrow_mut().as_mut() {
        Some(TapeMode::Record(tape)) => {
            if let Some(r) = tape.runs.last_mut() {
                r.inputs.push(input);
            }
            input
        }
        Some(TapeMode::Play {
            tape,
            run,
            step,
            error,
            ..
        }) => {
            let recorded = tape
                .runs
                .get(*run)
                .and_then(|r| r.inputs.get(*step))
                .copied();
            *step += 1;
            match recorded {
                Some(i) => i,
                None => {
                    if error.is_none() {
                        *error = Some(format!(
                            "run {}: the scenario drove past the replay's last step ({})",
                            *run + 1,
                            *step - 1
                        ));
                    }
                    input
                }
            }
        }
        None => input,
    })
}

/// The tape, at a run's end: records the world's checksum, or checks it.
fn tape_end(world: &World) {
    TAPE.with(|t| match t.borrow_mut().as_mut() {
        Some(TapeMode::Record(tape)) => {
            if let Some(r) = tape.runs.last_mut() {
                r.checksum = world.checksum();
            }
        }
        Some(TapeMode::Play {
            tape,
            run,
            step,
            found,
            error,
        }) => {
            let sum = world.checksum();
            found.push(sum);
            if let Some(r) = tape.runs.get(*run) {
                if error.is_none() && *step != r.inputs.len() {
                    *error = Some(format!(
                        "run {}: the scenario ended after {} of the replay's {} steps",
                        *run + 1,
                        *step,
                        r.inputs.len()
                    ));
                } else if error.is_none() && sum != r.checksum {
                    *error = Some(format!(
                        "run {}: checksum {sum:016x} at the end, the replay recorded {:016x}",
                        *run + 1,
                        r.checksum
                    ));
                }
            }
            *run += 1;
        }
        None => {}
    });
}

/// A scripted run: a world, one car, a clock and a log.
struct Run<'a> {
    world: World,
    car: CarId,
    dt: f32,
    t: f32,
    samples: Vec<Sample>,
    last_sample: f32,
    progress: &'a mut dyn FnMut(f32),
    span: f32,
    /// The ground the scenario built: the box around its fixed colliders (lowest, highest).
    course: Option<(Vec3, Vec3)>,
    /// When and where the car first left it.
    left_at: Option<(f32, Vec3)>,
    /// When the car was first upside down.
    rolled_at: Option<f32>,
    /// Why, in the scenario's own words, when it knows (added to the status).
    note: Option<String>,
    /// The run has ended (its status was taken): its tape is closed.
    ended: bool,
}

/// The box around a world's fixed colliders (those on no body): the course a scenario built.
fn course_of(world: &World) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for (_, c) in world.physics.colliders.iter() {
        if c.parent().is_none() {
            let b = c.compute_aabb();
            lo = lo.min(Vec3::new(b.mins.x, b.mins.y, b.mins.z));
            hi = hi.max(Vec3::new(b.maxs.x, b.maxs.y, b.maxs.z));
        }
    }
    (lo.x <= hi.x).then_some((lo, hi))
}

impl<'a> Run<'a> {
    fn new(world: World, car: CarId, dt: f32, span: f32, progress: &'a mut dyn FnMut(f32)) -> Self {
        let course = course_of(&world);
        tape_start(&world, car);
        Self {
            world,
            car,
            dt,
            t: 0.0,
            samples: Vec::new(),
            last_sample: f32::NEG_INFINITY,
            progress,
            span,
            course,
            left_at: None,
            rolled_at: None,
            note: None,
            ended: false,
        }
    }

    /// Watches the car after a step: off the course, upside down.
    fn watch(&mut self) {
        let p = self.pos();
        if self.left_at.is_none() {
            if let Some((lo, hi)) = self.course {
                let off = p.x < lo.x - 0.5
                    || p.x > hi.x + 0.5
                    || p.z < lo.z - 0.5
                    || p.z > hi.z + 0.5
                    || p.y < lo.y - 1.0
                    || !p.is_finite();
                if off {
                    self.left_at = Some((self.t, p));
                }
            }
        }
        if self.rolled_at.is_none() && (self.rot() * Vec3::Y).y < 0.0 {
            self.rolled_at = Some(self.t);
        }
    }

    /// How the car ended this run. A car still on the course and not upside down is first let
    /// settle (brakes on, up to 3 s, not logged): a wheel in the air the moment a run stops is
    /// the body still rocking, not a car off its wheels.
    fn status(&mut self) -> Status {
        let mut settle = 0.0;
        while !self.ended
            && settle < 3.0
            && self.left_at.is_none()
            && self.rolled_at.is_none()
            && self.world.car(self.car).telemetry().grounded_wheels < 4
        {
            self.advance(DriverInput {
                brake: 1.0,
                selector: Selector::Neutral,
                ..Default::default()
            });
            settle += self.dt;
        }
        if !self.ended {
            self.ended = true;
            tape_end(&self.world);
        }
        let up = (self.rot() * Vec3::Y).y;
        let wheels = self.world.car(self.car).telemetry().grounded_wheels;
        let mut s = Status {
            on_course: self.left_at.is_none(),
            on_wheels: wheels == 4,
            upright: up > 25f32.to_radians().cos() && self.rolled_at.is_none(),
            note: self.note.clone(),
        };
        if let Some((t, p)) = self.left_at {
            s = s.with_note(format!(
                "left the course at {t:.1} s (at x {:.0}, y {:.0}, z {:.0} m)",
                p.x, p.y, p.z
            ));
        }
        if let Some(t) = self.rolled_at {
            s = s.with_note(format!(
                "rolled over at {t:.1} s{}",
                tips_first(self.spec())
            ));
        } else if up <= 25f32.to_radians().cos() {
            s = s.with_note(format!(
                "not upright at the end (tilted {:.0}°{})",
                up.clamp(-1.0, 1.0).acos().to_degrees(),
                tips_first(self.spec())
            ));
        }
        if wheels != 4 && s.on_course {
            s = s.with_note(format!("ended with {wheels} wheels on the ground"));
        }
        s
    }

    fn body(&self) -> &RigidBody {
        self.world.body(self.car)
    }
    fn pos(&self) -> Vec3 {
        self.body().translation()
    }
    fn rot(&self) -> Quat {
        *self.body().rotation()
    }
    fn forward(&self) -> Vec3 {
        self.rot() * Vec3::NEG_Z
    }
    fn speed(&self) -> f32 {
        self.body().linvel().dot(self.forward())
    }
    fn spec(&self) -> &ValidCarSpec {
        self.world.car(self.car).car().spec()
    }

    /// One step of the world with `input` (or the replay's), watched.
    fn advance(&mut self, input: DriverInput) {
        self.world.set_input(self.car, tape_input(input));
        self.world.step(self.dt);
        self.watch();
    }

    fn step(&mut self, input: DriverInput) {
        self.advance(input);
        self.t += self.dt;
        if self.t - self.last_sample >= 0.02 - 1e-6 {
            self.last_sample = self.t;
            let s = self.sample();
            self.samples.push(s);
            (self.progress)((self.t / self.span).min(1.0));
        }
    }

    fn sample(&self) -> Sample {
        let mut s = sample_of(&self.world, self.car, self.t);
        if let Some(last) = self.samples.last() {
            s.yaw_deg = unwrap_deg(last.yaw_deg, s.yaw_deg);
        }
        s
    }

    /// Throttle (and brake) to hold `target` m/s: proportional with a feed-forward bias.
    fn speed_input(&self, target: f32) -> DriverInput {
        let err = target - self.speed();
        let throttle = (0.35 + 0.4 * err).clamp(0.0, 1.0);
        let brake = (-0.2 * err - 0.1).clamp(0.0, 1.0);
        DriverInput {
            throttle: if brake > 0.0 { 0.0 } else { throttle },
            brake,
            ..Default::default()
        }
    }

    fn finish(mut self, scenario: Scenario, metrics: Vec<(&'static str, f64)>) -> Outcome {
        (self.progress)(1.0);
        let status = self.status();
        Outcome {
            scenario,
            metrics,
            samples: std::mem::take(&mut self.samples),
            marks: Vec::new(),
            status,
        }
    }
}

/// One line of the telemetry log of car `car` in `world` at time `t` (`yaw_deg` in −180..180;
/// [`Run`] unwraps it).
fn sample_of(world: &World, car: CarId, t: f32) -> Sample {
    let c = world.car(car);
    let tel = c.telemetry();
    let body = world.body(car);
    let rot = *body.rotation();
    let fwd = rot * Vec3::NEG_Z;
    let right = rot * Vec3::X;
    let p = body.translation();
    let v = body.linvel();
    let speed = v.dot(fwd);
    let flat_fwd = Vec3::new(fwd.x, 0.0, fwd.z).normalize_or(Vec3::NEG_Z);
    let flat_right = flat_fwd.cross(Vec3::Y);
    let flat_v = Vec3::new(v.x, 0.0, v.z);
    let body_slip_deg = if flat_v.length() > 0.5 {
        flat_v
            .dot(flat_right)
            .atan2(flat_v.dot(flat_fwd))
            .to_degrees()
    } else {
        0.0
    };
    Sample {
        t,
        speed_kmh: speed * 3.6,
        rpm: rpm(tel.engine_speed_rad_s),
        gear: tel.gear.number(),
        throttle: tel.input.throttle,
        brake: tel.input.brake,
        steer: tel.input.steer,
        lat_g: -tel.acceleration_body.x / G,
        long_g: -tel.acceleration_body.z / G,
        yaw_rate: body.angvel().dot(rot * Vec3::Y),
        pitch_deg: fwd.y.clamp(-1.0, 1.0).asin().to_degrees(),
        roll_deg: right.y.clamp(-1.0, 1.0).asin().to_degrees(),
        x: p.x,
        y: p.y,
        z: p.z,
        compression_mm: tel.wheels.map(|w| w.compression_m * 1000.0),
        load_n: tel.wheels.map(|w| w.load_n),
        slip_ratio: tel.wheels.map(|w| w.slip_ratio),
        spin_rad_s: tel.wheels.map(|w| w.spin_rad_s),
        grounded: tel.grounded_wheels,
        yaw_deg: (-flat_fwd.x).atan2(-flat_fwd.z).to_degrees(),
        body_slip_deg,
    }
}

/// `next` (°, in −180..180) moved by whole turns to lie within 180° of `last`.
fn unwrap_deg(last: f32, next: f32) -> f32 {
    next + 360.0 * ((last - next) / 360.0).round()
}

fn ground_box(world: &mut World, centre: Vec3, size: Vec3) {
    world.add_fixed(
        ColliderBuilder::cuboid(size.x * 0.5, size.y * 0.5, size.z * 0.5)
            .translation(centre - Vec3::Y * size.y * 0.5)
            .friction(1.0),
    );
}

fn straight_world(spec: &ValidCarSpec, length: f32) -> (World, CarId) {
    let mut w = World::new();
    ground_box(
        &mut w,
        Vec3::new(0.0, 0.0, 100.0 - length * 0.5),
        Vec3::new(60.0, 2.0, length),
    );
    let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
    (w, id)
}

fn open_world(spec: &ValidCarSpec, size: f32) -> (World, CarId) {
    let mut w = World::new();
    ground_box(&mut w, Vec3::ZERO, Vec3::new(size, 2.0, size));
    let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
    (w, id)
}

/// Runs a scenario at time step `dt`, calling `progress` with the fraction done.
pub fn run(
    scenario: Scenario,
    spec: &ValidCarSpec,
    dt: f32,
    progress: &mut dyn FnMut(f32),
) -> Outcome {
    match scenario {
        Scenario::Accel => accel(spec, dt, progress),
        Scenario::TopSpeed => top_speed(spec, dt, progress),
        Scenario::Braking => braking(spec, dt, progress),
        Scenario::Skidpad => skidpad(spec, dt, progress),
        Scenario::StepSteer => step_steer(spec, dt, progress),
        Scenario::SlopeHold => slope_hold(spec, dt, progress),
        Scenario::Bumps => bumps(spec, dt, progress),
        Scenario::Kerb => kerb(spec, dt, progress),
        Scenario::Washboard => washboard(spec, dt, progress),
        Scenario::Launch => launch(spec, dt, progress),
        Scenario::Burnout => burnout(spec, dt, progress),
        Scenario::HandbrakeTurn => handbrake_turn(spec, dt, progress),
        Scenario::AbsBrakeInTurn => abs_brake_in_turn(spec, dt, progress),
        Scenario::SplitMu => split_mu(spec, dt, progress),
        Scenario::Platform => platform(spec, dt, progress),
        Scenario::Flip => flip(spec, dt, progress),
        Scenario::Jump => jump(spec, dt, progress),
        Scenario::Coast => coast(spec, dt, progress),
        Scenario::Drift => drift(spec, dt, progress),
        Scenario::LiftOffOversteer => lift_off_oversteer(spec, dt, progress),
    }
}

/// The arcade dial at `d`, nothing else.
fn dial(d: f32) -> DriverInput {
    DriverInput {
        arcade: Some(d),
        ..Default::default()
    }
}

/// A flat 400 m square with the car at its centre, its body then turned to `rotation`, its
/// centre of gravity at `height` and moving at `velocity`.
fn posed_world(spec: &ValidCarSpec, rotation: Quat, height: f32, velocity: Vec3) -> (World, CarId) {
    let mut w = World::new();
    ground_box(&mut w, Vec3::ZERO, Vec3::new(400.0, 2.0, 400.0));
    let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
    w.set_pose(id, rotation, Vec3::new(0.0, height, 0.0), velocity);
    (w, id)
}

fn flip(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut metrics = Vec::new();
    let mut status = Status::default();
    let mut samples = Vec::new();
    let mut largest = 0.0f32;
    let ch = &spec.spec().chassis;
    let lift = ch.width_m.max(ch.height_m) * 0.5 + 0.3;
    let cases = [
        ("upright_s_from_90", 90.0f32),
        ("upright_s_from_180", 180.0),
    ];
    for (k, (name, roll)) in cases.into_iter().enumerate() {
        let (w, id) = posed_world(
            spec,
            Quat::from_rotation_z(roll.to_radians()),
            lift,
            Vec3::ZERO,
        );
        let mut cb = |f: f32| progress((f + k as f32) * 0.5);
        let mut r = Run::new(w, id, dt, 8.0, &mut cb);
        let mut last = r.pos();
        let mut upright = None;
        while r.t < 8.0 {
            r.step(dial(1.0));
            let p = r.pos();
            largest = largest.max((p - last).length());
            last = p;
            let up = (r.rot() * Vec3::Y).y;
            let four = r.world.car(r.car).telemetry().grounded_wheels == 4;
            if upright.is_none() && up > 5f32.to_radians().cos() && four {
                upright = Some(r.t);
            }
        }
        // It starts on its side or roof: only how it ends counts.
        if upright.is_some() {
            r.rolled_at = None;
        }
        status = status.merge(r.status());
        metrics.push((name, nan_if_none(upright)));
        if k == 1 {
            samples = std::mem::take(&mut r.samples);
        }
    }
    metrics.push(("largest_step_m", f64::from(largest)));
    Outcome {
        scenario: Scenario::Flip,
        metrics,
        samples,
        marks: Vec::new(),
        status,
    }
}

fn jump(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut metrics = Vec::new();
    let mut status = Status::default();
    let mut samples = Vec::new();
    for (k, on) in [true, false].into_iter().enumerate() {
        let (w, id) = posed_world(
            spec,
            Quat::from_rotation_x(-20f32.to_radians()),
            2.0 + spec.cg_height(),
            Vec3::new(0.0, 0.0, -15.0),
        );
        let mut cb = |f: f32| progress((f + k as f32) * 0.5);
        let mut r = Run::new(w, id, dt, 4.0, &mut cb);
        let (mut first, mut all, mut pitch) = (None, None, f32::NAN);
        while r.t < 4.0 {
            r.step(dial(if on { 1.0 } else { 0.0 }));
            let n = r.world.car(r.car).telemetry().grounded_wheels;
            if n > 0 && first.is_none() {
                first = Some(r.t);
                pitch = r.forward().y.clamp(-1.0, 1.0).asin().to_degrees();
            }
            if n == 4 && all.is_none() && first.is_some() {
                all = Some(r.t);
            }
        }
        // The run without air control shows what it does; only the run with it must end well.
        let st = r.status();
        if on {
            status = st;
            metrics.push(("landing_pitch_deg_on", f64::from(pitch)));
            let gap = first.zip(all).map(|(a, b)| b - a);
            metrics.push(("four_wheels_s_on", nan_if_none(gap)));
            samples = std::mem::take(&mut r.samples);
        } else {
            metrics.push(("landing_pitch_deg_off", f64::from(pitch)));
            metrics.push(("upright_off", if st.upright { 1.0 } else { 0.0 }));
        }
    }
    Outcome {
        scenario: Scenario::Jump,
        metrics,
        samples,
        marks: Vec::new(),
        status,
    }
}

fn coast(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = straight_world(spec, 600.0);
    w.settle(1.0, dt);
    w.set_forward_speed(id, V100);
    let mut r = Run::new(w, id, dt, 10.0, progress);
    let (m, inertia) = (spec.mass(), spec.inertia());
    let energy = |r: &Run<'_>| {
        let b = r.body();
        let wl = r.rot().inverse() * b.angvel();
        0.5 * m * b.linvel().length_squared()
            + 0.5 * (wl * wl).dot(inertia)
            + m * gripline::STANDARD_GRAVITY * b.translation().y
    };
    let mut last = energy(&r);
    let (mut rise, mut torque) = (f32::MIN, 0.0f32);
    while r.t < 10.0 {
        r.step(DriverInput {
            selector: Selector::Neutral,
            arcade: Some(1.0),
            ..Default::default()
        });
        let e = energy(&r);
        rise = rise.max(e - last);
        last = e;
        torque = torque.max(r.world.car(r.car).telemetry().arcade_torque_nm.length());
    }
    let end_kmh = r.speed() * 3.6;
    r.finish(
        Scenario::Coast,
        vec![
            ("max_energy_rise_j", f64::from(rise)),
            ("max_arcade_torque_nm", f64::from(torque)),
            ("end_speed_kmh", f64::from(end_kmh)),
        ],
    )
}

fn platform(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let cases: [(&str, Vec3, Vec3, Vec3); 4] = [
        ("drift_0_1_m_s_m", Vec3::ZERO, Vec3::NEG_Z * 0.1, Vec3::ZERO),
        ("drift_0_3_m_s_m", Vec3::ZERO, Vec3::NEG_Z * 0.3, Vec3::ZERO),
        ("drift_1_m_s_m", Vec3::ZERO, Vec3::NEG_Z * 1.0, Vec3::ZERO),
        (
            "drift_turntable_m",
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::ZERO,
            Vec3::Y * 10f32.to_radians(),
        ),
    ];
    let mut metrics = Vec::new();
    let mut worst = 0.0f32;
    let mut all_upright = true;
    let steps = (10.0 / dt).round() as usize;
    let mut samples: Vec<Sample> = Vec::new();
    let mut marks = Vec::new();
    let mut status = Status::default();
    let labels = ["0.1 m/s", "0.3 m/s", "1 m/s", "turntable"];
    for (n, ((name, offset, v, omega), label)) in cases.into_iter().zip(labels).enumerate() {
        let mut w = World::new();
        ground_box(&mut w, Vec3::ZERO, Vec3::new(400.0, 2.0, 400.0));
        let top = Vec3::new(0.0, 0.3, 0.0);
        let deck = w.add_kinematic_platform(top, 6.0, 6.0);
        let id = w.spawn_car(spec.clone(), top + offset, 0.0, CarOptions::default());
        w.set_input(
            id,
            DriverInput {
                handbrake: 1.0,
                ..Default::default()
            },
        );
        for _ in 0..(2.0 / dt).round() as usize {
            w.step(dt);
        }
        let local = |w: &World| {
            w.physics.bodies[deck]
                .position()
                .inverse_transform_point(w.body(id).translation())
        };
        let start = local(&w);
        let mut drift = 0.0f32;
        let t0 = samples.last().map_or(0.0, |s: &Sample| s.t + 0.5);
        let mut last_sample = f32::NEG_INFINITY;
        for k in 0..steps {
            let x = (k as f32 * dt).min(1.0);
            let ease = x * x * (3.0 - 2.0 * x);
            let b = &mut w.physics.bodies[deck];
            b.set_linvel(v * ease, true);
            b.set_angvel(omega * ease, true);
            w.step(dt);
            let rel = local(&w) - start;
            drift = drift.max(rel.length());
            let t = (k + 1) as f32 * dt;
            if t - last_sample >= 0.02 - 1e-6 {
                last_sample = t;
                // The log's position is the car's on the deck, from where it parked.
                let mut s = sample_of(&w, id, t0 + t);
                (s.x, s.y, s.z) = (rel.x, rel.y, rel.z);
                samples.push(s);
            }
            if k % 60 == 0 {
                progress((n as f32 + k as f32 / steps as f32) / cases.len() as f32);
            }
        }
        all_upright &= (w.body(id).rotation() * Vec3::Y).y > 0.95;
        // On the 6 m deck it parked on, on its wheels, upright.
        let up = (w.body(id).rotation() * Vec3::Y).y;
        let wheels = w.car(id).telemetry().grounded_wheels;
        let mut case = Status {
            on_course: drift < 2.0,
            on_wheels: wheels == 4,
            upright: up > 25f32.to_radians().cos(),
            note: None,
        };
        if !case.on_course {
            case = case.with_note(format!(
                "slid {drift:.1} m on the deck at {label} (off the course)"
            ));
        }
        status = status.merge(case);
        worst = worst.max(drift);
        metrics.push((name, f64::from(drift)));
        marks.push((t0, t0 + steps as f32 * dt, label));
    }
    metrics.insert(0, ("relative_drift_m", f64::from(worst)));
    metrics.push(("upright", if all_upright { 1.0 } else { 0.0 }));
    Outcome {
        scenario: Scenario::Platform,
        metrics,
        samples,
        marks,
        status,
    }
}

fn nan_if_none(v: Option<f32>) -> f64 {
    v.map_or(f64::NAN, f64::from)
}

fn accel(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = straight_world(spec, 1500.0);
    w.settle(1.0, dt);
    let mut r = Run::new(w, id, dt, 25.0, progress);
    let z0 = r.pos().z;
    let full = DriverInput {
        throttle: 1.0,
        selector: Selector::Drive,
        ..Default::default()
    };
    let (mut t100, mut t60, mut tq, mut trap, mut rollout) = (None, None, None, None, None);
    let mut pedal = 1.0f32;
    let (mut d_prev, mut v_prev) = (0.0f32, r.speed());
    // On to both the quarter mile and 100 km/h: a slow car (a laden van) reaches 100 km/h only
    // past the quarter mile.
    while r.t < 60.0 && (tq.is_none() || t100.is_none()) {
        r.step(DriverInput {
            throttle: pedal,
            ..full
        });
        pedal = feathered(&r, pedal, 2.0, 0.2);
        let d = z0 - r.pos().z;
        let v = r.speed();
        // Each figure is timed when its threshold is crossed, linearly between the two steps
        // that bracket it (as a light beam or a GPS logger would), so it does not jump by a
        // whole step when a parameter changes a little (`gripline fit` relies on that).
        let at = |prev: f32, now: f32, level: f32| {
            let f = if now > prev {
                (level - prev) / (now - prev)
            } else {
                1.0
            };
            r.t - r.dt * (1.0 - f.clamp(0.0, 1.0))
        };
        if rollout.is_none() && d >= ROLLOUT {
            rollout = Some(at(d_prev, d, ROLLOUT));
        }
        if t100.is_none() && v >= V100 {
            t100 = Some(at(v_prev, v, V100));
        }
        if let Some(t0) = rollout {
            if t60.is_none() && v >= V60MPH {
                t60 = Some(at(v_prev, v, V60MPH) - t0);
            }
            if tq.is_none() && d >= QUARTER_MILE {
                let f = ((QUARTER_MILE - d_prev) / (d - d_prev).max(1e-6)).clamp(0.0, 1.0);
                tq = Some(at(d_prev, d, QUARTER_MILE) - t0);
                trap = Some((v_prev + f * (v - v_prev)) * 3.6);
            }
        }
        (d_prev, v_prev) = (d, v);
    }
    r.finish(
        Scenario::Accel,
        vec![
            ("zero_to_100_kmh_s", nan_if_none(t100)),
            ("zero_to_60_mph_s", nan_if_none(t60)),
            ("quarter_mile_s", nan_if_none(tq)),
            ("quarter_mile_trap_kmh", nan_if_none(trap)),
        ],
    )
}

/// A test driver's throttle at a launch: eased off while a driven wheel spins past `factor`
/// times the tyre's peak slip ratio on dry asphalt, pressed back at the same rate otherwise
/// (2.5 pedal travels per s), never below `min`.
fn feathered(r: &Run<'_>, pedal: f32, factor: f32, min: f32) -> f32 {
    let c = r.world.car(r.car);
    let spec = c.car().spec();
    let tel = c.telemetry();
    let spinning = gripline::Corner::ALL.into_iter().any(|corner| {
        let w = &tel.wheels[corner.index()];
        spec.drive_share()[corner.index()] > 0.0
            && w.grounded
            && w.slip_ratio > factor * spec.peak_slip_ratio(corner, w.load_n)
    });
    let rate = 2.5 * r.dt;
    if spinning {
        (pedal - rate).max(min)
    } else {
        (pedal + rate).min(1.0)
    }
}

fn top_speed(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = straight_world(spec, 14_000.0);
    w.settle(1.0, dt);
    let mut r = Run::new(w, id, dt, 120.0, progress);
    let full = DriverInput {
        throttle: 1.0,
        ..Default::default()
    };
    let mut history: Vec<f32> = Vec::new();
    let mut best = 0.0f32;
    let mut best_t = 0.0;
    let mut next_check = 1.0;
    while r.t < 240.0 && r.pos().z > -13_700.0 {
        // Full throttle, holding the line (a car left alone drifts: 30 m off it in 1.5 km).
        let ahead = Vec3::new(0.0, 0.0, r.pos().z - 20.0 - 0.5 * r.speed());
        r.step(DriverInput {
            steer: pursue(&r, ahead),
            ..full
        });
        let v = r.speed();
        if v > best {
            best = v;
            best_t = r.t;
        }
        if r.t >= next_check {
            next_check += 1.0;
            history.push(v);
            let n = history.len();
            if n > 10 && (history[n - 1] - history[n - 11]) * 3.6 < 0.2 {
                break;
            }
        }
    }
    let gear = r.world.car(id).telemetry().gear.number();
    let engine = rpm(r.world.car(id).telemetry().engine_speed_rad_s);
    if r.left_at.is_some() {
        if let Some(v_crit) = critical_speed(r.spec()).filter(|v| *v < best) {
            r.note = Some(format!(
                "weaving: it oversteers (understeer gradient {:.2}°/g) and a car that oversteers \
                 is unstable above its critical speed √(L/−K), {:.0} km/h here",
                understeer_gradient(r.spec()).to_degrees() * gripline::STANDARD_GRAVITY,
                v_crit * 3.6
            ));
        }
    }
    r.finish(
        Scenario::TopSpeed,
        vec![
            ("top_speed_kmh", f64::from(best * 3.6)),
            ("time_to_top_s", f64::from(best_t)),
            ("gear", f64::from(gear)),
            ("rpm", f64::from(engine)),
        ],
    )
}

fn braking(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = straight_world(spec, 600.0);
    w.settle(1.0, dt);
    w.set_forward_speed(id, V100);
    let mut r = Run::new(w, id, dt, 5.0, progress);
    let z0 = r.pos().z;
    let brake = DriverInput {
        brake: 1.0,
        selector: Selector::Neutral,
        ..Default::default()
    };
    let mut stop = None;
    while r.t < 20.0 {
        r.step(brake);
        if r.speed() < 0.01 {
            stop = Some(r.t);
            break;
        }
    }
    let d = z0 - r.pos().z;
    r.finish(
        Scenario::Braking,
        vec![
            ("braking_100_0_m", f64::from(d)),
            ("stop_time_s", nan_if_none(stop)),
            ("mean_decel_g", f64::from(V100 * V100 / (2.0 * d * G))),
        ],
    )
}

/// Pure-pursuit steering toward a point `target` (world), as a steering input.
fn pursue(r: &Run<'_>, target: Vec3) -> f32 {
    let local = r.rot().inverse() * (target - r.pos());
    let (fwd, left) = (-local.z, -local.x);
    let l = (fwd * fwd + left * left).sqrt().max(0.1);
    let alpha = left.atan2(fwd);
    let delta = (2.0 * r.spec().wheelbase() * alpha.sin() / l).atan();
    (delta / max_steer(r.spec())).clamp(-1.0, 1.0)
}

/// The front axle's road-wheel angle at full steering input (rad), as the core derives it.
fn max_steer(spec: &ValidCarSpec) -> f32 {
    spec.spec()
        .axles
        .front
        .max_steer_deg
        .unwrap_or(35.0)
        .to_radians()
}

fn skidpad(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = open_world(spec, 400.0);
    w.settle(1.0, dt);
    w.set_forward_speed(id, 8.0);
    let centre = Vec3::new(-SKIDPAD_RADIUS, 0.0, 0.0);
    let mut r = Run::new(w, id, dt, 60.0, progress);
    let mut window: std::collections::VecDeque<(f32, f32, bool)> = Default::default();
    let mut best = 0.0f32;
    let mut wide_since = None;
    while r.t < 120.0 {
        let p = r.pos();
        let rel = p - centre;
        let radius = Vec3::new(rel.x, 0.0, rel.z).length();
        let phi = (-rel.z).atan2(rel.x);
        let v = r.speed();
        let look = (0.6 * v).max(6.0);
        let phi_t = phi + look / SKIDPAD_RADIUS;
        let target = centre + SKIDPAD_RADIUS * Vec3::new(phi_t.cos(), 0.0, -phi_t.sin());
        let a_target = G * (0.3 + 0.02 * r.t).min(2.0);
        let v_target = (a_target * SKIDPAD_RADIUS).sqrt();
        let mut input = r.speed_input(v_target);
        input.steer = pursue(&r, target);
        input.selector = Selector::Drive;
        r.step(input);
        // Lateral acceleration of the circle actually driven, v²/r with r the distance from the
        // pad's centre (the driver wanders ±1 m about the painted line as the speed ramps up;
        // dividing by the painted radius instead made the figure depend on where in that slow
        // wander the car met its limit, by up to 3.6 % between time steps).
        let on_line = (radius - SKIDPAD_RADIUS).abs() < 1.5;
        window.push_back((r.t, v * v / (radius.max(1.0) * G), on_line));
        while window.front().is_some_and(|f| r.t - f.0 > 2.0) {
            window.pop_front();
        }
        if r.t > 8.0 && window.iter().all(|s| s.2) && window.len() > 1 {
            let mean = window.iter().map(|s| s.1).sum::<f32>() / window.len() as f32;
            best = best.max(mean);
        }
        if radius - SKIDPAD_RADIUS > 1.5 {
            let since = *wide_since.get_or_insert(r.t);
            if r.t - since > 1.0 {
                break;
            }
        } else {
            wide_since = None;
        }
    }
    r.finish(
        Scenario::Skidpad,
        vec![
            ("skidpad_g", f64::from(best)),
            ("radius_m", f64::from(SKIDPAD_RADIUS)),
        ],
    )
}

fn step_steer(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = open_world(spec, 1600.0);
    w.settle(1.0, dt);
    w.set_forward_speed(id, 80.0 / 3.6);
    let mut r = Run::new(w, id, dt, 8.0, progress);
    let max = max_steer(spec).to_degrees();
    let steer = (1.5 / max).min(1.0);
    let target = 80.0 / 3.6;
    while r.t < 3.0 {
        let mut input = r.speed_input(target);
        input.steer = 0.0;
        r.step(input);
    }
    let t_step = r.t;
    let mut log: Vec<(f32, f32, f32)> = Vec::new();
    while r.t < t_step + 5.0 {
        let mut input = r.speed_input(target);
        input.steer = steer;
        r.step(input);
        let s = r.sample();
        log.push((r.t - t_step, s.yaw_rate, s.lat_g));
    }
    let tail: Vec<_> = log.iter().filter(|s| s.0 > 4.0).collect();
    let steady = tail.iter().map(|s| s.1).sum::<f32>() / tail.len().max(1) as f32;
    let lat = tail.iter().map(|s| s.2).sum::<f32>() / tail.len().max(1) as f32;
    let t90 = log.iter().find(|s| s.1 >= 0.9 * steady).map(|s| s.0);
    let peak = log.iter().map(|s| s.1).fold(f32::MIN, f32::max);
    r.finish(
        Scenario::StepSteer,
        vec![
            ("road_wheel_deg", f64::from(steer * max)),
            ("steady_yaw_rate_deg_s", f64::from(steady.to_degrees())),
            ("steady_lat_g", f64::from(lat)),
            ("yaw_rate_t90_s", nan_if_none(t90)),
            (
                "yaw_overshoot_pct",
                f64::from(((peak - steady) / steady * 100.0).max(0.0)),
            ),
        ],
    )
}

fn slope_hold(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut w = World::new();
    let rot = Quat::from_rotation_x(0.3f32.atan());
    w.add_fixed(
        ColliderBuilder::cuboid(100.0, 1.0, 100.0)
            .rotation(rot.to_scaled_axis())
            .translation(rot * Vec3::new(0.0, -1.0, 0.0))
            .friction(1.0),
    );
    let id = w.spawn_car_oriented(spec.clone(), Vec3::ZERO, rot, CarOptions::default());
    let mut r = Run::new(w, id, dt, 62.0, progress);
    let park = DriverInput {
        handbrake: 1.0,
        selector: Selector::Drive,
        ..Default::default()
    };
    while r.t < 2.0 {
        r.step(park);
    }
    let start = r.pos();
    let mut worst = 0.0f32;
    while r.t < 62.0 {
        r.step(park);
        worst = worst.max((r.pos() - start).length());
    }
    let creep = (r.pos() - start).length();
    let note = (creep >= 0.01).then(|| why_it_slid(spec));
    let mut outcome = r.finish(
        Scenario::SlopeHold,
        vec![
            ("creep_m", f64::from(creep)),
            ("max_excursion_m", f64::from(worst)),
            ("grade_pct", 30.0),
        ],
    );
    if let Some(n) = note {
        outcome.status = outcome.status.with_note(n);
    }
    outcome
}

/// Why a car parked with its handbrake on the 30 % grade did not hold: the torque the grade asks
/// of the rear wheels (m·g·sin θ·r) against the handbrake's, or the force against the rear
/// tyres' grip (μ × the rear axle's load on the grade, facing uphill: m·g·(cos θ·b + sin θ·h)/L).
/// The steady-state understeer gradient K (rad per m/s² of lateral acceleration) at the
/// static loads: m_f / C_f − m_r / C_r, each axle's mass over its tyres' cornering stiffness
/// there (Milliken & Milliken, RCVD ch. 5). Negative: the car oversteers.
pub fn understeer_gradient(spec: &ValidCarSpec) -> f32 {
    use gripline::Corner;
    let g = gripline::STANDARD_GRAVITY;
    let l = spec.wheelbase();
    let m_f = spec.mass() * (l - spec.cg_to_front_axle()) / l;
    let m_r = spec.mass() - m_f;
    let alpha = 0.005f32;
    let stiffness = |corner: Corner, m: f32| {
        2.0 * spec.tyre_force_lateral(corner, 0.5 * m * g, alpha).abs() / alpha
    };
    m_f / stiffness(Corner::FrontLeft, m_f) - m_r / stiffness(Corner::RearLeft, m_r)
}

/// The speed above which a car that oversteers is unstable (m/s), √(L / −K); `None` for a car
/// that understeers or is neutral (stable at any speed).
pub fn critical_speed(spec: &ValidCarSpec) -> Option<f32> {
    let k = understeer_gradient(spec);
    (k < 0.0).then(|| (spec.wheelbase() / -k).sqrt())
}

/// The static stability factor's margin over the tyres' grip within which a car tips at the
/// limit before it slides: body roll moves the centre of gravity out over the outer wheels and a
/// turn-in overshoots the steady lateral force (NHTSA's rollover resistance rating puts the
/// dynamic threshold 10–20 % below the static factor).
pub const TIP_MARGIN: f32 = 1.2;

/// Why a car rolled, if its proportions say so: ", tipping before it slides: ..." when its
/// static stability factor (average track / (2 × CoG height)) is within [`TIP_MARGIN`] of its
/// tyres' peak lateral grip; empty otherwise (a car that should slide first and rolled anyway).
fn tips_first(spec: &ValidCarSpec) -> String {
    use gripline::{Axle, Corner};
    let ssf = 0.5 * (spec.track(Axle::Front) + spec.track(Axle::Rear)) / (2.0 * spec.cg_height());
    let load = spec.mass() * gripline::STANDARD_GRAVITY * 0.25;
    let mu = (1..=40)
        .map(|k| {
            let a = (k as f32 * 0.5).to_radians();
            spec.tyre_force_lateral(Corner::FrontLeft, load, a)
                .abs()
                .min(spec.tyre_force_lateral(Corner::RearLeft, load, a).abs())
                / load
        })
        .fold(0.0f32, f32::max);
    if ssf < TIP_MARGIN * mu {
        format!(
            ", tipping before it slides: its static stability factor (track / 2 × CoG height) is \
             {ssf:.2}, within {:.0} % of its tyres' grip (μ {mu:.2}), and body roll and the turn's \
             overshoot take about that much",
            (TIP_MARGIN - 1.0) * 100.0
        )
    } else {
        String::new()
    }
}

fn why_it_slid(spec: &ValidCarSpec) -> String {
    let theta = 0.3f32.atan();
    let g = gripline::STANDARD_GRAVITY;
    let pull = spec.mass() * g * theta.sin();
    let r = spec.wheel_radius(gripline::Corner::RearLeft);
    let needs = pull * r;
    let gives: f32 = spec.handbrake_torque().iter().sum();
    let rear_load =
        spec.mass() * g * (theta.cos() * spec.cg_to_front_axle() + theta.sin() * spec.cg_height())
            / spec.wheelbase();
    let mu = spec.longitudinal_grip_at_load(gripline::Corner::RearLeft, rear_load * 0.5);
    if gives < needs {
        format!(
            "slid: holding it needs {needs:.0} N·m at the rear wheels (m·g·sin θ·r), the handbrake gives {gives:.0} N·m"
        )
    } else if mu * rear_load < pull {
        format!(
            "slid: the grade pulls with {pull:.0} N, the rear tyres' grip holds {:.0} N (μ {mu:.2} × {rear_load:.0} N on the rear axle)",
            mu * rear_load
        )
    } else {
        format!(
            "crept: the handbrake ({gives:.0} N·m) and the rear tyres' grip ({:.0} N) should hold it ({needs:.0} N·m, {pull:.0} N)",
            mu * rear_load
        )
    }
}

/// What a straight rough-road section did to the car: measured while its centre is between
/// `from_z` and `to_z`.
#[derive(Default)]
struct Rough {
    max_roll_deg: f32,
    max_pitch_deg: f32,
    off_line_m: f32,
    max_side_speed: f32,
    grounded_steps: u32,
    steps: u32,
    heave: Vec<f32>,
}

impl Rough {
    fn record(&mut self, r: &Run<'_>, s: &Sample) {
        self.max_roll_deg = self.max_roll_deg.max(s.roll_deg.abs());
        self.max_pitch_deg = self.max_pitch_deg.max(s.pitch_deg.abs());
        self.off_line_m = self.off_line_m.max(s.x.abs());
        self.max_side_speed = self.max_side_speed.max(r.body().linvel().x.abs());
        self.grounded_steps += u32::from(s.grounded);
        self.steps += 1;
        self.heave.push(r.body().linvel().y);
    }
    fn grounded_fraction(&self) -> f64 {
        f64::from(self.grounded_steps) / f64::from(4 * self.steps.max(1))
    }
}

/// Upright and on its wheels on the test ground (not off its edge).
fn upright_on_ground(r: &Run<'_>, half_width: f32) -> bool {
    let up = (r.rot() * Vec3::Y).y;
    up > 0.95 && r.pos().x.abs() < half_width && r.pos().y > 0.0
}

/// Straight down −Z at `kmh` holding the line x = 0 (pure pursuit 10 m ahead), recording
/// [`Rough`] while the car's centre is between `from_z` and `to_z`, until it passes `end_z`.
fn drive_rough(
    r: &mut Run<'_>,
    kmh: f32,
    (from_z, to_z): (f32, f32),
    end_z: f32,
    limit_s: f32,
) -> Rough {
    let mut m = Rough::default();
    let target = kmh / 3.6;
    while r.pos().z > end_z && r.t < limit_s {
        let ahead = Vec3::new(0.0, 0.0, r.pos().z - 10.0);
        let input = DriverInput {
            steer: pursue(r, ahead),
            ..r.speed_input(target)
        };
        r.step(input);
        let z = r.pos().z;
        if z <= from_z && z >= to_z {
            let s = r.sample();
            m.record(r, &s);
        }
    }
    m
}

fn bumps(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut w = World::new();
    // 200 m wide: a car that leaves it has failed, not merely fallen.
    ground_box(
        &mut w,
        Vec3::new(0.0, 0.0, -200.0),
        Vec3::new(200.0, 2.0, 600.0),
    );
    // Eight 8 cm bumps square across the road (cylinders of 0.6 m radius, mostly buried),
    // 5 m apart from z = −30.
    w.add_speed_bumps(-30.0, 8, 5.0, 0.08, 0.6, 20.0);
    // A ramp rising 0.8 m over 8 m, ending in a drop.
    w.add_ramp(Vec3::new(0.0, 0.0, -100.0), 8.0, 8.0, 0.8);
    let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
    w.settle(1.0, dt);
    let mut r = Run::new(w, id, dt, 14.0, progress);
    let target = 50.0;
    // The bumps, from the first one under the front wheels to the last one behind the rear.
    let on_bumps = drive_rough(&mut r, target, (-27.0, -70.0), -70.0, 8.0);
    let (mut max_pitch, mut airborne, mut off_max) = (0.0f32, 0.0f32, 0u8);
    let mut landed_at = None;
    let mut was_air = false;
    let mut recovered = None;
    // The first flight: the pitch as the last wheel leaves the lip and as the first lands.
    let (mut takeoff_pitch, mut flight_pitch) = (None, None);
    let mut last_pitch = 0.0f32;
    while r.t < 14.0 {
        let ahead = Vec3::new(0.0, 0.0, r.pos().z - 10.0);
        let input = DriverInput {
            steer: pursue(&r, ahead),
            ..r.speed_input(target / 3.6)
        };
        r.step(input);
        let s = r.sample();
        max_pitch = max_pitch.max(s.pitch_deg.abs());
        off_max = off_max.max(4 - s.grounded);
        if s.grounded == 0 {
            if !was_air && takeoff_pitch.is_none() {
                takeoff_pitch = Some(last_pitch);
            }
            airborne += dt;
            was_air = true;
        } else if let (true, Some(t0), None) = (was_air, takeoff_pitch, flight_pitch) {
            flight_pitch = Some(s.pitch_deg - t0);
        }
        last_pitch = s.pitch_deg;
        if s.grounded == 4 && was_air {
            was_air = false;
            landed_at = Some(r.t);
            recovered = None;
        }
        if let (Some(l), None) = (landed_at, recovered) {
            let settled =
                s.grounded == 4 && s.pitch_deg.abs() < 2.0 && r.body().angvel().length() < 0.1;
            if settled {
                recovered = Some(r.t - l);
            }
        }
    }
    let upright =
        upright_on_ground(&r, 100.0) && r.world.car(r.car).telemetry().grounded_wheels == 4;
    // Where the plot marks the bumps and the ramp: while a wheel is on them.
    let (b, c) = (r.spec().cg_to_front_axle(), r.spec().cg_to_rear_axle());
    let span = |samples: &[Sample], from: f32, to: f32| {
        let on: Vec<f32> = samples
            .iter()
            .filter(|s| s.z - b <= from && s.z + c >= to)
            .map(|s| s.t)
            .collect();
        on.first().zip(on.last()).map(|(a, z)| (*a, *z))
    };
    let mut marks = Vec::new();
    if let Some((a, z)) = span(&r.samples, -29.4, -65.6) {
        marks.push((a, z, "bumps"));
    }
    if let Some((a, z)) = span(&r.samples, -100.0, -108.0) {
        marks.push((a, z, "ramp"));
    }
    let mut outcome = r.finish(
        Scenario::Bumps,
        vec![
            ("max_roll_deg", f64::from(on_bumps.max_roll_deg)),
            ("lateral_drift_m", f64::from(on_bumps.off_line_m)),
            ("wheels_grounded_fraction", on_bumps.grounded_fraction()),
            ("max_pitch_deg", f64::from(on_bumps.max_pitch_deg)),
            ("ramp_max_pitch_deg", f64::from(max_pitch)),
            ("ramp_flight_pitch_deg", nan_if_none(flight_pitch)),
            ("ramp_airborne_s", f64::from(airborne)),
            ("ramp_wheels_off_max", f64::from(off_max)),
            ("ramp_recovery_s", nan_if_none(recovered)),
            ("upright", if upright { 1.0 } else { 0.0 }),
        ],
    );
    outcome.marks = marks;
    outcome
}

fn kerb(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    // Three runs on a 200 m wide ground: a 10 cm kerb under the left wheels, square and at
    // 45°, at 20 km/h; a 15 cm deep pothole (0.6 × 0.8 m) under the left wheels at 50 km/h.
    let mut keep = Vec::new();
    let mut metrics = Vec::new();
    let mut all_upright = true;
    let mut side = 0.0f32;
    let mut status = Status::default();
    for (n, angle) in [0.0f32, 45.0].into_iter().enumerate() {
        let mut w = World::new();
        ground_box(
            &mut w,
            Vec3::new(0.0, 0.0, -100.0),
            Vec3::new(200.0, 2.0, 300.0),
        );
        w.add_kerb(-0.1, -20.0, angle, 0.10, 40.0);
        let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
        w.settle(1.0, dt);
        let mut cb = |f: f32| progress((f + n as f32) / 3.0);
        let mut r = Run::new(w, id, dt, 12.0, &mut cb);
        let m = drive_rough(&mut r, 20.0, (-15.0, -55.0), -55.0, 20.0);
        side = side.max(m.max_side_speed);
        all_upright &= upright_on_ground(&r, 100.0);
        status = status.merge(r.status());
        metrics.push((
            if angle == 0.0 {
                "square_max_roll_deg"
            } else {
                "angled_max_roll_deg"
            },
            f64::from(m.max_roll_deg),
        ));
        if angle == 0.0 {
            keep = std::mem::take(&mut r.samples);
        }
    }
    let mut w = World::new();
    let left = -spec.track(gripline::Axle::Front) * 0.5;
    w.add_ground_with_pothole((200.0, 300.0), (left, -40.0), (0.6, 0.8), 0.15);
    let id = w.spawn_car(
        spec.clone(),
        Vec3::new(0.0, 0.0, 100.0),
        0.0,
        CarOptions::default(),
    );
    w.settle(1.0, dt);
    let mut cb = |f: f32| progress((f + 2.0) / 3.0);
    let mut r = Run::new(w, id, dt, 12.0, &mut cb);
    // Driven straight, no steering, across it: how far off its line it goes.
    let target = 50.0 / 3.6;
    let x0 = r.pos().x;
    let mut off = 0.0f32;
    while r.pos().z > -60.0 && r.t < 30.0 {
        r.step(r.speed_input(target));
        if r.pos().z < 0.0 {
            off = off.max((r.pos().x - x0).abs());
        }
    }
    all_upright &= upright_on_ground(&r, 100.0);
    status = status.merge(r.status());
    metrics.push(("max_side_speed_m_s", f64::from(side)));
    metrics.push(("pothole_off_line_m", f64::from(off)));
    metrics.push(("upright", if all_upright { 1.0 } else { 0.0 }));
    Outcome {
        scenario: Scenario::Kerb,
        metrics,
        samples: keep,
        marks: Vec::new(),
        status,
    }
}

fn washboard(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut w = World::new();
    ground_box(
        &mut w,
        Vec3::new(0.0, 0.0, -200.0),
        Vec3::new(200.0, 2.0, 800.0),
    );
    // 3 cm ripples every 0.5 m for 200 m, from z = −30.
    w.add_washboard(-30.0, 200.0, 8.0, 0.03, 0.5);
    let id = w.spawn_car(
        spec.clone(),
        Vec3::new(0.0, 0.0, 150.0),
        0.0,
        CarOptions::default(),
    );
    w.settle(1.0, dt);
    w.set_forward_speed(id, 80.0 / 3.6);
    let mut r = Run::new(w, id, dt, 20.0, progress);
    let m = drive_rough(&mut r, 80.0, (-30.0, -230.0), -240.0, 40.0);
    let n = m.heave.len();
    let rms = |s: &[f32]| {
        f64::from((s.iter().map(|v| v * v).sum::<f32>() / s.len().max(1) as f32).sqrt())
    };
    let upright = upright_on_ground(&r, 100.0);
    r.finish(
        Scenario::Washboard,
        vec![
            ("heave_early_m_s", rms(&m.heave[n / 4..n / 2])),
            ("heave_late_m_s", rms(&m.heave[3 * n / 4..])),
            ("off_line_m", f64::from(m.off_line_m)),
            ("max_roll_deg", f64::from(m.max_roll_deg)),
            ("wheels_grounded_fraction", m.grounded_fraction()),
            ("upright", if upright { 1.0 } else { 0.0 }),
        ],
    )
}

/// A copy of the car with its spec changed.
fn with_spec(spec: &ValidCarSpec, change: impl FnOnce(&mut gripline::CarSpec)) -> ValidCarSpec {
    let mut s = spec.spec().clone();
    change(&mut s);
    // The changes below keep every value in range: a failure here is a bug in the scenario.
    s.validate().unwrap_or_else(|_| spec.clone())
}

/// The driven wheels' largest slip ratio this step.
fn driven_slip(r: &Run<'_>) -> f32 {
    let c = r.world.car(r.car);
    let share = c.car().spec().drive_share();
    gripline::Corner::ALL
        .into_iter()
        .filter(|k| share[k.index()] > 0.0)
        .map(|k| c.telemetry().wheels[k.index()].slip_ratio)
        .fold(f32::MIN, f32::max)
}

fn launch(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut runs = Vec::new();
    let mut status = Status::default();
    for tcs in [false, true] {
        let car = with_spec(spec, |s| s.assists.tcs = tcs);
        let (mut w, id) = straight_world(&car, 1500.0);
        w.settle(1.0, dt);
        let mut cb = |f: f32| progress((f + if tcs { 1.0 } else { 0.0 }) * 0.5);
        let mut r = Run::new(w, id, dt, 12.0, &mut cb);
        let mut peak = 0.0f32;
        let mut t100 = None;
        // The engine's speed while the clutch slips, once it has revved from idle (from its
        // first reaching 90 % of the launch speed, or 0.1 s if it never does) to the lock.
        let (mut slip_rpm, mut slip_steps, mut locked) = (0.0f64, 0u32, false);
        let (mut held_rpm, mut held_steps, mut revved) = (0.0f64, 0u32, false);
        let launch_rpm = f64::from(rpm(car.launch_speed()));
        while r.t < 20.0 && t100.is_none() {
            r.step(DriverInput {
                throttle: 1.0,
                ..Default::default()
            });
            if r.t <= 3.0 {
                peak = peak.max(driven_slip(&r));
            }
            let tel = r.world.car(r.car).telemetry();
            locked |= !tel.clutch_slipping;
            let engine = f64::from(rpm(tel.engine_speed_rad_s));
            revved |= engine >= 0.9 * launch_rpm;
            if !locked && r.t > 0.1 {
                slip_rpm += engine;
                slip_steps += 1;
                if revved {
                    held_rpm += engine;
                    held_steps += 1;
                }
            }
            if r.speed() >= V100 {
                t100 = Some(r.t);
            }
        }
        status = status.merge(r.status());
        let samples = std::mem::take(&mut r.samples);
        let slip = if held_steps > 0 {
            held_rpm / f64::from(held_steps)
        } else if slip_steps > 0 {
            slip_rpm / f64::from(slip_steps)
        } else {
            f64::NAN
        };
        runs.push((peak, t100, samples, slip));
    }
    let (on, off) = (runs.pop(), runs.pop());
    let (peak_on, t_on, samples, slip_on) = on.unwrap_or_default();
    let (peak_off, t_off, _, slip_off) = off.unwrap_or_default();
    Outcome {
        scenario: Scenario::Launch,
        metrics: vec![
            ("peak_slip_ratio_tcs_off", f64::from(peak_off)),
            ("peak_slip_ratio_tcs_on", f64::from(peak_on)),
            ("zero_to_100_kmh_s", nan_if_none(t_on)),
            ("zero_to_100_kmh_s_tcs_off", nan_if_none(t_off)),
            ("slip_phase_rpm", slip_on),
            ("slip_phase_rpm_tcs_off", slip_off),
            ("launch_rpm", f64::from(rpm(spec.launch_speed()))),
        ],
        samples,
        marks: Vec::new(),
        status,
    }
}

fn burnout(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    // A line lock holds the undriven axle's brakes: the front ones, or a front-wheel-drive
    // car's rear ones (its driven wheels are the front ones).
    let share = spec.drive_share();
    let fwd = share[0] + share[1] > 0.0 && share[2] + share[3] == 0.0;
    let car = with_spec(spec, |s| s.brakes.front_bias = if fwd { 0.0 } else { 1.0 });
    let (mut w, id) = open_world(&car, 200.0);
    w.settle(1.0, dt);
    let mut r = Run::new(w, id, dt, 3.0, progress);
    let p0 = r.pos();
    let input = DriverInput {
        throttle: 1.0,
        brake: 1.0,
        assists: gripline::Assists::OFF,
        ..Default::default()
    };
    while r.t < 3.0 {
        r.step(input);
    }
    let c = r.world.car(id);
    let share = c.car().spec().drive_share();
    let (mut surface, mut n) = (0.0f32, 0);
    for k in gripline::Corner::ALL {
        if share[k.index()] > 0.0 {
            surface += c.telemetry().wheels[k.index()].spin_rad_s * c.car().spec().wheel_radius(k);
            n += 1;
        }
    }
    let travel = (r.pos() - p0).length();
    let engine = rpm(c.telemetry().engine_speed_rad_s);
    r.finish(
        Scenario::Burnout,
        vec![
            (
                "wheel_surface_speed_m_s",
                f64::from(surface / n.max(1) as f32),
            ),
            ("car_travel_m", f64::from(travel)),
            ("rpm", f64::from(engine)),
        ],
    )
}

/// Heading of the car about the world's up axis (rad, positive left from −Z).
fn heading(r: &Run<'_>) -> f32 {
    let f = r.forward();
    (-f.x).atan2(-f.z)
}

fn handbrake_turn(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let (mut w, id) = open_world(spec, 400.0);
    w.settle(1.0, dt);
    w.set_forward_speed(id, 60.0 / 3.6);
    let mut r = Run::new(w, id, dt, 2.0, progress);
    let h0 = heading(&r);
    let (mut peak_slip, mut yaw, mut prev, mut at_90) = (0.0f32, 0.0f32, h0, None);
    while r.t < 2.0 {
        r.step(DriverInput {
            steer: 1.0,
            handbrake: 1.0,
            clutch: 1.0,
            assists: gripline::Assists::OFF,
            ..Default::default()
        });
        let h = heading(&r);
        // The heading change wrapped into [−π, π).
        yaw += (h - prev + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        prev = h;
        let v = r.body().linvel();
        let planar = Vec3::new(v.x, 0.0, v.z);
        if planar.length() > 1.0 {
            let f = r.forward();
            let slip = Vec3::new(f.x, 0.0, f.z).angle_between(planar);
            peak_slip = peak_slip.max(slip);
        }
        if at_90.is_none() && yaw.abs() >= std::f32::consts::FRAC_PI_2 {
            at_90 = Some(planar.length() * 3.6);
        }
    }
    r.finish(
        Scenario::HandbrakeTurn,
        vec![
            ("yaw_change_deg", f64::from(yaw.to_degrees())),
            ("peak_body_slip_deg", f64::from(peak_slip.to_degrees())),
            ("speed_at_90_deg_kmh", nan_if_none(at_90)),
        ],
    )
}

fn abs_brake_in_turn(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    const RADIUS: f32 = 60.0;
    let mut res = Vec::new();
    let mut status = Status::default();
    for abs in [true, false] {
        let car = with_spec(spec, |s| {
            s.assists.abs = abs;
            s.assists.esc = false;
        });
        let (mut w, id) = open_world(&car, 600.0);
        w.settle(1.0, dt);
        w.set_forward_speed(id, V100);
        let centre = Vec3::new(-RADIUS, 0.0, 0.0);
        let mut cb = |f: f32| progress((f + if abs { 0.0 } else { 1.0 }) * 0.5);
        let mut r = Run::new(w, id, dt, 6.0, &mut cb);
        let p0 = r.pos();
        let (mut dev, mut travel, mut last) = (0.0f32, 0.0f32, p0);
        while r.t < 15.0 {
            let p = r.pos();
            let rel = p - centre;
            let phi = (-rel.z).atan2(rel.x);
            let look = (0.6 * r.speed()).max(4.0);
            let phi_t = phi + look / RADIUS;
            let target = centre + RADIUS * Vec3::new(phi_t.cos(), 0.0, -phi_t.sin());
            r.step(DriverInput {
                brake: 1.0,
                steer: pursue(&r, target),
                ..Default::default()
            });
            let p = r.pos();
            travel += (p - last).length();
            last = p;
            let rel = p - centre;
            dev = dev.max((Vec3::new(rel.x, 0.0, rel.z).length() - RADIUS).abs());
            if r.speed().abs() < 0.05 {
                break;
            }
        }
        status = status.merge(r.status());
        let samples = std::mem::take(&mut r.samples);
        res.push((dev, travel, samples));
    }
    let (dev_off, travel_off, _) = res.pop().unwrap_or_default();
    let (dev_on, travel_on, samples) = res.pop().unwrap_or_default();
    Outcome {
        scenario: Scenario::AbsBrakeInTurn,
        metrics: vec![
            ("deviation_m_abs", f64::from(dev_on)),
            ("deviation_m_no_abs", f64::from(dev_off)),
            ("distance_m_abs", f64::from(travel_on)),
            ("distance_m_no_abs", f64::from(travel_off)),
        ],
        samples,
        marks: Vec::new(),
        status,
    }
}

fn split_mu(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    use gripline::spec::DifferentialKind;
    let kinds = [
        DifferentialKind::Open,
        DifferentialKind::LimitedSlip,
        DifferentialKind::Locked,
    ];
    let mut times = Vec::new();
    let mut keep = Vec::new();
    let mut wander = 0.0f32;
    let mut status = Status::default();
    for (n, kind) in kinds.into_iter().enumerate() {
        let car = with_spec(spec, |s| {
            let own = s.drivetrain.rear_differential.kind == DifferentialKind::LimitedSlip;
            let d = &mut s.drivetrain;
            for diff in [
                &mut d.front_differential,
                &mut d.rear_differential,
                &mut d.centre_differential,
            ] {
                if kind == DifferentialKind::LimitedSlip && !(own && diff.kind == kind) {
                    diff.preload_nm = 50.0;
                    diff.power_lock = 0.4;
                    diff.coast_lock = 0.4;
                }
                diff.kind = kind;
            }
        });
        let mut w = World::new();
        // Ice on the left (x < 0), asphalt on the right, 1 km long.
        w.add_fixed(
            ColliderBuilder::cuboid(100.0, 1.0, 500.0)
                .translation(Vec3::new(-100.0, -1.0, -400.0))
                .friction(0.1),
        );
        w.add_fixed(
            ColliderBuilder::cuboid(100.0, 1.0, 500.0)
                .translation(Vec3::new(100.0, -1.0, -400.0))
                .friction(1.0),
        );
        let options = CarOptions {
            surface: gripline_rapier::SurfaceFriction::Collider,
            ..Default::default()
        };
        let id = w.spawn_car(car.clone(), Vec3::ZERO, 0.0, options);
        w.settle(1.0, dt);
        let mut cb = |f: f32| progress((f + n as f32) / 3.0);
        let mut r = Run::new(w, id, dt, 20.0, &mut cb);
        let mut t50 = None;
        let mut pedal = 1.0;
        while r.t < 60.0 && t50.is_none() {
            wander = wander.max(r.pos().x.abs());
            let ahead = r.pos() + Vec3::NEG_Z * 6.0;
            // The driver aims 6 m ahead on the line and catches a yaw with opposite lock.
            let catch = 0.3 * r.body().angvel().y;
            r.step(DriverInput {
                throttle: pedal,
                steer: (pursue(&r, Vec3::new(0.0, 0.0, ahead.z)) - catch).clamp(-1.0, 1.0),
                assists: gripline::Assists::OFF,
                ..Default::default()
            });
            pedal = feathered(&r, pedal, 1.0, 0.05);
            // And lifts while the car yaws away from the line.
            if r.body().angvel().y.abs() > 0.1 {
                pedal = (pedal - 5.0 * dt).max(0.05);
            }
            if r.speed() >= 50.0 / 3.6 {
                t50 = Some(r.t);
            }
        }
        times.push(t50);
        status = status.merge(r.status());
        if kind == DifferentialKind::Locked {
            keep = std::mem::take(&mut r.samples);
        }
    }
    Outcome {
        scenario: Scenario::SplitMu,
        metrics: vec![
            ("zero_to_50_kmh_s_open", nan_if_none(times[0])),
            ("zero_to_50_kmh_s_limited_slip", nan_if_none(times[1])),
            ("zero_to_50_kmh_s_locked", nan_if_none(times[2])),
            ("max_off_line_m", f64::from(wander)),
        ],
        samples: keep,
        marks: Vec::new(),
        status,
    }
}

fn drift(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let target = spec.spec().arcade.drift_target_deg;
    let mut metrics = vec![("target_deg", f64::from(target))];
    let mut status = Status::default();
    let mut samples = Vec::new();
    for (k, on) in [true, false].into_iter().enumerate() {
        let (mut w, id) = open_world(spec, 600.0);
        w.settle(1.0, dt);
        w.set_forward_speed(id, 60.0 / 3.6);
        let mut cb = |f: f32| progress((f + k as f32) * 0.5);
        let mut r = Run::new(w, id, dt, 7.0, &mut cb);
        let (mut held, mut max_dev) = (0.0f32, 0.0f32);
        let mut lost = None;
        while r.t < 7.0 {
            // A second to throw it sideways (full lock and the handbrake), then no steering and a
            // steady throttle: what holds the slide is the assist.
            let kick = r.t < KICK_S;
            r.step(DriverInput {
                steer: if kick { 1.0 } else { 0.0 },
                handbrake: if kick { 1.0 } else { 0.0 },
                throttle: if kick { 0.0 } else { DRIFT_THROTTLE },
                arcade: Some(if on { 1.0 } else { 0.0 }),
                assists: gripline::Assists::OFF,
                ..Default::default()
            });
            if r.t >= 2.0 {
                let v = r.body().linvel();
                let (f, right) = (r.forward(), r.rot() * Vec3::X);
                let beta = (-v.dot(right)).atan2(v.dot(f)).to_degrees();
                let dev = (beta.abs() - target).abs();
                max_dev = max_dev.max(dev);
                if dev <= 5.0 {
                    held += dt;
                } else if lost.is_none() {
                    lost = Some(r.t - 2.0);
                }
            }
        }
        let st = r.status();
        if on {
            status = st;
            metrics.push(("held_s", f64::from(held)));
            metrics.push(("max_deviation_deg", f64::from(max_dev)));
            samples = std::mem::take(&mut r.samples);
        } else {
            metrics.push(("held_s_off", f64::from(held)));
            metrics.push(("lost_after_s_off", nan_if_none(lost)));
        }
    }
    Outcome {
        scenario: Scenario::Drift,
        metrics,
        samples,
        marks: Vec::new(),
        status,
    }
}

/// The drift scenario's steady throttle once the slide is set up.
const DRIFT_THROTTLE: f32 = 0.5;
/// How long the drift scenario's kick lasts (s).
const KICK_S: f32 = 1.2;

/// The lift-off-oversteer scenario's dial values.
/// The lift-off-oversteer scenario's road-wheel angle (degrees): the lock at a sports car's limit
/// at 80 km/h (the path's L/R of 3° at 0.95 g plus the front tyres' peak slip of 5–6°). Full lock
/// (34° on the project's cars) puts the front tyres far past their peak: the car ploughs (6.8°
/// of body slip on the Mustang), with no front grip left to pivot it when the driver lifts.
const LIFT_LOCK_DEG: f32 = 9.0;
/// ... and its throttle through the turn: a light one (below drift assist's
/// [`DRIFT_MIN_THROTTLE`](gripline::step::DRIFT_MIN_THROTTLE), so the turn is not a power slide).
const LIFT_THROTTLE: f32 = 0.25;
const LIFT_DIALS: [f32; 11] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

fn lift_off_oversteer(spec: &ValidCarSpec, dt: f32, progress: &mut dyn FnMut(f32)) -> Outcome {
    let mut slips = Vec::new();
    let mut recovers = Vec::new();
    let mut spun = Vec::new();
    let mut status = Status::default();
    let mut failed: Vec<String> = Vec::new();
    let mut samples = Vec::new();
    let n = LIFT_DIALS.len() as f32;
    let max_steer = spec.max_steer(gripline::Axle::Front).to_degrees();
    let lock = if max_steer > 0.0 {
        (LIFT_LOCK_DEG / max_steer).min(1.0)
    } else {
        0.0
    };
    for (k, d) in LIFT_DIALS.into_iter().enumerate() {
        let (mut w, id) = open_world(spec, 800.0);
        w.settle(1.0, dt);
        w.set_forward_speed(id, 80.0 / 3.6);
        let mut cb = |f: f32| progress((f + k as f32) / n);
        let mut r = Run::new(w, id, dt, 6.0, &mut cb);
        let (mut max_slip, mut recovered, mut span) = (0.0f32, None, false);
        while r.t < 6.0 {
            // A second at the limit on a light throttle, then lift: throttle off, wheel straight.
            let turning = r.t < 1.0;
            r.step(DriverInput {
                steer: if turning { lock } else { 0.0 },
                throttle: if turning { LIFT_THROTTLE } else { 0.0 },
                arcade: Some(d),
                assists: gripline::Assists::OFF,
                ..Default::default()
            });
            let v = r.body().linvel();
            let (f, right) = (r.forward(), r.rot() * Vec3::X);
            let flat = Vec3::new(v.x, 0.0, v.z);
            if flat.length() > 1.0 {
                let slip = (-v.dot(right)).atan2(v.dot(f)).to_degrees().abs();
                max_slip = max_slip.max(slip);
                span |= slip > 90.0;
                if !turning && recovered.is_none() && slip < 2.0 && r.body().angvel().y.abs() < 0.1
                {
                    recovered = Some(r.t - 1.0);
                }
            }
        }
        let st = r.status();
        if !st.ok() {
            // The first run that failed says what happened; the others are counted.
            if failed.is_empty() {
                status = st;
            }
            failed.push(format!("{d:.1}"));
        }
        slips.push(max_slip);
        recovers.push(recovered);
        spun.push(span);
        if k == 0 {
            samples = std::mem::take(&mut r.samples);
        }
    }
    let mut metrics: Vec<(&'static str, f64)> = Vec::new();
    const SLIP: [&str; 11] = [
        "max_body_slip_deg_0_0",
        "max_body_slip_deg_0_1",
        "max_body_slip_deg_0_2",
        "max_body_slip_deg_0_3",
        "max_body_slip_deg_0_4",
        "max_body_slip_deg_0_5",
        "max_body_slip_deg_0_6",
        "max_body_slip_deg_0_7",
        "max_body_slip_deg_0_8",
        "max_body_slip_deg_0_9",
        "max_body_slip_deg_1_0",
    ];
    const REC: [&str; 11] = [
        "recover_s_0_0",
        "recover_s_0_1",
        "recover_s_0_2",
        "recover_s_0_3",
        "recover_s_0_4",
        "recover_s_0_5",
        "recover_s_0_6",
        "recover_s_0_7",
        "recover_s_0_8",
        "recover_s_0_9",
        "recover_s_1_0",
    ];
    for k in 0..LIFT_DIALS.len() {
        metrics.push((SLIP[k], f64::from(slips[k])));
        metrics.push((REC[k], nan_if_none(recovers[k])));
    }
    if !failed.is_empty() {
        status = status.with_note(format!(
            "that was at dial {}; {} of the {} runs failed (dial {})",
            failed[0],
            failed.len(),
            LIFT_DIALS.len(),
            failed.join(", ")
        ));
    }
    metrics.push(("spun_at_0", if spun[0] { 1.0 } else { 0.0 }));
    metrics.push(("spun_at_1", if spun[10] { 1.0 } else { 0.0 }));
    Outcome {
        scenario: Scenario::LiftOffOversteer,
        metrics,
        samples,
        marks: Vec::new(),
        status,
    }
}

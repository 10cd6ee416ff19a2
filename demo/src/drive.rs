//! Spawning and driving the car: keyboard (and gamepad) with racing-game smoothing, the scripted
//! autodrive, reset onto the road, cycling car files.

use bevy::prelude::*;
use gripline::{DriverInput, Selector};
use gripline_bevy::{CarInput, CarTelemetry, GriplineCar, GriplineCarState, GriplineSet};

use crate::physics::{stop, Stoppable};
use crate::scene::{Road, START};
use crate::Args;

/// The demo's drive logic.
pub struct DrivePlugin;

impl Plugin for DrivePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Driver>()
            .add_systems(Startup, spawn_first_car.after(crate::setup_world))
            .add_systems(Update, (keys, reset_and_cycle))
            .add_systems(FixedUpdate, drive.before(GriplineSet::Sense));
        #[cfg(feature = "gamepad")]
        app.add_systems(Update, gamepad.after(keys));
    }
}

/// Where the car started (for the headless report).
#[derive(Resource, Clone, Copy)]
pub struct StartPose(pub Transform);

/// Which car file is driven, and the smoothed controls.
#[derive(Resource, Default)]
pub struct Driver {
    /// Index into `car_files()`.
    pub car_index: usize,
    /// Asset path of the current car.
    pub car_path: String,
    /// Smoothed steering, −1..1.
    pub steer: f32,
    /// Raw key state.
    keys: KeyState,
    /// Time (s) since the autodrive began.
    auto_t: f32,
    /// Reverse engaged by holding brake at a standstill.
    reverse: bool,
    /// When the scripted handbrake turn turned in (s since the autodrive began).
    turn_at: Option<f32>,
    /// The script's handbrake.
    auto_handbrake: bool,
    /// Analog pedals and steering from a gamepad (throttle, brake, steer left, handbrake).
    pad: Option<(f32, f32, f32, bool)>,
    /// The player switched the car's assists (ABS, TCS, ESC) off with X.
    pub assists_off: bool,
    /// `Some(n)`: the player shifts (E/Q, a gamepad's shoulder buttons) and holds gear n;
    /// `None`: the gearbox shifts itself (an automatic, or a manual by the auto-shift assist).
    pub manual_gear: Option<u8>,
    /// Shifts asked for since the last physics step: +1 up, −1 down.
    shifts: i8,
    /// The arcade dial the player chose (P cycles the presets, the tuning window's slider sets
    /// any value); `None`: the car file's own.
    pub dial: Option<f32>,
    /// M (or the gamepad's North button) switches between shifting by hand and by itself.
    toggle_manual: bool,
}

impl Driver {
    /// The arcade dial's HUD text: empty for `sim` (the car file's own dial), else the preset's
    /// name (or `arcade` and the value the tuning window set), and the arcade assists acting now.
    pub fn arcade_label(&self, acting: &gripline::ArcadeTelemetry) -> String {
        let Some(dial) = self.dial else {
            return String::new();
        };
        let name = ARCADE_PRESETS
            .iter()
            .find(|p| p.1 == Some(dial))
            .map_or("arcade", |p| p.0);
        let names = [
            (acting.air_control, "air control"),
            (acting.self_righting, "righting"),
            (acting.drift, "drift"),
            (acting.stability, "stability"),
            (acting.steering_help, "steering"),
        ];
        let on: Vec<&str> = names.iter().filter(|n| n.0).map(|n| n.1).collect();
        if on.is_empty() {
            format!("  {name} {dial:.2}")
        } else {
            format!("  {name} {dial:.2}: {}", on.join(", "))
        }
    }
    /// The next preset after the current dial (P): `sim`, `sport`, `arcade`, then `sim` again;
    /// a dial the tuning window set goes on to the next preset above it.
    pub fn next_preset(&mut self) {
        let at = self.dial.unwrap_or(-1.0);
        self.dial = ARCADE_PRESETS
            .iter()
            .filter_map(|p| p.1)
            .find(|&d| d > at)
            .or(ARCADE_PRESETS[0].1);
    }
    /// What the HUD shows for the gearbox: `M3  shifted by hand` by the player, `D3  automatic`,
    /// `D3  manual, auto-shift` (a manual box shifted by the auto-shift assist), `R`, `N`.
    pub fn gear_label(&self, gear: gripline::Gear, automatic: bool) -> String {
        use gripline::Gear;
        match (gear, self.manual_gear) {
            (Gear::Reverse, _) => "R".to_string(),
            (Gear::Neutral, _) => "N".to_string(),
            (Gear::Forward(n), Some(_)) => format!("M{n}  shifted by hand"),
            (Gear::Forward(n), None) if automatic => format!("D{n}  automatic"),
            (Gear::Forward(n), None) => format!("D{n}  manual, auto-shift"),
        }
    }
}

/// The arcade presets P cycles through: `sim` leaves the car file's dial (0 unless the file
/// sets one), `sport` turns every arcade assist to half, `arcade` to full
/// (`gripline::spec::ArcadeSpec`). They are in rising order ([`Driver::next_preset`]).
pub const ARCADE_PRESETS: [(&str, Option<f32>); 3] =
    [("sim", None), ("sport", Some(0.5)), ("arcade", Some(1.0))];

#[derive(Default, Clone, Copy)]
struct KeyState {
    up: bool,
    down: bool,
    left: bool,
    right: bool,
    brake: bool,
    handbrake: bool,
}

/// Marks the driven car.
#[derive(Component)]
pub struct PlayerCar;

fn spawn_car(commands: &mut Commands, assets: &AssetServer, path: &str, at: Transform) {
    commands.spawn((
        GriplineCar::from_asset(assets.load(path.to_string())),
        at,
        Visibility::default(),
        PlayerCar,
        Name::new(path.to_string()),
    ));
}

fn spawn_first_car(
    mut commands: Commands,
    assets: Res<AssetServer>,
    args: Res<Args>,
    road: Res<Road>,
    mut driver: ResMut<Driver>,
) {
    let files = crate::car_files();
    let path = args
        .car
        .clone()
        .unwrap_or_else(|| "cars/mustang-gt-2015.toml".to_string());
    driver.car_index = files.iter().position(|f| *f == path).unwrap_or(0);
    driver.car_path = path.clone();
    // The headless lap start begins on the road before its first bend; a player starts on the test area.
    let at = if args.autodrive == Some(crate::Autodrive::Road) {
        let i = road
            .points
            .iter()
            .position(|p| p.z < crate::scene::ROAD_START.z)
            .unwrap_or(0);
        Transform::from_translation(road.points[i] + Vec3::Y * 0.1)
            .looking_to(road.tangent(i), Vec3::Y)
    } else {
        Transform::from_translation(START)
    };
    commands.insert_resource(StartPose(at));
    spawn_car(&mut commands, &assets, &path, at);
}

/// Right trigger throttle, left trigger brake, left stick steers, South (A/Cross) handbrake;
/// right and left shoulder buttons shift up and down, North (Y/Triangle) switches between
/// shifting by hand and by itself.
#[cfg(feature = "gamepad")]
fn gamepad(pads: Query<&Gamepad>, mut driver: ResMut<Driver>) {
    if let Some(g) = pads.iter().next() {
        if g.just_pressed(GamepadButton::RightTrigger) {
            driver.shifts = driver.shifts.saturating_add(1);
        }
        if g.just_pressed(GamepadButton::LeftTrigger) {
            driver.shifts = driver.shifts.saturating_sub(1);
        }
        if g.just_pressed(GamepadButton::North) {
            driver.toggle_manual = true;
        }
    }
    driver.pad = pads.iter().next().map(|g| {
        let steer = -g.get(GamepadAxis::LeftStickX).unwrap_or(0.0);
        let throttle = g.get(GamepadButton::RightTrigger2).unwrap_or(0.0);
        let brake = g.get(GamepadButton::LeftTrigger2).unwrap_or(0.0);
        (throttle, brake, steer, g.pressed(GamepadButton::South))
    });
}

fn keys(
    input: Res<ButtonInput<KeyCode>>,
    mut driver: ResMut<Driver>,
    mut exit: MessageWriter<AppExit>,
    args: Res<Args>,
) {
    let k = &mut driver.keys;
    k.up = input.any_pressed([KeyCode::KeyW, KeyCode::ArrowUp]);
    k.down = input.any_pressed([KeyCode::KeyS, KeyCode::ArrowDown]);
    k.left = input.any_pressed([KeyCode::KeyA, KeyCode::ArrowLeft]);
    k.right = input.any_pressed([KeyCode::KeyD, KeyCode::ArrowRight]);
    k.handbrake = input.pressed(KeyCode::Space);
    k.brake = input.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    if input.just_pressed(KeyCode::KeyX) {
        driver.assists_off = !driver.assists_off;
    }
    if input.any_just_pressed([KeyCode::KeyE, KeyCode::PageUp]) {
        driver.shifts = driver.shifts.saturating_add(1);
    }
    if input.any_just_pressed([KeyCode::KeyQ, KeyCode::PageDown]) {
        driver.shifts = driver.shifts.saturating_sub(1);
    }
    if input.just_pressed(KeyCode::KeyM) {
        driver.toggle_manual = true;
    }
    if input.just_pressed(KeyCode::KeyP) {
        driver.next_preset();
    }
    // Esc ends the native demo; a page is closed by its browser.
    if input.just_pressed(KeyCode::Escape)
        && args.frames.is_none()
        && cfg!(not(target_arch = "wasm32"))
    {
        exit.write(AppExit::Success);
    }
}

/// The scripted handbrake turn on the test area: (throttle, brake, steer, handbrake). Up to
/// 50 km/h straight, then full left lock with the handbrake (clutch in) for 1.5 s, then brake.
fn handbrake_script(t: f32, speed: f32, turn_at: &mut Option<f32>) -> (f32, f32, f32, bool) {
    if turn_at.is_none() && speed > 50.0 / 3.6 {
        *turn_at = Some(t);
    }
    match *turn_at {
        None => (1.0, 0.0, 0.0, false),
        Some(t0) if t < t0 + 1.5 => (0.0, 0.0, 1.0, true),
        Some(_) => (0.0, 1.0, 0.0, false),
    }
}

/// The scripted lap start's pedals: full throttle, a lift for the first bend, a brake.
fn autodrive_pedals(t: f32) -> (f32, f32) {
    if t < 2.0 {
        (1.0, 0.0)
    } else if t < 3.4 {
        (0.25, 0.0)
    } else {
        (0.0, 1.0)
    }
}

/// Steering along the road: pure pursuit of a point 12 m ahead on the centre line.
fn pursue_road(road: &Road, at: &Transform, wheelbase: f32, max_steer: f32) -> f32 {
    let i = road.nearest(at.translation);
    let ahead = (i + 6).min(road.points.len() - 1);
    let local = at.rotation.inverse() * (road.points[ahead] - at.translation);
    let (fwd, left) = (-local.z, -local.x);
    let l = (fwd * fwd + left * left).sqrt().max(1.0);
    let delta = libm::atanf(2.0 * wheelbase * libm::sinf(libm::atan2f(left, fwd)) / l);
    (delta / max_steer).clamp(-1.0, 1.0)
}

fn drive(
    mut driver: ResMut<Driver>,
    args: Res<Args>,
    time: Res<Time>,
    road: Option<Res<Road>>,
    mut cars: Query<
        (
            &mut CarInput,
            &CarTelemetry,
            &Transform,
            Option<&GriplineCarState>,
        ),
        With<PlayerCar>,
    >,
) {
    let dt = time.delta_secs();
    let Ok((mut input, tel, at, car)) = cars.single_mut() else {
        return;
    };
    let speed = tel.0.speed_m_s;
    driver.auto_handbrake = false;
    // Shifting by hand: the first shift (or M) takes over from the gear the box is in.
    let gears = car.map_or(1, |c| c.core().spec().gear_ratios().len()) as u8;
    let current = tel.0.gear.number().clamp(1, gears.max(1) as i32) as u8;
    if std::mem::take(&mut driver.toggle_manual) {
        driver.manual_gear = match driver.manual_gear {
            Some(_) => None,
            None => Some(current),
        };
    }
    let shifts = std::mem::take(&mut driver.shifts);
    if shifts != 0 {
        let from = driver.manual_gear.unwrap_or(current);
        let to = (i32::from(from) + i32::from(shifts)).clamp(1, i32::from(gears.max(1)));
        driver.manual_gear = Some(to as u8);
    }
    let (throttle_key, brake_key, steer_target) =
        if args.autodrive == Some(crate::Autodrive::Handbrake) {
            driver.auto_t += dt;
            let t = driver.auto_t;
            let (th, b, st, hb) = handbrake_script(t, speed, &mut driver.turn_at);
            driver.auto_handbrake = hb;
            (th, b, st)
        } else if args.autodrive.is_some() {
            driver.auto_t += dt;
            let (t, b) = autodrive_pedals(driver.auto_t);
            let steer = match (&road, car.map(|c| c.core())) {
                (Some(road), Some(core)) => {
                    let s = core.spec();
                    let max = s
                        .spec()
                        .axles
                        .front
                        .max_steer_deg
                        .unwrap_or(35.0)
                        .to_radians();
                    pursue_road(road, at, s.wheelbase(), max)
                }
                _ => 0.0,
            };
            (t, b, steer)
        } else {
            let k = driver.keys;
            let steer = (k.left as i32 - k.right as i32) as f32;
            let (t, b, s) = (k.up as u8 as f32, k.down as u8 as f32, steer);
            match driver.pad {
                // The stronger of pad and keys wins, so either works at any time.
                Some((pt, pb, ps, _)) => (t.max(pt), b.max(pb), if s != 0.0 { s } else { ps }),
                None => (t, b, s),
            }
        };
    // Arcade reverse: hold brake at a standstill to engage reverse; throttle to go forward again.
    if args.autodrive.is_none() {
        if brake_key > 0.0 && speed.abs() < 0.5 {
            driver.reverse = true;
        } else if throttle_key > 0.0 && speed > -0.5 {
            driver.reverse = false;
        }
    }
    if driver.reverse && driver.manual_gear.is_some() {
        // Forward again from reverse starts in first.
        driver.manual_gear = Some(1);
    }
    let (throttle, brake) = if driver.reverse {
        (brake_key, throttle_key)
    } else {
        (throttle_key, brake_key)
    };
    // Speed-sensitive steering with a rate limit, as racing games do: full lock when parking,
    // less at speed; turning in at 2.5/s, returning at 4/s.
    let limit = 1.0 / (1.0 + (speed.abs() / 22.0).powi(2));
    let target = steer_target * limit;
    let rate = if target.abs() < driver.steer.abs() || target * driver.steer < 0.0 {
        4.0
    } else {
        2.5
    };
    let delta = (target - driver.steer).clamp(-rate * dt, rate * dt);
    driver.steer += delta;
    let k = driver.keys;
    let handbrake = k.handbrake || driver.pad.is_some_and(|p| p.3) || driver.auto_handbrake;
    input.0 = DriverInput {
        throttle,
        brake: if k.brake { 1.0 } else { brake },
        steer: driver.steer,
        handbrake: if handbrake { 1.0 } else { 0.0 },
        // A handbrake turn is done with the clutch in, so the engine does not fight it.
        clutch: if handbrake { 1.0 } else { 0.0 },
        selector: match (driver.reverse, driver.manual_gear) {
            (true, _) => Selector::Reverse,
            (false, Some(n)) => Selector::Manual(n),
            (false, None) => Selector::Drive,
        },
        assists: if driver.assists_off {
            gripline::Assists::OFF
        } else {
            gripline::Assists::default()
        },
        arcade: driver.dial,
        ..Default::default()
    };
}

fn reset_and_cycle(
    mut commands: Commands,
    input: Res<ButtonInput<KeyCode>>,
    assets: Res<AssetServer>,
    road: Option<Res<Road>>,
    mut driver: ResMut<Driver>,
    mut cars: Query<(Entity, &mut Transform, &mut GriplineCarState, Stoppable), With<PlayerCar>>,
) {
    if input.just_pressed(KeyCode::KeyR) {
        if let (Ok((_, mut t, mut car, v)), Some(road)) = (cars.single_mut(), road) {
            // Back onto the nearest road point, facing along the road, at rest.
            let i = road.nearest(t.translation);
            let p = road.points[i];
            let dir = road.tangent(i);
            let h = car.core().spec().cg_height();
            *t = Transform::from_translation(p + Vec3::Y * (h + 0.3)).looking_to(dir, Vec3::Y);
            stop(v);
            car.reset_state();
            driver.reverse = false;
        }
    }
    if input.just_pressed(KeyCode::Tab) {
        let files = crate::car_files();
        if files.is_empty() {
            return;
        }
        let mut at = Transform::from_translation(START);
        for (e, t, _, _) in &cars {
            at = Transform::from_translation(t.translation - Vec3::Y * 0.5)
                .with_rotation(t.rotation);
            commands.entity(e).despawn();
        }
        driver.car_index = (driver.car_index + 1) % files.len();
        driver.car_path = files[driver.car_index].clone();
        info!("driving {}", driver.car_path);
        spawn_car(&mut commands, &assets, &driver.car_path.clone(), at);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P cycles sim → sport → arcade → sim; a dial the tuning window set goes on to the next
    /// preset above it; the HUD names the preset, or `arcade` and the value, and the assists
    /// acting.
    #[test]
    fn presets_cycle_and_the_hud_names_the_acting_assists() {
        let mut d = Driver::default();
        let none = gripline::ArcadeTelemetry::default();
        assert_eq!(d.arcade_label(&none), "");
        d.next_preset();
        assert_eq!(d.dial, Some(0.5));
        assert_eq!(d.arcade_label(&none), "  sport 0.50");
        d.next_preset();
        assert_eq!(d.dial, Some(1.0));
        let acting = gripline::ArcadeTelemetry {
            drift: true,
            steering_help: true,
            ..Default::default()
        };
        assert_eq!(d.arcade_label(&acting), "  arcade 1.00: drift, steering");
        d.next_preset();
        assert_eq!(d.dial, None);
        d.dial = Some(0.3);
        assert_eq!(d.arcade_label(&none), "  arcade 0.30");
        d.next_preset();
        assert_eq!(d.dial, Some(0.5));
    }
}

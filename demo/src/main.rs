//! The gripline driving demo: a real car on a mountain road.
//!
//! `cargo run --release` (from the workspace root) starts it with the Ford Mustang GT, the
//! paper's demo car; `-- --car cars/boxster-s-2004.toml` picks another car file, Tab cycles
//! through `cars/`. Headless: `--frames N --screenshot FILE --autodrive` drives a scripted lap
//! start (`--autodrive handbrake`: a handbrake turn on the test area) and writes a PNG of the last
//! frame plus one JSON line of telemetry on stdout.

#[cfg(feature = "audio")]
mod audio;
mod drive;
mod effects;
mod ghost;
mod panels;
mod physics;
mod scene;
mod view;
#[cfg(target_arch = "wasm32")]
mod web;

/// The car files in `cars/` at build time (`CAR_FILES`; the web build's list).
#[cfg(target_arch = "wasm32")]
mod built {
    include!(concat!(env!("OUT_DIR"), "/cars.rs"));
}

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use bevy::time::TimeUpdateStrategy;
use bevy::window::WindowResolution;

/// The tests' heap counter (the effects' ten-minute memory test reads it).
#[cfg(test)]
#[global_allocator]
static HEAP: &stats_alloc::StatsAlloc<std::alloc::System> = &stats_alloc::INSTRUMENTED_SYSTEM;

/// The workspace root (car files are assets relative to it).
fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Command-line options.
#[derive(Resource, Debug, Clone, Default)]
pub struct Args {
    /// Car file, relative to the workspace root.
    pub car: Option<String>,
    /// Exit after this many frames.
    pub frames: Option<u32>,
    /// Write a screenshot of the last frame here.
    pub screenshot: Option<PathBuf>,
    /// Drive a script instead of the keyboard.
    pub autodrive: Option<Autodrive>,
    /// Skid marks and smoke off (for slow machines, and to measure what they cost).
    pub no_effects: bool,
    /// Headless: the window's size in pixels (960×540 unless given).
    pub size: Option<(u32, u32)>,
    /// Headless: physics steps of 1/60 s per drawn frame (1 unless given), so a slow software
    /// renderer draws fewer frames of the same drive.
    pub steps_per_frame: Option<u32>,
    /// Record the first this many seconds of the drive and replay them as the ghost car from
    /// then on (what G does by hand; for a screenshot with the ghost).
    pub ghost: Option<f32>,
    /// The physics engine: Rapier (the default) or Avian (native builds).
    pub physics: physics::Physics,
}

/// The scripted drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autodrive {
    /// The lap start: up the road from before its first bend.
    Road,
    /// A handbrake turn on the test area at 50 km/h.
    Handbrake,
}

const USAGE: &str = "usage: gripline-demo [--car FILE.toml] [--frames N] [--screenshot FILE.png] \
                     [--autodrive [road|handbrake]] [--no-effects] [--size WxH] [--steps-per-frame N] \
                     [--ghost SECONDS] [--physics rapier|avian]";

fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = args.into_iter().peekable();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--car" => a.car = Some(it.next().ok_or("--car needs a file")?),
            "--frames" => {
                let v = it.next().ok_or("--frames needs a number")?;
                a.frames = Some(
                    v.parse()
                        .map_err(|_| format!("--frames: `{v}` is not a whole number"))?,
                );
            }
            "--screenshot" => {
                a.screenshot = Some(PathBuf::from(it.next().ok_or("--screenshot needs a file")?))
            }
            "--autodrive" => {
                a.autodrive = Some(match it.peek().map(String::as_str) {
                    Some("handbrake") => {
                        it.next();
                        Autodrive::Handbrake
                    }
                    Some("road") => {
                        it.next();
                        Autodrive::Road
                    }
                    _ => Autodrive::Road,
                })
            }
            "--no-effects" => a.no_effects = true,
            "--size" => {
                let v = it.next().ok_or("--size needs WxH")?;
                let bad = || format!("--size: `{v}` is not WxH (e.g. 640x360)");
                let (w, h) = v.split_once('x').ok_or_else(bad)?;
                let (w, h): (u32, u32) =
                    (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
                if !(64..=8192).contains(&w) || !(64..=8192).contains(&h) {
                    return Err(format!("--size: {w}x{h} is outside 64..8192 pixels a side"));
                }
                a.size = Some((w, h));
            }
            "--steps-per-frame" => {
                let v = it.next().ok_or("--steps-per-frame needs a number")?;
                let n: u32 = v
                    .parse()
                    .map_err(|_| format!("--steps-per-frame: `{v}` is not a whole number"))?;
                if !(1..=8).contains(&n) {
                    return Err(format!("--steps-per-frame: {n} is outside 1..=8"));
                }
                a.steps_per_frame = Some(n);
            }
            "--physics" => {
                let v = it.next().ok_or("--physics needs rapier or avian")?;
                a.physics = physics::Physics::parse(&v)?;
            }
            "--ghost" => {
                let v = it.next().ok_or("--ghost needs a number of seconds")?;
                let s: f32 = v
                    .parse()
                    .map_err(|_| format!("--ghost: `{v}` is not a number of seconds"))?;
                if !(0.1..=600.0).contains(&s) {
                    return Err(format!("--ghost: {s} s is outside 0.1..600"));
                }
                a.ghost = Some(s);
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    Ok(a)
}

/// Car files in `cars/`, as asset paths, sorted (on the web: those of the build).
#[cfg(target_arch = "wasm32")]
pub fn car_files() -> Vec<String> {
    built::CAR_FILES.iter().map(|s| s.to_string()).collect()
}

/// Car files in `cars/`, as asset paths, sorted.
#[cfg(not(target_arch = "wasm32"))]
pub fn car_files() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(workspace().join("cars"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .filter_map(|p| {
                    p.file_name()
                        .map(|n| format!("cars/{}", n.to_string_lossy()))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// On the web a `--car` (`?car=`) must be one of the build's car files.
#[cfg(target_arch = "wasm32")]
fn asset_path(car: &str) -> Result<String, String> {
    if built::CAR_FILES.contains(&car) {
        Ok(car.to_string())
    } else {
        Err(format!(
            "car `{car}` is not one of {}",
            built::CAR_FILES.join(", ")
        ))
    }
}

/// The asset source of a car file outside the checkout: `car://FILE`, rooted at its folder.
#[cfg(not(target_arch = "wasm32"))]
const OUTSIDE_SOURCE: &str = "car";

/// Turns a `--car` path (relative to the current folder or absolute) into an asset path: the
/// path from the checkout's root for a file inside it, else `car://FILE` on an asset source
/// rooted at the file's folder (returned too, for `main` to register; hot reload works there
/// as well).
#[cfg(not(target_arch = "wasm32"))]
fn asset_path(car: &str) -> Result<(String, Option<std::path::PathBuf>), String> {
    let p = Path::new(car);
    let abs = std::fs::canonicalize(p).map_err(|e| format!("--car {car}: {e}"))?;
    let root = std::fs::canonicalize(workspace()).map_err(|e| e.to_string())?;
    gripline::load_car_file(&abs).map_err(|e| e.to_string())?;
    if let Ok(r) = abs.strip_prefix(&root) {
        return Ok((r.to_string_lossy().replace('\\', "/"), None));
    }
    let (Some(dir), Some(file)) = (abs.parent(), abs.file_name()) else {
        return Err(format!("--car {car}: not a file"));
    };
    Ok((
        format!("{OUTSIDE_SOURCE}://{}", file.to_string_lossy()),
        Some(dir.to_path_buf()),
    ))
}

fn has_display() -> bool {
    if cfg!(target_os = "linux") {
        std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some()
    } else {
        true
    }
}

/// Says why the demo cannot start, and stops.
fn fail(message: &str, code: i32) -> ! {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = code;
        web::fail(message);
        panic!("gripline-demo: {message}");
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        eprintln!("gripline-demo: {message}");
        std::process::exit(code);
    }
}

/// Writes the headless run's telemetry line (stdout; on the web the console and `#telemetry`).
fn report(line: &str) {
    #[cfg(target_arch = "wasm32")]
    web::report(line);
    #[cfg(not(target_arch = "wasm32"))]
    println!("{line}");
}

/// The demo's options: the command line, or on the web the page URL's query.
fn raw_args() -> Vec<String> {
    #[cfg(target_arch = "wasm32")]
    return web::query_args();
    #[cfg(not(target_arch = "wasm32"))]
    std::env::args().skip(1).collect()
}

fn main() {
    let mut args = match parse_args(raw_args()) {
        Ok(a) => a,
        Err(e) => fail(&e, 2),
    };
    #[cfg(not(target_arch = "wasm32"))]
    let mut outside = None;
    if let Some(car) = &args.car {
        match asset_path(car) {
            #[cfg(not(target_arch = "wasm32"))]
            Ok((p, dir)) => {
                args.car = Some(p);
                outside = dir;
            }
            #[cfg(target_arch = "wasm32")]
            Ok(p) => args.car = Some(p),
            Err(e) => fail(&e, 2),
        }
    }
    if !has_display() {
        fail(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset); to run headless: \
             xvfb-run -a cargo run --release -- --frames 300 --screenshot shot.png --autodrive",
            3,
        );
    }
    let headless = args.frames.is_some();
    let mut app = App::new();
    // A car file outside the checkout gets its own asset source, before the asset plugin.
    #[cfg(not(target_arch = "wasm32"))]
    if let Some(dir) = &outside {
        use bevy::asset::io::AssetSourceBuilder;
        use bevy::asset::AssetApp;
        app.register_asset_source(
            OUTSIDE_SOURCE,
            AssetSourceBuilder::platform_default(&dir.to_string_lossy(), None),
        );
    }
    app.add_plugins(
        DefaultPlugins
            .set(asset_plugin(headless))
            .set(WindowPlugin {
                primary_window: Some(window(headless, args.size)),
                ..default()
            })
            .set(bevy::log::LogPlugin {
                // Under Xvfb, winit and the software renderer warn about the virtual display
                // and the missing GPU: expected there, noise in a headless run's output.
                filter: if headless {
                    format!(
                        "{},winit=error,bevy_render::renderer=error,bevy_egui::render=error",
                        bevy::log::DEFAULT_FILTER
                    )
                } else {
                    bevy::log::DEFAULT_FILTER.to_string()
                },
                ..default()
            }),
    )
    .insert_resource(Time::<Fixed>::from_hz(60.0));
    args.physics.add_plugins(&mut app);
    app.insert_resource(args.physics)
        .add_plugins(bevy_egui::EguiPlugin::default())
        .insert_resource(ClearColor(Color::srgb(0.55, 0.72, 0.92)))
        .insert_resource(args.clone())
        .add_plugins((
            drive::DrivePlugin,
            view::ViewPlugin,
            panels::PanelsPlugin,
            ghost::GhostPlugin,
            effects::EffectsPlugin {
                enabled: !args.no_effects,
            },
        ))
        .add_systems(Startup, setup_world);
    #[cfg(feature = "audio")]
    app.add_plugins(audio::AudioPlugin);
    #[cfg(target_arch = "wasm32")]
    app.add_systems(Update, web_first_frame);
    if headless {
        // One frame = a fixed number of physics steps, so the scripted drive does the same
        // whatever the renderer's speed.
        let steps = args.steps_per_frame.unwrap_or(1);
        app.insert_resource(TimeUpdateStrategy::ManualDuration(
            std::time::Duration::from_secs_f64(f64::from(steps) / 60.0),
        ));
        app.add_systems(Update, headless_frames);
    }
    app.run();
}

/// Car files are assets: from the workspace root natively (edits re-apply while the demo runs),
/// fetched next to the page on the web (no `.meta` files there, and no hot reload).
fn asset_plugin(headless: bool) -> AssetPlugin {
    if cfg!(target_arch = "wasm32") {
        AssetPlugin {
            file_path: ".".into(),
            meta_check: bevy::asset::AssetMetaCheck::Never,
            watch_for_changes_override: Some(false),
            ..default()
        }
    } else {
        AssetPlugin {
            file_path: workspace().to_string_lossy().into_owned(),
            watch_for_changes_override: Some(!headless),
            ..default()
        }
    }
}

/// The window: on the web the page's `#gripline` canvas, filling its parent.
fn window(headless: bool, size: Option<(u32, u32)>) -> Window {
    let title = "gripline — mountain road".to_string();
    if cfg!(target_arch = "wasm32") {
        Window {
            title,
            canvas: Some("#gripline".into()),
            fit_canvas_to_parent: true,
            // Arrow keys, Space and Tab drive the car instead of scrolling the page.
            prevent_default_event_handling: true,
            ..default()
        }
    } else {
        Window {
            title,
            // Headless frames go through a software renderer: keep them smaller.
            resolution: if headless {
                let (w, h) = size.unwrap_or((960, 540));
                WindowResolution::new(w, h)
            } else {
                WindowResolution::new(1280, 720)
            },
            ..default()
        }
    }
}

pub(crate) fn setup_world(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    physics: Option<Res<physics::Physics>>,
) {
    let physics = physics.map_or(physics::Physics::default(), |p| *p);
    let road = scene::build(&mut commands, &mut meshes, &mut materials, physics);
    commands.insert_resource(road);
    commands.spawn((
        DirectionalLight {
            illuminance: 9000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(120.0, 200.0, 80.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 500.0,
        ..default()
    });
}

/// `gripline::sandbox::reference_drive` of the Mustang: the same number natively and in a
/// browser means the same physics, bit for bit.
fn reference_drive_hash() -> u64 {
    const MUSTANG: &str = include_str!("../../cars/mustang-gt-2015.toml");
    gripline::load_car_str(MUSTANG, "cars/mustang-gt-2015.toml")
        .map_or(0, gripline::sandbox::reference_drive)
}

/// On the web, the first drawn frame takes the loading indicator down.
#[cfg(target_arch = "wasm32")]
fn web_first_frame(mut frames: Local<u32>) {
    *frames += 1;
    if *frames == 2 {
        web::first_frame();
    }
}

/// What the screenshot frame showed: each tyre's lower part (70 % of its radius below the wheel
/// centre, under the body's sills) in the viewport (pixels; `None` when behind the camera).
#[derive(Default)]
struct Shot {
    wheels_px: Vec<Option<Vec2>>,
    /// Mean wall time per frame (ms).
    frame_ms: f64,
}

/// What the effects did, for the headless report: skid marks, event counts, rear slides, smoke.
type EffectsReport<'w, 's> = (
    Res<'w, effects::SkidMarks>,
    Res<'w, effects::EventCounts>,
    Res<'w, effects::RearSlides>,
    Query<'w, 's, &'static effects::Puff>,
    Res<'w, effects::Smoke>,
);

/// Counts frames in headless mode: screenshot near the end, telemetry and exit at the end.
#[allow(clippy::too_many_arguments)]
fn headless_frames(
    mut commands: Commands,
    args: Res<Args>,
    mut frame: Local<u32>,
    mut shot: Local<Shot>,
    mut clock: Local<Option<(u32, bevy::platform::time::Instant)>>,
    cars: Query<(&Transform, &gripline_bevy::CarTelemetry), With<gripline_bevy::GriplineCar>>,
    start: Option<Res<drive::StartPose>>,
    (marks, counts, slides, puffs, smoke): EffectsReport,
    camera: Query<(&Camera, &GlobalTransform), With<Camera3d>>,
    wheels: Query<(&GlobalTransform, &gripline_bevy::WheelVisual)>,
    states: Query<&gripline_bevy::GriplineCarState>,
    hud: Query<(&Text, &view::HudText)>,
    mut time: ResMut<Time<Virtual>>,
    mut exit: MessageWriter<AppExit>,
) {
    *frame += 1;
    let Some(total) = args.frames else { return };
    // Wall time per frame, from frame 30 (after start-up and shader compilation) to the last.
    if *frame == total.min(30) || *frame == total {
        match *clock {
            None => *clock = Some((*frame, bevy::platform::time::Instant::now())),
            Some((f0, t0)) if f0 < *frame => {
                shot.frame_ms = t0.elapsed().as_secs_f64() * 1000.0 / f64::from(*frame - f0);
            }
            Some(_) => {}
        }
    }
    if std::env::var_os("GRIPLINE_DEMO_TRACE").is_some() && (*frame).is_multiple_of(10) {
        if let Some((t, tel)) = cars.iter().next() {
            let up = t.rotation * Vec3::Y;
            eprintln!(
                "trace frame {} pos {:.2?} up {:.2?} speed {:.1} grounded {}",
                *frame, t.translation, up, tel.0.speed_m_s, tel.0.grounded_wheels
            );
        }
    }
    if *frame == total {
        // The world stops here: the screenshot (saved a few frames later), the HUD in it and the
        // telemetry printed below all show this frame.
        time.pause();
        if let Some(path) = &args.screenshot {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path.clone()));
        }
        if let (Ok((cam, cam_t)), Some(state)) = (camera.single(), states.iter().next()) {
            shot.wheels_px = wheels
                .iter()
                .map(|(w, corner)| {
                    let r = state.core().spec().wheel_radius(corner.0);
                    let low = w.translation() - w.up() * (0.7 * r);
                    cam.world_to_viewport(cam_t, low).ok()
                })
                .collect();
        }
    }
    if *frame == total + 10 {
        if let (Some((t, tel)), Some(start)) = (cars.iter().next(), start) {
            let d = t.translation - start.0.translation;
            let f0 = start.0.rotation * Vec3::NEG_Z;
            let f1 = t.rotation * Vec3::NEG_Z;
            let yaw = libm::atan2f(f0.z, f0.x) - libm::atan2f(f1.z, f1.x);
            let yaw = (yaw + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                - std::f32::consts::PI;
            let events: Vec<String> = counts
                .0
                .iter()
                .map(|(k, n)| format!("\"{k}\":{n}"))
                .collect();
            let marked = slides
                .samples
                .iter()
                .filter(|p| marks.distance_to(**p) < 0.5)
                .count();
            let wheels_px: Vec<String> = shot
                .wheels_px
                .iter()
                .map(|p| p.map_or("null".to_string(), |p| format!("[{:.0},{:.0}]", p.x, p.y)))
                .collect();
            let mut hud: Vec<(u8, String)> = hud
                .iter()
                .map(|(t, which)| (*which as u8, format!("{:?}", t.0)))
                .collect();
            hud.sort();
            let hud: Vec<String> = hud.into_iter().map(|(_, t)| t).collect();
            report(&format!(
                "{{\"frames\":{},\"forward_m\":{:.3},\"distance_m\":{:.3},\"yaw_deg\":{:.2},\"speed_kmh\":{:.2},\"gear\":{},\"rpm\":{:.0},\"events\":{{{}}},\"skid_mark_segments\":{},\"skid_marks_laid\":{},\"rear_slide_samples\":{},\"rear_slide_marked\":{},\"smoke_puffs\":{},\"smoke_emitted\":{},\"wheels_px\":[{}],\"frame_ms\":{:.1},\"reference_drive_hash\":\"{:#018x}\",\"hud\":[{}],\"physics\":\"{}\"}}",
                total,
                d.dot(f0),
                Vec3::new(d.x, 0.0, d.z).length(),
                yaw.to_degrees(),
                tel.0.speed_m_s * 3.6,
                tel.0.gear.number(),
                gripline::engine::rpm(tel.0.engine_speed_rad_s),
                events.join(","),
                marks.alive(),
                marks.laid,
                slides.samples.len(),
                marked,
                effects::puffs_alive(&puffs),
                smoke.emitted,
                wheels_px.join(","),
                shot.frame_ms,
                reference_drive_hash(),
                hud.join(","),
                states.iter().next().map_or("none", |s| s.engine())
            ));
        } else {
            report(&format!("{{\"frames\":{total},\"error\":\"no car\"}}"));
        }
        // A page keeps showing its last frame; a native run ends.
        if cfg!(not(target_arch = "wasm32")) {
            exit.write(AppExit::Success);
        }
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_car_file_anywhere_gets_an_asset_path() {
        let inside = workspace().join("cars/boxster-s-2004.toml");
        let (path, dir) = asset_path(&inside.to_string_lossy()).unwrap();
        assert_eq!((path.as_str(), dir), ("cars/boxster-s-2004.toml", None));

        let folder = std::env::temp_dir().join(format!("gripline-demo-car-{}", std::process::id()));
        std::fs::create_dir_all(&folder).unwrap();
        let mine = folder.join("mine.toml");
        std::fs::copy(&inside, &mine).unwrap();
        let (path, dir) = asset_path(&mine.to_string_lossy()).unwrap();
        assert_eq!(path, "car://mine.toml");
        assert_eq!(dir.unwrap(), std::fs::canonicalize(&folder).unwrap());

        std::fs::write(&mine, "name = 3").unwrap();
        let err = asset_path(&mine.to_string_lossy()).unwrap_err();
        assert!(err.contains("mine.toml:1:8: name: invalid type"), "{err}");
        let err = asset_path("/nonexistent/car.toml").unwrap_err();
        assert!(err.starts_with("--car /nonexistent/car.toml: "), "{err}");
        std::fs::remove_dir_all(&folder).ok();
    }
}

//! What the player sees: the car's body and wheels, the chase and orbit cameras, the HUD.

use bevy::input::mouse::AccumulatedMouseMotion;
use bevy::prelude::*;
use gripline::Corner;
use gripline_bevy::{CarTelemetry, GriplineCarState, WheelVisual};

use crate::drive::{Driver, PlayerCar};

/// Cameras, car visuals, HUD.
pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<CameraMode>()
            .add_systems(Startup, (spawn_camera, spawn_hud))
            .add_systems(Update, (dress_cars, toggle_camera, hud))
            .add_systems(PostUpdate, follow_camera.after(TransformSystems::Propagate));
    }
}

/// Chase (behind the car) or orbit (drag with the mouse) camera.
#[derive(Resource, Default, PartialEq, Eq, Clone, Copy)]
pub enum CameraMode {
    /// Smoothly follows behind the car.
    #[default]
    Chase,
    /// Circles the car; drag with the left mouse button.
    Orbit,
}

#[derive(Component)]
struct MainCamera {
    yaw: f32,
    pitch: f32,
}

#[derive(Component)]
struct Dressed;

fn spawn_camera(mut commands: Commands) {
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(0.0, 5.0, 345.0).looking_at(crate::scene::START, Vec3::Y),
        MainCamera {
            yaw: 0.0,
            pitch: 0.35,
        },
        DistanceFog {
            color: Color::srgb(0.62, 0.75, 0.9),
            falloff: FogFalloff::Linear {
                start: 250.0,
                end: 900.0,
            },
            ..default()
        },
    ));
}

/// Gives a freshly built car its body and wheel meshes.
fn dress_cars(
    mut commands: Commands,
    cars: Query<(Entity, &GriplineCarState), Without<Dressed>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (e, car) in &cars {
        let spec = car.core().spec();
        let c = &spec.spec().chassis;
        let h = spec.cg_height();
        let paint = materials.add(StandardMaterial {
            base_color: Color::srgb(0.75, 0.08, 0.06),
            metallic: 0.4,
            perceptual_roughness: 0.35,
            ..default()
        });
        let glass = materials.add(StandardMaterial {
            base_color: Color::srgb(0.1, 0.12, 0.16),
            perceptual_roughness: 0.1,
            ..default()
        });
        let tyre = materials.add(StandardMaterial {
            base_color: Color::srgb(0.05, 0.05, 0.05),
            perceptual_roughness: 0.9,
            ..default()
        });
        let rim = materials.add(StandardMaterial {
            base_color: Color::srgb(0.7, 0.7, 0.72),
            metallic: 0.8,
            ..default()
        });
        // The lower body starts above the wheel centres and is no wider than the track, so the
        // wheels show: steering, spinning and riding the suspension.
        let r = spec.wheel_radius(Corner::FrontLeft);
        let clearance = r * 1.15;
        let width = c.width_m.min(spec.track(gripline::Axle::Front) + 0.06);
        let body_h = (c.height_m - clearance) * 0.45;
        let centre_z = (spec.cg_to_rear_axle() - spec.cg_to_front_axle()) * 0.5;
        let body = meshes.add(Cuboid::new(width, body_h, c.length_m));
        let cabin = meshes.add(Cuboid::new(
            width * 0.86,
            (c.height_m - clearance) * 0.5,
            c.length_m * 0.45,
        ));
        commands.entity(e).insert(Dressed).with_children(|p| {
            p.spawn((
                Mesh3d(body),
                MeshMaterial3d(paint.clone()),
                Transform::from_xyz(0.0, clearance - h + body_h * 0.5, centre_z),
            ));
            p.spawn((
                Mesh3d(cabin),
                MeshMaterial3d(glass),
                Transform::from_xyz(
                    0.0,
                    clearance - h + body_h + (c.height_m - clearance) * 0.25,
                    centre_z + c.length_m * 0.05,
                ),
            ));
            for corner in Corner::ALL {
                let r = spec.wheel_radius(corner);
                let wheel = meshes.add(Cylinder::new(r, 0.24));
                let hub = meshes.add(Cuboid::new(0.26, r * 1.2, 0.12));
                p.spawn((
                    WheelVisual(corner),
                    Transform::default(),
                    Visibility::default(),
                ))
                .with_children(|w| {
                    let axle = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
                    w.spawn((
                        Mesh3d(wheel),
                        MeshMaterial3d(tyre.clone()),
                        Transform::from_rotation(axle),
                    ));
                    // A spoke, so the spin shows.
                    w.spawn((
                        Mesh3d(hub),
                        MeshMaterial3d(rim.clone()),
                        Transform::default(),
                    ));
                });
            }
        });
    }
}

fn toggle_camera(input: Res<ButtonInput<KeyCode>>, mut mode: ResMut<CameraMode>) {
    if input.just_pressed(KeyCode::KeyC) {
        *mode = match *mode {
            CameraMode::Chase => CameraMode::Orbit,
            CameraMode::Orbit => CameraMode::Chase,
        };
    }
}

fn follow_camera(
    mode: Res<CameraMode>,
    time: Res<Time>,
    mouse: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    car: Query<&GlobalTransform, With<PlayerCar>>,
    mut cam: Query<(&mut Transform, &mut MainCamera)>,
) {
    let (Ok(car), Ok((mut t, mut c))) = (car.single(), cam.single_mut()) else {
        return;
    };
    let target = car.translation() + Vec3::Y * 1.0;
    let fwd = car.rotation() * Vec3::NEG_Z;
    let flat = Vec3::new(fwd.x, 0.0, fwd.z).normalize_or(Vec3::NEG_Z);
    let dt = time.delta_secs();
    let desired = match *mode {
        CameraMode::Chase => target - flat * 7.0 + Vec3::Y * 2.2,
        CameraMode::Orbit => {
            if mouse.pressed(MouseButton::Left) {
                c.yaw -= motion.delta.x * 0.005;
                c.pitch = (c.pitch + motion.delta.y * 0.005).clamp(0.05, 1.4);
            }
            let off =
                Quat::from_euler(EulerRot::YXZ, c.yaw, -c.pitch, 0.0) * Vec3::new(0.0, 0.0, 10.0);
            target + off
        }
    };
    // Exponential smoothing, independent of the frame rate.
    let k = 1.0 - (-dt * 6.0).exp();
    t.translation = t.translation.lerp(desired, k);
    t.look_at(target, Vec3::Y);
}

#[derive(Component)]
enum HudText {
    Speed,
    Gear,
    Rpm,
}

#[derive(Component)]
enum HudBar {
    Rpm,
    Throttle,
    Brake,
}

fn bar(
    parent: &mut ChildSpawnerCommands,
    label: &str,
    colour: Color,
    which: HudBar,
    redline: bool,
) {
    parent
        .spawn(Node {
            flex_direction: FlexDirection::Row,
            align_items: AlignItems::Center,
            column_gap: Val::Px(8.0),
            ..default()
        })
        .with_children(|row| {
            row.spawn((
                Text::new(label),
                TextFont {
                    font_size: FontSize::Px(14.0),
                    ..default()
                },
                Node {
                    width: Val::Px(70.0),
                    ..default()
                },
            ));
            row.spawn((
                Node {
                    width: Val::Px(220.0),
                    height: Val::Px(12.0),
                    ..default()
                },
                BackgroundColor(Color::srgba(0.0, 0.0, 0.0, 0.5)),
            ))
            .with_children(|b| {
                b.spawn((
                    Node {
                        width: Val::Percent(0.0),
                        height: Val::Percent(100.0),
                        ..default()
                    },
                    BackgroundColor(colour),
                    which,
                ));
                if redline {
                    b.spawn((
                        Node {
                            position_type: PositionType::Absolute,
                            left: Val::Percent(92.0),
                            width: Val::Percent(8.0),
                            height: Val::Percent(100.0),
                            ..default()
                        },
                        BackgroundColor(Color::srgba(0.9, 0.05, 0.05, 0.7)),
                    ));
                }
            });
        });
}

fn spawn_hud(mut commands: Commands) {
    commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                left: Val::Px(16.0),
                bottom: Val::Px(16.0),
                flex_direction: FlexDirection::Column,
                row_gap: Val::Px(6.0),
                padding: UiRect::all(Val::Px(10.0)),
                ..default()
            },
            BackgroundColor(Color::srgba(0.0, 0.0, 0.0, 0.35)),
        ))
        .with_children(|p| {
            p.spawn((
                Text::new("0 km/h"),
                TextFont {
                    font_size: FontSize::Px(40.0),
                    ..default()
                },
                HudText::Speed,
            ));
            p.spawn((
                Text::new("gear N"),
                TextFont {
                    font_size: FontSize::Px(20.0),
                    ..default()
                },
                HudText::Gear,
            ));
            p.spawn((
                Text::new("0 rpm"),
                TextFont {
                    font_size: FontSize::Px(14.0),
                    ..default()
                },
                HudText::Rpm,
            ));
            bar(p, "rpm", Color::srgb(0.95, 0.75, 0.1), HudBar::Rpm, true);
            bar(
                p,
                "throttle",
                Color::srgb(0.2, 0.85, 0.3),
                HudBar::Throttle,
                false,
            );
            bar(p, "brake", Color::srgb(0.9, 0.2, 0.2), HudBar::Brake, false);
        });
    commands.spawn((
        Text::new(
            "W/Up throttle   S/Down brake, reverse at a stop\n\
             A/D Left/Right steer   Shift brake   Space handbrake\n\
             X assists   R reset   C camera   Tab next car   Esc quit",
        ),
        TextFont {
            font_size: FontSize::Px(13.0),
            ..default()
        },
        Node {
            position_type: PositionType::Absolute,
            right: Val::Px(16.0),
            bottom: Val::Px(12.0),
            ..default()
        },
        TextColor(Color::srgba(1.0, 1.0, 1.0, 0.85)),
    ));
}

fn hud(
    driver: Res<Driver>,
    cars: Query<(&CarTelemetry, &GriplineCarState), With<PlayerCar>>,
    mut texts: Query<(&mut Text, &HudText)>,
    mut bars: Query<(&mut Node, &HudBar)>,
) {
    let Ok((tel, car)) = cars.single() else {
        return;
    };
    let t = tel.0;
    let rpm = gripline::engine::rpm(t.engine_speed_rad_s);
    let redline = gripline::engine::rpm(car.core().spec().redline());
    for (mut text, which) in &mut texts {
        text.0 = match which {
            HudText::Speed => format!("{:.0} km/h", t.speed_m_s.abs() * 3.6),
            HudText::Gear => format!(
                "gear {}   {}",
                t.gear.label(),
                driver.car_path.trim_start_matches("cars/")
            ),
            HudText::Rpm => format!("{rpm:.0} rpm{}", if t.limiter { "  LIMITER" } else { "" }),
        };
    }
    for (mut node, which) in &mut bars {
        let f = match which {
            HudBar::Rpm => rpm / (redline / 0.92),
            HudBar::Throttle => t.input.throttle,
            HudBar::Brake => t.input.brake.max(t.input.handbrake),
        };
        node.width = Val::Percent((f * 100.0).clamp(0.0, 100.0));
    }
}

//! The ghost car: G starts recording the player's drive — its body's pose and its wheels' at
//! every physics step — and G again stops it; the last recording then drives as a translucent
//! ghost beside the player: in step with the next recording from its first step (a time trial
//! against the last run), and in a loop in between. A pose replay, so it is exact whatever
//! happens to the player's car, and it never touches anything (no collider).
//!
//! Owns the recording, the ghost's entity and its playback; reads the player's car.

use bevy::prelude::*;
use bevy_rapier3d::prelude::PhysicsSet;
use gripline::Corner;
use gripline_bevy::{GriplineCarState, WheelVisual};

use crate::drive::PlayerCar;
use crate::view::{body_meshes, BodyShape};

/// The recording, the last one, and where its ghost is.
pub struct GhostPlugin;

impl Plugin for GhostPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Ghost>()
            .add_systems(Update, (toggle, spawn_ghost).chain())
            .add_systems(
                FixedUpdate,
                (scripted, record_and_play)
                    .chain()
                    .after(PhysicsSet::Writeback),
            );
    }
}

/// One physics step of a drive: the body's pose and each wheel's (in the body's frame).
#[derive(Clone, Copy)]
struct Frame {
    body: Transform,
    wheels: [Transform; 4],
}

/// The recording under way (G), the last finished one and where its ghost is in it.
#[derive(Resource, Default)]
pub struct Ghost {
    recording: Option<Vec<Frame>>,
    last: Vec<Frame>,
    /// The car the last recording drove (the ghost's shape).
    spec: Option<gripline::ValidCarSpec>,
    at: usize,
    entity: Option<Entity>,
    /// A new recording to dress as the ghost.
    respawn: bool,
    /// Physics steps since the start (for `--ghost`).
    steps: u32,
}

impl Ghost {
    /// G: starts a recording, or ends it and makes it the ghost (of the car `spec`, if known).
    fn toggle(&mut self, spec: Option<gripline::ValidCarSpec>) {
        match self.recording.take() {
            None => {
                self.recording = Some(Vec::new());
                // The last run's ghost starts with the new one.
                self.at = 0;
            }
            Some(frames) if frames.len() > 1 => {
                self.last = frames;
                if spec.is_some() {
                    self.spec = spec;
                }
                self.at = 0;
                self.respawn = true;
            }
            Some(_) => {}
        }
    }
    /// The HUD's words: `  REC 12.3 s` while recording, `  ghost 30.1 s` with a ghost.
    pub fn label(&self) -> String {
        let seconds = |n: usize| n as f32 / 60.0;
        match (&self.recording, self.last.len()) {
            (Some(r), _) => format!("  REC {:.1} s", seconds(r.len())),
            (None, 0) => String::new(),
            (None, n) => format!("  ghost {:.1} s", seconds(n)),
        }
    }
}

/// Marks the ghost's entity, and its wheels.
#[derive(Component)]
struct GhostCar;
#[derive(Component)]
struct GhostWheel(Corner);

fn toggle(
    input: Res<ButtonInput<KeyCode>>,
    mut ghost: ResMut<Ghost>,
    cars: Query<&GriplineCarState, With<PlayerCar>>,
) {
    if !input.just_pressed(KeyCode::KeyG) {
        return;
    }
    let spec = cars.single().ok().map(|c| c.core().spec().clone());
    ghost.toggle(spec);
}

/// `--ghost SECONDS`: G pressed at the first physics step and again after SECONDS.
fn scripted(
    args: Option<Res<crate::Args>>,
    mut ghost: ResMut<Ghost>,
    cars: Query<&GriplineCarState, With<PlayerCar>>,
) {
    let Some(seconds) = args.and_then(|a| a.ghost) else {
        return;
    };
    ghost.steps += 1;
    let stop = (seconds * 60.0).round().max(2.0) as u32;
    if ghost.steps == 1 || ghost.steps == stop {
        let spec = cars.single().ok().map(|c| c.core().spec().clone());
        ghost.toggle(spec);
    }
}

/// Builds the ghost's body from the recorded car's file: the player's body and wheels, in one
/// translucent, unlit colour.
fn spawn_ghost(
    mut commands: Commands,
    mut ghost: ResMut<Ghost>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    if !ghost.respawn {
        return;
    }
    ghost.respawn = false;
    if let Some(e) = ghost.entity.take() {
        commands.entity(e).despawn();
    }
    let (Some(spec), Some(first)) = (ghost.spec.clone(), ghost.last.first().copied()) else {
        return;
    };
    let look = materials.add(StandardMaterial {
        base_color: Color::srgba(0.55, 0.8, 1.0, 0.35),
        alpha_mode: AlphaMode::Blend,
        unlit: true,
        double_sided: true,
        cull_mode: None,
        ..default()
    });
    let (body, glass) = body_meshes(&BodyShape::of(&spec));
    let (body, glass) = (meshes.add(body), meshes.add(glass));
    let e = commands
        .spawn((
            GhostCar,
            first.body,
            Visibility::default(),
            Name::new("ghost"),
        ))
        .with_children(|p| {
            p.spawn((Mesh3d(body), MeshMaterial3d(look.clone())));
            p.spawn((Mesh3d(glass), MeshMaterial3d(look.clone())));
            for corner in Corner::ALL {
                let r = spec.wheel_radius(corner);
                let axle = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
                p.spawn((
                    GhostWheel(corner),
                    first.wheels[corner.index()],
                    Visibility::default(),
                ))
                .with_children(|w| {
                    w.spawn((
                        Mesh3d(meshes.add(Cylinder::new(r, 0.26))),
                        MeshMaterial3d(look.clone()),
                        Transform::from_rotation(axle),
                    ));
                });
            }
        })
        .id();
    ghost.entity = Some(e);
}

/// Neither the ghost nor its wheels (so the player's transforms and the ghost's never alias).
type NotGhost = (Without<GhostCar>, Without<GhostWheel>);

/// After each physics step: the player's car into the recording, and the ghost one step on
/// (from the start again at its end).
fn record_and_play(
    mut ghost: ResMut<Ghost>,
    player: Query<(&Transform, &Children), (With<PlayerCar>, NotGhost)>,
    wheels: Query<(&WheelVisual, &Transform), NotGhost>,
    mut ghost_body: Query<&mut Transform, (With<GhostCar>, Without<GhostWheel>)>,
    mut ghost_wheels: Query<(&GhostWheel, &mut Transform), Without<GhostCar>>,
) {
    if let (Some(rec), Ok((body, children))) = (ghost.recording.as_mut(), player.single()) {
        let mut frame = Frame {
            body: *body,
            wheels: [Transform::default(); 4],
        };
        for child in children.iter() {
            if let Ok((w, t)) = wheels.get(child) {
                frame.wheels[w.0.index()] = *t;
            }
        }
        rec.push(frame);
    }
    if ghost.last.is_empty() {
        return;
    }
    let frame = ghost.last[ghost.at];
    ghost.at = (ghost.at + 1) % ghost.last.len();
    if let Ok(mut t) = ghost_body.single_mut() {
        *t = frame.body;
    }
    for (w, mut t) in &mut ghost_wheels {
        *t = frame.wheels[w.0.index()];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A player car moving 1 m a step: G records it, G again makes it the ghost, and the ghost
    /// then replays the recorded poses step by step, wheels included, from the first again at
    /// the end; the HUD says which.
    #[test]
    fn g_records_and_the_ghost_replays_the_poses() {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(bevy::asset::AssetPlugin::default())
            .init_asset::<Mesh>()
            .init_asset::<StandardMaterial>()
            .init_resource::<ButtonInput<KeyCode>>()
            .add_plugins(GhostPlugin);
        let wheel = app
            .world_mut()
            .spawn((WheelVisual(Corner::FrontLeft), Transform::default()))
            .id();
        let car = app
            .world_mut()
            .spawn((PlayerCar, Transform::default()))
            .add_child(wheel)
            .id();
        let press = |app: &mut App| {
            let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
            keys.release(KeyCode::KeyG);
            keys.clear();
            keys.press(KeyCode::KeyG);
            app.world_mut().run_schedule(Update);
            app.world_mut()
                .resource_mut::<ButtonInput<KeyCode>>()
                .clear();
        };
        // The fake car has no gripline runtime: the ghost's shape is given here.
        let spec = gripline::load_car_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../cars/mustang-gt-2015.toml"
        ))
        .unwrap();
        app.world_mut().resource_mut::<Ghost>().spec = Some(spec);
        press(&mut app);
        assert!(app.world().resource::<Ghost>().label().starts_with("  REC"));
        for k in 0..5 {
            let mut t = app.world_mut().get_mut::<Transform>(car).unwrap();
            t.translation.x = k as f32;
            app.world_mut()
                .get_mut::<Transform>(wheel)
                .unwrap()
                .rotation = Quat::from_rotation_x(k as f32 * 0.1);
            app.world_mut().run_schedule(FixedUpdate);
        }
        press(&mut app);
        app.world_mut().run_schedule(Update);
        let ghost = app.world().resource::<Ghost>();
        assert_eq!(ghost.label(), "  ghost 0.1 s");
        let e = ghost.entity.expect("the ghost was built");
        // It has no collider and is not the player.
        assert!(app.world().get::<PlayerCar>(e).is_none());
        let mut xs = Vec::new();
        for _ in 0..7 {
            app.world_mut().run_schedule(FixedUpdate);
            xs.push(app.world().get::<Transform>(e).unwrap().translation.x);
        }
        assert_eq!(xs, [0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 1.0]);
        let mut wheels = app
            .world_mut()
            .query_filtered::<&Transform, With<GhostWheel>>();
        let w = wheels.iter(app.world()).next().expect("ghost wheels");
        assert!((w.rotation.to_axis_angle().1 - 0.1).abs() < 1e-5);
    }
}

//! What a sliding car leaves and shows: skid marks on the road where a tyre slides or spins,
//! tyre smoke from heavily slipping tyres, and the car's events counted for the headless report.

use std::collections::BTreeMap;

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use gripline::events::CarEvent;
use gripline::Corner;
use gripline_bevy::{CarEventMessage, CarTelemetry, GriplineCarState, GriplineSet};

/// Skid marks, smoke and the event count.
pub struct EffectsPlugin {
    /// Skid marks and smoke drawn (off: only the events are counted).
    pub enabled: bool,
}

impl Plugin for EffectsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SkidMarks>()
            .init_resource::<EventCounts>()
            .init_resource::<RearSlides>()
            .init_resource::<Smoke>()
            .add_systems(
                FixedUpdate,
                (count_events, sample_rear_slides).after(GriplineSet::Step),
            );
        if self.enabled {
            app.add_systems(Startup, (spawn_skid_mesh, spawn_smoke_pool))
                .add_systems(
                    FixedUpdate,
                    (lay_skid_marks, emit_smoke).after(GriplineSet::Step),
                )
                .add_systems(Update, (update_skid_mesh, animate_smoke));
        }
    }
}

/// The most skid-mark segments alive; the oldest go first, so memory stays flat on a long drive.
pub const MAX_SEGMENTS: usize = 4096;
/// A tyre marks the road while its contact patch slips faster than this (m/s).
const MARK_SLIDE_SPEED: f32 = 1.5;
/// A mark is laid every this far (m).
const MARK_STEP: f32 = 0.15;
/// Slip power at which a mark is darkest (W).
const MARK_DARKEST_W: f32 = 60_000.0;
/// Height of the marks over the road (m), so they do not flicker into it.
const MARK_LIFT: f32 = 0.02;

#[derive(Clone, Copy)]
struct Segment {
    a: Vec3,
    b: Vec3,
    normal: Vec3,
    half_width: f32,
    alpha: f32,
}

/// The skid marks: a ring of segments, drawn as one mesh.
#[derive(Resource)]
pub struct SkidMarks {
    segments: Vec<Segment>,
    next: usize,
    /// Per car wheel, where its current mark last reached (while it slides).
    last: [Option<Vec3>; 4],
    dirty: bool,
    /// Segments ever laid (the report's alive count is `alive()`).
    pub laid: u64,
}

impl Default for SkidMarks {
    fn default() -> Self {
        Self {
            segments: Vec::with_capacity(MAX_SEGMENTS),
            next: 0,
            last: [None; 4],
            dirty: false,
            laid: 0,
        }
    }
}

impl SkidMarks {
    /// Segments alive (at most [`MAX_SEGMENTS`]).
    pub fn alive(&self) -> usize {
        self.segments.len()
    }
    fn push(&mut self, s: Segment) {
        if self.segments.len() < MAX_SEGMENTS {
            self.segments.push(s);
        } else {
            self.segments[self.next] = s;
            self.next = (self.next + 1) % MAX_SEGMENTS;
        }
        self.laid += 1;
        self.dirty = true;
    }
    /// The distance (m) from `p` to the nearest mark's centre line.
    pub fn distance_to(&self, p: Vec3) -> f32 {
        self.segments
            .iter()
            .map(|s| {
                let ab = s.b - s.a;
                let t = ((p - s.a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
                (s.a + ab * t - p).length()
            })
            .fold(f32::MAX, f32::min)
    }
}

#[derive(Component)]
struct SkidMesh;

fn spawn_skid_mesh(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Mesh3d(meshes.add(empty_mesh())),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::WHITE,
            unlit: true,
            alpha_mode: AlphaMode::Blend,
            ..default()
        })),
        Transform::default(),
        SkidMesh,
    ));
}

fn empty_mesh() -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    // One invisible triangle: an empty mesh has no GPU allocation to update later.
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, vec![[0.0f32; 3]; 3])
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, vec![[0.0f32, 1.0, 0.0]; 3])
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, vec![[0.0f32; 4]; 3])
    .with_inserted_indices(Indices::U32(vec![0, 1, 2]))
}

/// Where a tyre slides or spins, a dark ribbon follows its contact on the road.
fn lay_skid_marks(mut marks: ResMut<SkidMarks>, cars: Query<(&GriplineCarState, &CarTelemetry)>) {
    // The demo drives one car; its four wheels keep their trails.
    let Some((car, tel)) = cars.iter().next() else {
        return;
    };
    for corner in Corner::ALL {
        let i = corner.index();
        let w = &tel.0.wheels[i];
        let hit = car.hits()[i];
        let (Some(hit), true) = (hit, w.grounded && w.slide_speed_m_s > MARK_SLIDE_SPEED) else {
            marks.last[i] = None;
            continue;
        };
        let n = hit.contact.normal_world;
        let p = hit.contact.point_world + n * MARK_LIFT;
        match marks.last[i] {
            Some(a) if (p - a).length() >= MARK_STEP => {
                let alpha = (w.slip_power_w / MARK_DARKEST_W).clamp(0.25, 0.85);
                marks.push(Segment {
                    a,
                    b: p,
                    normal: n,
                    half_width: 0.11,
                    alpha,
                });
                marks.last[i] = Some(p);
            }
            // A jump (a teleport, a reset): start a new mark.
            Some(a) if (p - a).length() > 2.0 => marks.last[i] = Some(p),
            Some(_) => {}
            None => marks.last[i] = Some(p),
        }
    }
}

fn update_skid_mesh(
    mut marks: ResMut<SkidMarks>,
    q: Query<&Mesh3d, With<SkidMesh>>,
    mut meshes: ResMut<Assets<Mesh>>,
) {
    if !marks.dirty {
        return;
    }
    marks.dirty = false;
    let Ok(handle) = q.single() else { return };
    let Some(mut mesh) = meshes.get_mut(&handle.0) else {
        return;
    };
    let n = marks.segments.len();
    let mut pos = Vec::with_capacity(n * 4);
    let mut nor = Vec::with_capacity(n * 4);
    let mut col = Vec::with_capacity(n * 4);
    let mut idx = Vec::with_capacity(n * 6);
    for s in &marks.segments {
        let along = (s.b - s.a).normalize_or_zero();
        let side = s.normal.cross(along).normalize_or_zero() * s.half_width;
        let base = pos.len() as u32;
        for p in [s.a - side, s.a + side, s.b - side, s.b + side] {
            pos.push(p.to_array());
            nor.push(s.normal.to_array());
            col.push([0.03, 0.03, 0.03, s.alpha]);
        }
        idx.extend_from_slice(&[base, base + 2, base + 1, base + 1, base + 2, base + 3]);
    }
    mesh.insert_attribute(Mesh::ATTRIBUTE_POSITION, pos);
    mesh.insert_attribute(Mesh::ATTRIBUTE_NORMAL, nor);
    mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, col);
    mesh.insert_indices(Indices::U32(idx));
}

/// The car's events, counted by kind (for the headless report).
#[derive(Resource, Default)]
pub struct EventCounts(pub BTreeMap<&'static str, u32>);

/// The name of an event's kind.
pub fn kind(e: &CarEvent) -> &'static str {
    match e {
        CarEvent::GearChanged { .. } => "gear_changed",
        CarEvent::Limiter => "limiter",
        CarEvent::WheelLocked { .. } => "wheel_locked",
        CarEvent::WheelReleased { .. } => "wheel_released",
        CarEvent::WheelSpinning { .. } => "wheel_spinning",
        CarEvent::WheelGripping { .. } => "wheel_gripping",
        CarEvent::SlideStart { .. } => "slide_start",
        CarEvent::SlideStop { .. } => "slide_stop",
        CarEvent::Landed { .. } => "landed",
        CarEvent::BumpStop { .. } => "bump_stop",
        CarEvent::Assist { .. } => "assist",
    }
}

fn count_events(mut events: MessageReader<CarEventMessage>, mut counts: ResMut<EventCounts>) {
    for m in events.read() {
        *counts.0.entry(kind(&m.event)).or_default() += 1;
    }
}

/// The most smoke puffs alive: a fixed pool, reused oldest first.
pub const MAX_PUFFS: usize = 96;
/// A tyre smokes while its slip dissipates more than this (W).
const SMOKE_POWER_W: f32 = 25_000.0;
/// A puff lives this long (s).
const PUFF_LIFE_S: f32 = 1.6;
/// Shades of a puff's fading (one material each, shared by the pool).
const PUFF_SHADES: usize = 8;

/// The smoke pool's state.
#[derive(Resource, Default)]
pub struct Smoke {
    /// Puffs emitted so far.
    pub emitted: u64,
    next: usize,
    shades: Vec<Handle<StandardMaterial>>,
    /// Time since each wheel's last puff (s).
    since: [f32; 4],
}

/// One smoke puff of the pool.
#[derive(Component)]
pub struct Puff {
    age: f32,
    velocity: Vec3,
    alive: bool,
}

fn spawn_smoke_pool(
    mut commands: Commands,
    mut smoke: ResMut<Smoke>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let ball = meshes.add(Sphere::new(0.5).mesh().uv(8, 6));
    smoke.shades = (0..PUFF_SHADES)
        .map(|k| {
            let a = 0.45 * (1.0 - k as f32 / PUFF_SHADES as f32);
            materials.add(StandardMaterial {
                base_color: Color::srgba(0.85, 0.85, 0.85, a),
                alpha_mode: AlphaMode::Blend,
                unlit: true,
                ..default()
            })
        })
        .collect();
    for _ in 0..MAX_PUFFS {
        commands.spawn((
            Mesh3d(ball.clone()),
            MeshMaterial3d(smoke.shades[0].clone()),
            Transform::from_scale(Vec3::ZERO),
            Visibility::Hidden,
            Puff {
                age: 0.0,
                velocity: Vec3::ZERO,
                alive: false,
            },
        ));
    }
}

/// Heavily slipping tyres puff smoke at their contacts (a few puffs a second per wheel).
fn emit_smoke(
    mut smoke: ResMut<Smoke>,
    cars: Query<(&GriplineCarState, &CarTelemetry)>,
    mut puffs: Query<(&mut Puff, &mut Transform, &mut Visibility)>,
    time: Res<Time>,
) {
    let Some((car, tel)) = cars.iter().next() else {
        return;
    };
    let dt = time.delta_secs();
    let mut all: Vec<_> = puffs.iter_mut().collect();
    if all.is_empty() {
        return;
    }
    for i in 0..4 {
        smoke.since[i] += dt;
        let w = &tel.0.wheels[i];
        let Some(hit) = car.hits()[i] else { continue };
        if !(w.grounded && w.slip_power_w > SMOKE_POWER_W) || smoke.since[i] < 0.08 {
            continue;
        }
        smoke.since[i] = 0.0;
        smoke.emitted += 1;
        let k = smoke.next % all.len();
        smoke.next = smoke.next.wrapping_add(1);
        let (puff, t, vis) = &mut all[k];
        puff.alive = true;
        puff.age = 0.0;
        puff.velocity = Vec3::Y * 0.8 + hit.contact.ground_velocity_world * 0.5;
        t.translation = hit.contact.point_world + Vec3::Y * 0.25;
        t.scale = Vec3::splat(0.4);
        **vis = Visibility::Visible;
    }
}

fn animate_smoke(
    smoke: Res<Smoke>,
    mut puffs: Query<(
        &mut Puff,
        &mut Transform,
        &mut Visibility,
        &mut MeshMaterial3d<StandardMaterial>,
    )>,
    time: Res<Time>,
) {
    let dt = time.delta_secs();
    for (mut p, mut t, mut vis, mut mat) in &mut puffs {
        if !p.alive {
            continue;
        }
        p.age += dt;
        if p.age >= PUFF_LIFE_S {
            p.alive = false;
            *vis = Visibility::Hidden;
            continue;
        }
        let v = p.velocity;
        t.translation += v * dt;
        p.velocity *= 1.0 - dt;
        t.scale = Vec3::splat(0.4 + 1.6 * p.age / PUFF_LIFE_S);
        let shade = ((p.age / PUFF_LIFE_S) * PUFF_SHADES as f32) as usize;
        if let Some(h) = smoke.shades.get(shade.min(PUFF_SHADES - 1)) {
            if mat.0 != *h {
                mat.0 = h.clone();
            }
        }
    }
}

/// Puffs alive now (for the headless report).
pub fn puffs_alive(q: &Query<&Puff>) -> usize {
    q.iter().filter(|p| p.alive).count()
}

/// Where the rear tyres were while their slide events said they slid (between `SlideStart` and
/// `SlideStop`), every 0.1 s: the headless report checks the skid marks lie there.
#[derive(Resource)]
pub struct RearSlides {
    sliding: [bool; 2],
    since: f32,
    /// Contact points sampled while sliding (at most [`MAX_SLIDE_SAMPLES`]).
    pub samples: Vec<Vec3>,
}

/// The most rear-slide samples kept (the first ones; 100 s of two wheels sliding).
pub const MAX_SLIDE_SAMPLES: usize = 2000;

impl Default for RearSlides {
    fn default() -> Self {
        Self {
            sliding: [false; 2],
            since: 0.0,
            samples: Vec::with_capacity(MAX_SLIDE_SAMPLES),
        }
    }
}

fn sample_rear_slides(
    mut slides: ResMut<RearSlides>,
    mut events: MessageReader<CarEventMessage>,
    cars: Query<&GriplineCarState>,
    time: Res<Time>,
) {
    for m in events.read() {
        match m.event {
            CarEvent::SlideStart { wheel, .. } if wheel.axle() == gripline::Axle::Rear => {
                slides.sliding[wheel.index() - 2] = true;
            }
            CarEvent::SlideStop { wheel } if wheel.axle() == gripline::Axle::Rear => {
                slides.sliding[wheel.index() - 2] = false;
            }
            _ => {}
        }
    }
    slides.since += time.delta_secs();
    if slides.since < 0.1 {
        return;
    }
    slides.since = 0.0;
    let Some(car) = cars.iter().next() else {
        return;
    };
    for k in 0..2 {
        if slides.sliding[k] && slides.samples.len() < MAX_SLIDE_SAMPLES {
            if let Some(hit) = car.hits()[k + 2] {
                slides.samples.push(hit.contact.point_world);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use bevy::time::TimeUpdateStrategy;
    use bevy_rapier3d::prelude::*;
    use gripline_bevy::{CarInput, GriplineCar, GriplinePlugin};

    use super::*;

    /// Bytes live on the heap now.
    fn live_bytes() -> i64 {
        let s = crate::HEAP.stats();
        s.bytes_allocated as i64 - s.bytes_deallocated as i64 + s.bytes_reallocated as i64
    }

    /// A 10 s loop of sliding: 2.5 s of full throttle, a 1.5 s handbrake turn, 4 s of doughnut at
    /// full lock and full throttle (assists off), 2 s of braking.
    fn slide_loop(mut cars: Query<&mut CarInput>, time: Res<Time>) {
        let t = time.elapsed_secs() % 10.0;
        for mut input in &mut cars {
            let i = &mut input.0;
            i.assists.tcs = false;
            i.assists.esc = false;
            (i.throttle, i.brake, i.steer, i.handbrake) = match t {
                t if t < 2.5 => (1.0, 0.0, 0.0, 0.0),
                t if t < 4.0 => (0.0, 0.0, 1.0, 1.0),
                t if t < 8.0 => (1.0, 0.0, 1.0, 0.0),
                _ => (0.0, 1.0, 0.0, 0.0),
            };
            i.clutch = i.handbrake;
        }
    }

    /// Ten minutes (36 000 steps at 60 Hz) of power slides with the skid marks and the smoke:
    /// the marks fill their ring and keep overwriting it, the smoke pool keeps recycling, and
    /// the heap stays flat once the ring is full. No renderer: the meshes are CPU assets,
    /// which is exactly what the demo rebuilds and uploads.
    #[test]
    fn ten_minutes_of_sliding_keep_the_marks_and_smoke_memory_flat() {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, TransformPlugin))
            .add_plugins(AssetPlugin {
                file_path: crate::workspace().to_string_lossy().into_owned(),
                ..default()
            })
            .init_asset::<Mesh>()
            .init_asset::<StandardMaterial>()
            .insert_resource(Time::<Fixed>::from_hz(60.0))
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
                1.0 / 60.0,
            )))
            .insert_resource(TimestepMode::Fixed {
                dt: 1.0 / 60.0,
                substeps: 1,
            })
            .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
            .add_plugins(GriplinePlugin::default())
            .add_plugins(EffectsPlugin { enabled: true })
            .add_systems(FixedUpdate, slide_loop.before(GriplineSet::Sense));
        app.world_mut().spawn((
            Collider::cuboid(2000.0, 0.5, 2000.0),
            Transform::from_xyz(0.0, -0.5, 0.0),
        ));
        let handle = app
            .world()
            .resource::<AssetServer>()
            .load("cars/mustang-gt-2015.toml");
        let car = app
            .world_mut()
            .spawn((GriplineCar::from_asset(handle), Transform::default()))
            .id();
        let mesh_vertices = |app: &App| {
            let w = app.world();
            let mut q = w.try_query_filtered::<&Mesh3d, With<SkidMesh>>().unwrap();
            let h = q.single(w).unwrap().0.clone();
            w.resource::<Assets<Mesh>>()
                .get(&h)
                .map_or(0, |m| m.count_vertices())
        };
        let minute = 3600;
        // About 1600 segments a minute: the ring is full after three.
        let full = 3 * minute;
        let mut at_full = 0;
        let mut least = i64::MAX;
        let mut most = i64::MIN;
        for frame in 1..=10 * minute {
            app.update();
            if frame == full {
                at_full = live_bytes();
                assert_eq!(
                    app.world().resource::<SkidMarks>().alive(),
                    MAX_SEGMENTS,
                    "three minutes of sliding did not fill the skid-mark ring"
                );
            }
            if frame > full && frame % 60 == 0 {
                let b = live_bytes();
                least = least.min(b);
                most = most.max(b);
                if frame % minute == 0 {
                    eprintln!("minute {}: heap {} kB", frame / minute, b / 1024);
                }
                let up = app.world().get::<Transform>(car).unwrap().up();
                assert!(up.y > 0.5, "the car rolled over at frame {frame}");
            }
        }
        let puffs = app.world_mut().query::<&Puff>().iter(app.world()).count();
        let marks = app.world().resource::<SkidMarks>();
        let smoke = app.world().resource::<Smoke>();
        let entities = app.world().entities().len();
        eprintln!(
            "10 min: {} segments laid, {} alive, {} skid-mesh vertices; {} puffs emitted, pool {}; \
             {} entities; heap {} kB at 3 min, {}..{} kB over minutes 3-10",
            marks.laid,
            marks.alive(),
            mesh_vertices(&app),
            smoke.emitted,
            puffs,
            entities,
            at_full / 1024,
            least / 1024,
            most / 1024
        );
        assert!(
            marks.laid > 3 * MAX_SEGMENTS as u64,
            "the ring was not overwritten many times ({} laid)",
            marks.laid
        );
        assert_eq!(marks.alive(), MAX_SEGMENTS);
        assert_eq!(mesh_vertices(&app), 4 * MAX_SEGMENTS);
        assert!(
            smoke.emitted > 10 * MAX_PUFFS as u64,
            "{} puffs",
            smoke.emitted
        );
        assert_eq!(puffs, MAX_PUFFS);
        // Flat: seven more minutes of marks and smoke add less than 32 kB to the heap (the ring
        // alone is 4096 × 44 B = 176 kB, its mesh 4096 × 4 × 40 B = 640 kB).
        assert!(
            most - at_full < 32 * 1024,
            "the heap grew from {} kB to {} kB",
            at_full / 1024,
            most / 1024
        );
    }
}

//! The egui panels: live telemetry plots and the tuning sliders that change the running car.

use std::collections::VecDeque;

use bevy::prelude::*;
use bevy_egui::{egui, EguiContexts, EguiPrimaryContextPass};
use gripline::{CarSpec, Corner};
use gripline_bevy::{CarTelemetry, GriplineCarState};

use crate::drive::{Driver, PlayerCar};

/// Telemetry and tuning windows.
pub struct PanelsPlugin;

impl Plugin for PanelsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<History>()
            .init_resource::<Tuning>()
            .add_systems(FixedPostUpdate, record)
            .add_systems(EguiPrimaryContextPass, (telemetry_window, tuning_window));
    }
}

const HISTORY: usize = 600;

/// The last 10 s of telemetry.
#[derive(Resource, Default)]
struct History {
    slip_deg: [VecDeque<f32>; 4],
    slip_ratio: [VecDeque<f32>; 4],
    load_kn: [VecDeque<f32>; 4],
    lat_g: VecDeque<f32>,
}

fn push(q: &mut VecDeque<f32>, v: f32) {
    if q.len() == HISTORY {
        q.pop_front();
    }
    q.push_back(v);
}

fn record(mut h: ResMut<History>, cars: Query<&CarTelemetry, With<PlayerCar>>) {
    let Ok(t) = cars.single() else { return };
    for c in Corner::ALL {
        let w = t.0.wheels[c.index()];
        push(&mut h.slip_deg[c.index()], w.slip_angle_rad.to_degrees());
        push(&mut h.slip_ratio[c.index()], w.slip_ratio);
        push(&mut h.load_kn[c.index()], w.load_n / 1000.0);
    }
    push(&mut h.lat_g, -t.0.acceleration_body.x / 9.81);
}

const COLOURS: [egui::Color32; 4] = [
    egui::Color32::from_rgb(80, 160, 255),
    egui::Color32::from_rgb(255, 90, 90),
    egui::Color32::from_rgb(90, 220, 110),
    egui::Color32::from_rgb(240, 200, 60),
];

/// A small line plot of several series over the same time axis.
fn plot(
    ui: &mut egui::Ui,
    title: &str,
    series: &[(&VecDeque<f32>, egui::Color32)],
    lo: f32,
    hi: f32,
) {
    ui.label(title);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(260.0, 55.0), egui::Sense::hover());
    let p = ui.painter_at(rect);
    p.rect_filled(rect, 2.0, egui::Color32::from_black_alpha(120));
    let y = |v: f32| rect.bottom() - (v.clamp(lo, hi) - lo) / (hi - lo) * rect.height();
    if lo < 0.0 && hi > 0.0 {
        p.line_segment(
            [
                egui::pos2(rect.left(), y(0.0)),
                egui::pos2(rect.right(), y(0.0)),
            ],
            (1.0, egui::Color32::GRAY),
        );
    }
    for (s, colour) in series {
        let n = s.len();
        let pts: Vec<egui::Pos2> = s
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                egui::pos2(
                    rect.left() + rect.width() * (i + HISTORY - n) as f32 / HISTORY as f32,
                    y(v),
                )
            })
            .collect();
        p.add(egui::Shape::line(pts, (1.5, *colour)));
    }
    ui.label(egui::RichText::new(format!("{lo} .. {hi}")).small());
}

fn telemetry_window(
    mut ctx: EguiContexts,
    h: Res<History>,
    cars: Query<&CarTelemetry, With<PlayerCar>>,
) -> Result {
    let ctx = ctx.ctx_mut()?;
    let t = cars.single().map(|t| t.0).unwrap_or_default();
    egui::Window::new("telemetry")
        .anchor(egui::Align2::RIGHT_TOP, [-10.0, 10.0])
        // Folded until opened, so the car and the road show whole.
        .default_open(false)
        .show(ctx, |ui| {
            ui.label(format!(
                "speed {:.0} km/h  gear {}  {:.0} rpm  {}{}",
                t.speed_m_s * 3.6,
                t.gear.label(),
                gripline::engine::rpm(t.engine_speed_rad_s),
                if t.shifting { "shifting " } else { "" },
                if t.clutch_slipping {
                    "clutch slips"
                } else {
                    ""
                }
            ));
            ui.label(format!(
                "{}{}{}",
                if t.abs_active() { "ABS " } else { "" },
                if t.tcs_active { "TCS " } else { "" },
                if t.esc_active() { "ESC " } else { "" },
            ));
            ui.label(
                egui::RichText::new(
                    Corner::ALL
                        .map(|c| {
                            let w = t.wheels[c.index()];
                            format!(
                                "{:?}: {:5.1} rad/s κ {:+.2} grip {:3.0} %{}",
                                c,
                                w.spin_rad_s,
                                w.slip_ratio,
                                w.grip_used * 100.0,
                                if w.locked { " locked" } else { "" }
                            )
                        })
                        .join("\n"),
                )
                .monospace()
                .small(),
            );
            let k = |i: usize| (&h.slip_ratio[i], COLOURS[i]);
            plot(
                ui,
                "slip ratio  FL FR RL RR",
                &[k(0), k(1), k(2), k(3)],
                -1.0,
                1.0,
            );
            let s = |i: usize| (&h.slip_deg[i], COLOURS[i]);
            plot(
                ui,
                "slip angle (deg)  FL FR RL RR",
                &[s(0), s(1), s(2), s(3)],
                -12.0,
                12.0,
            );
            let l = |i: usize| (&h.load_kn[i], COLOURS[i]);
            plot(ui, "wheel load (kN)", &[l(0), l(1), l(2), l(3)], 0.0, 10.0);
            plot(
                ui,
                "lateral g",
                &[(&h.lat_g, egui::Color32::WHITE)],
                -1.3,
                1.3,
            );
        });
    Ok(())
}

/// The tuning panel's values, as scales of the car file's own.
#[derive(Resource)]
struct Tuning {
    grip: f32,
    cornering: f32,
    spring: f32,
    damping: f32,
    cg_height: f32,
    brake: f32,
    torque: f32,
    base: Option<(String, CarSpec)>,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            grip: 1.0,
            cornering: 1.0,
            spring: 1.0,
            damping: 1.0,
            cg_height: 1.0,
            brake: 1.0,
            torque: 1.0,
            base: None,
        }
    }
}

fn scaled(base: &CarSpec, t: &Tuning) -> CarSpec {
    let mut s = base.clone();
    for tyre in [&mut s.tyres.front, &mut s.tyres.rear] {
        tyre.max_grip *= t.grip;
        tyre.cornering_stiffness_per_rad *= t.cornering;
    }
    for sus in [&mut s.suspension.front, &mut s.suspension.rear] {
        if let Some(hz) = &mut sus.ride_frequency_hz {
            *hz *= t.spring.sqrt();
        }
        if let Some(k) = &mut sus.spring_n_per_m {
            *k *= t.spring;
        }
        if let Some(z) = &mut sus.damping_ratio {
            *z *= t.damping;
        }
        if let Some(c) = &mut sus.bump_damping_n_s_per_m {
            *c *= t.damping;
        }
        if let Some(c) = &mut sus.rebound_damping_n_s_per_m {
            *c *= t.damping;
        }
    }
    s.chassis.cg_height_m *= t.cg_height;
    // The brake the car has (its file's, or the default its mass and tyres give), scaled.
    let brake = s.brakes.max_torque_nm.or_else(|| {
        base.validate()
            .ok()
            .map(|v| v.brake_torque().iter().sum::<f32>())
    });
    s.brakes.max_torque_nm = brake.map(|b| b * t.brake);
    for p in &mut s.engine.torque_curve {
        p[1] *= t.torque;
    }
    s
}

fn tuning_window(
    mut ctx: EguiContexts,
    mut t: ResMut<Tuning>,
    mut driver: ResMut<Driver>,
    mut cars: Query<&mut GriplineCarState, With<PlayerCar>>,
) -> Result {
    let ctx = ctx.ctx_mut()?;
    let Ok(mut car) = cars.single_mut() else {
        return Ok(());
    };
    let core = car.core();
    let name = core.spec().name().to_string();
    let file_dial = core.spec().spec().arcade.dial;
    if t.base.as_ref().is_none_or(|(n, _)| *n != name) {
        *t = Tuning {
            base: Some((name.clone(), core.spec().spec().clone())),
            ..Default::default()
        };
    }
    let mut changed = false;
    egui::Window::new("tuning")
        .anchor(egui::Align2::LEFT_TOP, [10.0, 10.0])
        .default_open(false)
        .show(ctx, |ui| {
            ui.label(&name);
            let mut slider = |ui: &mut egui::Ui, v: &mut f32, label: &str| {
                changed |= ui
                    .add(egui::Slider::new(v, 0.3..=2.0).text(label))
                    .changed();
            };
            slider(ui, &mut t.grip, "grip μ ×");
            slider(ui, &mut t.cornering, "cornering stiffness ×");
            slider(ui, &mut t.spring, "spring rate ×");
            slider(ui, &mut t.damping, "damping ×");
            slider(ui, &mut t.cg_height, "CoG height ×");
            slider(ui, &mut t.brake, "brake torque ×");
            slider(ui, &mut t.torque, "engine torque ×");
            ui.separator();
            // The arcade dial (P cycles its presets): a run-time input, not a change to the car.
            let mut dial = driver.dial.unwrap_or(file_dial);
            if ui
                .add(egui::Slider::new(&mut dial, 0.0..=1.0).text("arcade dial"))
                .changed()
            {
                driver.dial = Some(dial);
            }
            if ui.button("sim: the car file's dial").clicked() {
                driver.dial = None;
            }
            if ui.button("reset to the car file").clicked() {
                let base = t.base.take();
                *t = Tuning {
                    base,
                    ..Default::default()
                };
                changed = true;
            }
        });
    if changed {
        if let Some((_, base)) = &t.base {
            match scaled(base, &t).validate() {
                Ok(spec) => car.set_spec(spec),
                Err(e) => warn!("tuning: {e}"),
            }
        }
    }
    Ok(())
}

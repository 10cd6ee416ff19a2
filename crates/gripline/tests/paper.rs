//! The paper's formulas by hand (`oracle/mod.rs`), and the step against them.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod oracle;

use glam::{Quat, Vec3};
use gripline::forces::rolling_resistance_coefficient;
use gripline::suspension::spring_force;
use oracle::*;

#[test]
fn traction_and_its_limit() {
    // 2000 N·m at r = 0.32 m: 6250 N; μ = 1.0, W = 4000 N caps it at 4000 N.
    assert_eq!(traction_force(2000.0, 0.32), 6250.0);
    assert_eq!(limited_traction(2000.0, 0.32, 1.0, 4000.0), 4000.0);
    assert_eq!(limited_traction(-2000.0, 0.32, 1.0, 4000.0), -4000.0);
    assert_eq!(limited_traction(640.0, 0.32, 1.0, 4000.0), 2000.0);
    assert_eq!(max_traction(1.0, -5.0), 0.0);
}

#[test]
fn brake_opposes_motion() {
    assert_eq!(brake_force(10.0, 5000.0), -5000.0);
    assert_eq!(brake_force(-3.0, 5000.0), 5000.0);
    assert_eq!(brake_force(0.0, 5000.0), 0.0);
}

#[test]
fn drag_by_hand() {
    // C_d 0.31, A 1.94 m², ρ 1.2, 50 m/s: ½·0.31·1.94·1.2·2500 = 902.1 N, backwards.
    let f = drag(0.31, 1.94, 1.2, Vec3::new(0.0, 0.0, -50.0));
    assert!((f.z - 902.1).abs() < 0.1, "{}", f.z);
    assert_eq!(f.x, 0.0);
    // Lumped: C_drag = 0.4257, at 30 m/s sideways: 0.4257·900 = 383.1 N.
    let g = lumped_drag(0.4257, Vec3::new(30.0, 0.0, 0.0));
    assert!((g.x + 383.13).abs() < 0.01);
}

#[test]
fn yaw_torque_by_hand() {
    // 1000 N left on each front tyre (no steer), 800 N left on each rear: b = 1.2, c = 1.4.
    // T = 2000·1.2 − 1600·1.4 = 2400 − 2240 = 160 N·m (turns left).
    let t = PlanarTyreForces {
        lateral: [1000.0, 1000.0, 800.0, 800.0],
        steer: [0.0; 4],
    };
    assert!((yaw_torque(&t, 1.2, 1.4, 1.5) - 160.0).abs() < 1e-3);
    // With 0.2 rad of steer only on the left: the couple adds 1000·sin 0.2·0.75 = 149.0.
    let s = PlanarTyreForces {
        lateral: [1000.0, 0.0, 0.0, 0.0],
        steer: [0.2, 0.0, 0.0, 0.0],
    };
    // By hand: 1000·cos 0.2·1.2 + 1000·sin 0.2·0.75 = 1176.081 + 149.002 = 1325.083 N·m; the
    // steered tyre's force leans back by sin 0.2: forward 500 − 198.669, left 980.067.
    assert!((yaw_torque(&s, 1.2, 1.4, 1.5) - 1325.083).abs() < 1e-2);
    let (fwd, left) = net_planar_force(500.0, 0.0, &s);
    assert!((fwd - 301.331).abs() < 1e-2, "{fwd}");
    assert!((left - 980.067).abs() < 1e-2, "{left}");
}

#[test]
fn newton_and_euler_updates() {
    let a = linear_acceleration(Vec3::new(0.0, 0.0, -2800.0), 1400.0);
    assert_eq!(a, Vec3::new(0.0, 0.0, -2.0));
    let v = integrate_velocity(Vec3::new(0.0, 0.0, -10.0), a, 0.5);
    assert_eq!(v, Vec3::new(0.0, 0.0, -11.0));
    assert_eq!(
        integrate_position(Vec3::ZERO, v, 2.0),
        Vec3::new(0.0, 0.0, -22.0)
    );
    let alpha = angular_acceleration(Vec3::new(10.0, 20.0, 30.0), Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(alpha, Vec3::splat(10.0));
}

#[test]
fn spring_damper_by_hand() {
    // k = 30 000 N/m compressed 0.1 m: 3000 N. c = 2000 N·s/m at 0.5 m/s extending: 1000 N.
    assert_eq!(spring_force(30_000.0, 0.1), 3000.0);
    assert_eq!(damper_force(2000.0, 0.5), 1000.0);
    // Extending reduces the push; compressing (v_up < 0) adds to it.
    assert_eq!(suspension_force(3000.0, damper_force(2000.0, 0.5)), 2000.0);
    assert_eq!(suspension_force(3000.0, damper_force(2000.0, -0.5)), 4000.0);
    // Ray hit 0.62 m below the hard point with 0.32 m wheels: 0.30 m of suspension.
    assert!((length_from_hit(0.62, 0.32) - 0.30).abs() < 1e-6);
}

#[test]
fn slip_angles_by_hand() {
    // 20 m/s forward, 1 m/s to the left, yaw 0.2 rad/s left, no steer; b = 1.2, c = 1.4, t = 1.5/1.6.
    // FL: vf = 20 − 0.2·0.75 = 19.85, vl = 1 + 0.2·1.2 = 1.24 → α = −atan(1.24/19.85) = −0.062388
    // RR: vf = 20 + 0.2·0.8 = 20.16, vl = 1 − 0.2·1.4 = 0.72 → α = −atan(0.72/20.16) = −0.035699
    let a = slip_angles(20.0, 1.0, 0.2, [0.0; 4], 1.2, 1.4, [1.5, 1.6], 0.5);
    assert!((a[0] + 0.062388).abs() < 1e-5, "{}", a[0]);
    assert!((a[3] + 0.035699).abs() < 1e-5, "{}", a[3]);
    // RL, with the rear track (ERRATA 3): vf = 20 − 0.2·0.8 = 19.84, vl = 0.72 →
    // α = −atan(0.72/19.84) = −0.036274 (with the front track's 0.75 it would be −0.036283).
    assert!((a[2] + 0.036274).abs() < 2e-6, "{}", a[2]);
}

#[test]
fn paper_form_agrees_for_small_angles() {
    // Paper eq. 3.1.1 (gripline signs): α_11 = δ·sgn(V) − atan((V_left + b·ω)/(|V| − t_f·ω/2)).
    let (v, vl, w, d, b, t) = (25.0f32, 0.5f32, 0.1f32, 0.03f32, 1.3f32, 1.5f32);
    let ours = slip_angles(v, -vl, w, [d, d, 0.0, 0.0], b, 1.2, [t, t], 0.5)[0];
    // Our v_left argument is the body's left velocity; the paper's V_x is to the right, hence −vl.
    let paper_ours = d - ((-vl + b * w) / (v - t * w / 2.0)).atan();
    // Rotating the contact velocity into the wheel frame gives δ − atan(v_l/v_f) exactly: only
    // rounding differs.
    assert!((ours - paper_ours).abs() < 1e-5, "{ours} vs {paper_ours}");
}

#[test]
fn slip_angle_is_finite_at_rest_and_spinning_on_the_spot() {
    let a = slip_angles(0.0, 0.0, 0.0, [0.6; 4], 1.2, 1.4, [1.5, 1.5], 0.5);
    assert!(a.iter().all(|x| x.is_finite()));
    let spin = slip_angles(0.0, 0.0, 3.0, [0.0; 4], 1.2, 1.4, [1.5, 1.5], 0.5);
    assert!(spin
        .iter()
        .all(|x| x.is_finite() && x.abs() <= std::f32::consts::FRAC_PI_2));
    assert!(slip_angle(0.0, 0.0, 0.5) == 0.0);
}

#[test]
fn lateral_force_below_and_above_the_clamp() {
    // C_cs = 15/rad, μ = 1.0, W = 4000 N. α = 0.03: 0.45·4000 = 1800 N. α = 0.2: clamped, 4000 N.
    assert!((lateral_force(lateral_mu_linear(0.03, 15.0, 1.0), 4000.0) - 1800.0).abs() < 1e-2);
    assert_eq!(
        lateral_force(lateral_mu_linear(0.2, 15.0, 1.0), 4000.0),
        4000.0
    );
    assert_eq!(
        lateral_force(lateral_mu_linear(-0.2, 15.0, 1.0), 4000.0),
        -4000.0
    );
}

#[test]
fn magic_formula_has_the_same_slope_and_peak() {
    let (cs, mu, c) = (15.0, 1.0, 1.35);
    let b = cs / (mu * c);
    let small = 1e-3;
    assert!((lateral_mu_magic(small, b, c, mu) / small - cs).abs() < 0.01);
    let peak = (0..2000)
        .map(|i| lateral_mu_magic(i as f32 * 1e-3, b, c, mu))
        .fold(0.0, f32::max);
    assert!((peak - mu).abs() < 1e-3);
    // Falls off past the peak: at 90° of slip, sin(C·π/2) = 0.853 of peak.
    assert!(
        (lateral_mu_magic(1.0e6, b, c, mu) - (c * std::f32::consts::FRAC_PI_2).sin()).abs() < 1e-3
    );
}

#[test]
fn transforms_round_trip() {
    let q = Quat::from_euler(glam::EulerRot::YXZ, 0.3, -0.2, 0.1);
    let v = Vec3::new(1.0, 2.0, 3.0);
    let back = world_to_local_direction(q, local_to_world_direction(q, v));
    assert!((back - v).length() < 1e-5);
    let p = local_to_world_point(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY, v);
    assert_eq!(p, Vec3::new(11.0, 2.0, 3.0));
}

#[test]
fn point_velocity_of_a_spinning_body() {
    // ω = 2 rad/s about +Y, point 1 m to the right: v = ω × r = (0,2,0) × (1,0,0) = (0,0,−2).
    let v = point_velocity(Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, Vec3::X);
    assert!((v - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
}

#[test]
fn projection_removes_the_normal_part() {
    let p = project_on_plane(Vec3::new(1.0, 5.0, 2.0), Vec3::new(0.0, 3.0, 0.0));
    assert_eq!(p, Vec3::new(1.0, 0.0, 2.0));
    assert_eq!(project_on_plane(Vec3::ONE, Vec3::ZERO), Vec3::ZERO);
    assert_eq!(
        project_on_plane(Vec3::ONE, Vec3::splat(f32::NAN)),
        Vec3::ZERO
    );
}

/// The four wheel loads of a 1000 kg car, b = c = 1.25 m, CoG 0.5 m high, under an
/// acceleration (m/s², forward and right), with no clamps.
fn loads_of_the_test_car(tracks: [f32; 2], a_forward: f32, a_right: f32) -> [f32; 4] {
    wheel_loads(
        1000.0,
        9.81,
        1.25,
        1.25,
        0.5,
        tracks,
        a_forward,
        a_right,
        [f32::MAX; 3],
    )
}

#[test]
fn accelerating_loads_the_rear() {
    let w = loads_of_the_test_car([1.5, 1.5], 5.0, 0.0);
    // By hand: static 9810/4 = 2452.5 N per wheel; eq. 4.1.8 moves h/L·M·a = 0.5/2.5·1000·5
    // = 1000 N to the rear axle, 500 N per wheel.
    for (i, expect) in [1952.5, 1952.5, 2952.5, 2952.5].into_iter().enumerate() {
        assert!((w[i] - expect).abs() < 0.1, "wheel {i}: {} N", w[i]);
    }
}

#[test]
fn rolling_resistance_by_hand() {
    // Engineering ToolBox table (parameters.md §4): 2.2 bar at 50 km/h gives 0.0106:
    // 0.005 + (1/2.2)·(0.01 + 0.0095·0.25) = 0.005 + 0.45455·0.012375 = 0.010625.
    let c = rolling_resistance_coefficient(2.2e5, 50.0 / 3.6);
    assert!((c - 0.010625).abs() < 1e-5, "{c}");
    // At rest, 3.0 bar: 0.005 + 0.01/3 = 0.008333 (table: 0.0083).
    assert!((rolling_resistance_coefficient(3.0e5, 0.0) - 0.0083333).abs() < 1e-6);
    // Force opposes motion: 3500 N at 2.5 bar, 130 km/h: 0.005 + 0.4·(0.01 + 0.0095·1.69) = 0.015422.
    let f = rolling_resistance(-130.0 / 3.6, 3500.0, 2.5e5);
    assert!((f - 3500.0 * 0.015422).abs() < 0.05, "{f}");
}

fn mustang() -> gripline::ValidCarSpec {
    gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap()
}

/// The step's drag is eq. 2.1.8 at the car's velocity, with the car file's C_d, A and ρ.
#[test]
fn the_steps_drag_is_eq_2_1_8() {
    use gripline::sandbox::{Plane, Sandbox};
    let spec = mustang();
    let a = &spec.spec().aero;
    let (cd, area, rho) = (
        a.drag_coefficient.unwrap(),
        a.frontal_area_m2.unwrap(),
        a.air_density_kg_m3.unwrap(),
    );
    let mut sim = Sandbox::new(spec, Plane::default());
    let v = Vec3::new(1.5, 0.0, -40.0);
    sim.chassis_mut().linear_velocity_world = v;
    let out = *sim.step(&gripline::DriverInput::default(), 1.0 / 240.0);
    // Eq. 2.1.8 at the step's start; the step averages it over its substep, in which the car
    // slows by a few mm/s (0.1 % of the force).
    let expect = drag(cd, area, rho, v);
    let got = out.forces.drag.force_world;
    assert!(
        (got - expect).length() < 2e-3 * expect.length(),
        "{got} vs {expect}"
    );
    // ½·0.35·2.3·1.225·(40² + 1.5²) = 789.9 N, by hand.
    assert!((expect.length() - 789.9).abs() < 0.5, "{}", expect.length());
}

/// Eq. 4.1.9 per axle, through the four-wheel loads (the rear, wider axle transfers less).
#[test]
fn four_wheel_loads_in_a_right_turn() {
    let w = loads_of_the_test_car([1.5, 1.6], 0.0, 3.0);
    assert!(
        w[0] > w[1] && w[2] > w[3],
        "left (outer) wheels gain in a right turn"
    );
    // Per-axle track, by hand: a/g·W_axle·h/t = 3/9.81·4905·0.5/1.5 = 500 N at the front,
    // /1.6 = 468.75 N at the (wider) rear.
    assert!(((w[0] - w[1]) / 2.0 - 500.0).abs() < 0.1, "{w:?}");
    assert!(((w[2] - w[3]) / 2.0 - 468.75).abs() < 0.1, "{w:?}");
}

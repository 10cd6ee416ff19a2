//! The paper's formulas as the paper writes them (in gripline's frame: Y up, −Z forward,
//! positive left), kept as test oracles. The step does not call them: it solves the same
//! physics as implicit rows (docs/paper.md says where each equation runs). Tests compare the
//! step's output with these, or check them by hand against the paper's numbers.

#![allow(dead_code, clippy::too_many_arguments)]

use glam::{Quat, Vec3};
/// The oracles use the pure-Rust libm, independent of the step's polynomial `atan`.
fn atan(x: f32) -> f32 {
    libm::atanf(x)
}

use gripline::forces::{drag_constant, rolling_resistance_coefficient};
use gripline::weight::{lateral_transfer, longitudinal_transfer, static_wheel_loads};

/// Traction force of a wheel from its torque (N), paper eq. 2.1.3: F = T/r.
pub fn traction_force(wheel_torque: f32, wheel_radius: f32) -> f32 {
    wheel_torque / wheel_radius
}

/// Largest traction force a wheel can transmit (N), paper eq. 2.1.4: μ·W.
pub fn max_traction(mu: f32, load: f32) -> f32 {
    mu * load.max(0.0)
}

/// Traction limited by grip: eq. 2.1.3 clamped to ±eq. 2.1.4. Past the limit the wheel slips.
pub fn limited_traction(wheel_torque: f32, wheel_radius: f32, mu: f32, load: f32) -> f32 {
    let max = max_traction(mu, load);
    traction_force(wheel_torque, wheel_radius).clamp(-max, max)
}

/// Brake force (N), paper eq. 2.1.5: −sgn(V_z)·C_brake. At standstill the step holds the car
/// with up to this force instead (see `docs/paper.md`, §5.4).
pub fn brake_force(v_forward: f32, brake_force_max: f32) -> f32 {
    if v_forward == 0.0 {
        0.0
    } else {
        -v_forward.signum() * brake_force_max
    }
}

/// Rolling resistance of a wheel (N), paper eq. 2.1.7: −sgn(V)·W·coefficient.
pub fn rolling_resistance(v: f32, load: f32, pressure_pa: f32) -> f32 {
    if v == 0.0 {
        return 0.0;
    }
    -v.signum() * load.max(0.0) * rolling_resistance_coefficient(pressure_pa, v.abs())
}

/// Aerodynamic drag (N), paper eq. 2.1.8: −½·C_d·A·ρ·V·|V|.
pub fn drag(cd: f32, area: f32, air_density: f32, v: Vec3) -> Vec3 {
    lumped_drag(drag_constant(cd, area, air_density), v)
}

/// Aerodynamic drag with the lumped constant (N), paper eq. 2.1.9: −C_drag·V·|V|.
pub fn lumped_drag(c_drag: f32, v: Vec3) -> Vec3 {
    -c_drag * v * v.length()
}

/// Planar lateral forces of the four tyres and their steer angles, as the paper's §3.3 uses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarTyreForces {
    /// Lateral force of each tyre in its own wheel frame, positive to the left (N).
    pub lateral: [f32; 4],
    /// Steer angle of each wheel, positive to the left (rad).
    pub steer: [f32; 4],
}

/// Net body-frame planar force (forward, left) from traction, resistances and the tyres' lateral
/// forces, paper eq. 3.1.4 in gripline's frame: the steered front tyres' lateral forces tilt with
/// their wheels, so part of them acts backwards (−F·sin δ) and part sideways (F·cos δ).
pub fn net_planar_force(longitudinal: f32, lateral_other: f32, t: &PlanarTyreForces) -> (f32, f32) {
    let mut fwd = longitudinal;
    let mut left = lateral_other;
    for i in 0..4 {
        fwd -= t.lateral[i] * t.steer[i].sin();
        left += t.lateral[i] * t.steer[i].cos();
    }
    (fwd, left)
}

/// Yaw torque about the centre of gravity (N·m, positive turns left), paper eq. 3.1.5 in
/// gripline's frame and with a track per axle: front lateral forces act b ahead of the centre,
/// rear ones c behind, and the rearward components of the steered front forces act at ±t_f/2.
pub fn yaw_torque(t: &PlanarTyreForces, b: f32, c: f32, track_front: f32) -> f32 {
    let (fl, fr) = (t.lateral[0], t.lateral[1]);
    let front = fl * t.steer[0].cos() + fr * t.steer[1].cos();
    let rear = t.lateral[2] + t.lateral[3];
    // A rearward force at the left wheel (x = −t/2) turns the car left; at the right wheel, right.
    let steer_couple = (fl * t.steer[0].sin() - fr * t.steer[1].sin()) * track_front * 0.5;
    front * b - rear * c + steer_couple
}

/// Linear acceleration from the net force, paper eq. 2.2.2: a = F/M.
pub fn linear_acceleration(force: Vec3, mass: f32) -> Vec3 {
    force / mass
}

/// Angular acceleration from body-frame torque, paper eq. 3.1.8: α = (T_x/I_x, T_y/I_y, T_z/I_z).
pub fn angular_acceleration(torque_body: Vec3, inertia: Vec3) -> Vec3 {
    torque_body / inertia
}

/// Explicit velocity update, paper eqs. 2.2.3 and 3.1.9: v = a·Δt + v₀.
pub fn integrate_velocity(v0: Vec3, acceleration: Vec3, dt: f32) -> Vec3 {
    acceleration * dt + v0
}

/// Position update, paper eq. 2.2.4: X = V·Δt + X₀.
pub fn integrate_position(x0: Vec3, v_world: Vec3, dt: f32) -> Vec3 {
    v_world * dt + x0
}

/// Damper force (N), paper eq. 4.1.5: F_d = c·(V_point · U_point). `v_up` is the velocity of the
/// hard point along the suspension axis relative to the ground, positive when extending.
pub fn damper_force(damping: f32, v_up: f32) -> f32 {
    damping * v_up
}

/// Suspension force (N, pushing the body up), paper eq. 4.1.6: F = F_s − F_d.
pub fn suspension_force(spring: f32, damper: f32) -> f32 {
    spring - damper
}

/// Suspension length from a ray hit (m), paper §4.3: hit distance − wheel radius.
pub fn length_from_hit(hit_distance: f32, wheel_radius: f32) -> f32 {
    hit_distance - wheel_radius
}

/// Magic Formula pure-slip curve (Pacejka): D·sin(C·atan(B·x − E·(B·x − atan(B·x)))).
///
/// `x` is the slip (slip ratio, or slip angle in rad), B the stiffness factor, C the shape
/// factor, D the peak, E the curvature factor. B·C·D is the slope at zero slip.
pub fn magic_formula(x: f32, b: f32, c: f32, d: f32, e: f32) -> f32 {
    let bx = b * x;
    d * libm::sinf(c * atan(bx - e * (bx - atan(bx))))
}

/// Slip angle of a wheel (rad) from its contact-patch velocity in the wheel's own frame, positive
/// when the wheel points left of where it travels (so the force it makes pushes left).
///
/// This is paper eq. 3.1.1 written per wheel: for a wheel steered by δ on a body moving with
/// (V_fwd, V_left) and yaw rate ω, `v_forward` and `v_left` here are the wheel-frame components
/// of V + ω × r, and the result equals δ·sgn(V) − atan(V_left,wheel / |V_fwd,wheel|) for small
/// angles. Low-speed fix (ERRATA 2): the divisor never drops below `min_speed`, so the angle
/// stays finite at rest, when creeping and when yawing on the spot.
pub fn slip_angle(v_forward: f32, v_left: f32, min_speed: f32) -> f32 {
    -atan(v_left / v_forward.abs().max(min_speed))
}

/// The four slip angles (FL, FR, RL, RR) of a car in planar motion (rad), paper eq. 3.1.1 in
/// gripline's frame with a track per axle (ERRATA 3).
///
/// `v_forward`, `v_left`: body velocity at the centre of gravity (m/s); `yaw_rate`: positive
/// left (rad/s); `steer`: road-wheel angles, positive left (rad); b, c: centre of gravity to
/// front/rear axle (m); `tracks`: front and rear track (m).
#[allow(clippy::too_many_arguments)]
pub fn slip_angles(
    v_forward: f32,
    v_left: f32,
    yaw_rate: f32,
    steer: [f32; 4],
    b: f32,
    c: f32,
    tracks: [f32; 2],
    min_speed: f32,
) -> [f32; 4] {
    // Contact-point velocity v + ω × r with r = (x = ±t/2, z = −b or +c) and ω about +Y:
    // forward part V_fwd + ω·x (in a left turn the left wheel, x < 0, moves slower: the paper's
    // |V_z| − t·ω/2), left part V_left − ω·z (the front, z = −b, moves left: V_left + b·ω).
    let mut out = [0.0; 4];
    let pos = [
        (-tracks[0] * 0.5, -b),
        (tracks[0] * 0.5, -b),
        (-tracks[1] * 0.5, c),
        (tracks[1] * 0.5, c),
    ];
    for i in 0..4 {
        let (x, z) = pos[i];
        let vf = v_forward + yaw_rate * x;
        let vl = v_left - yaw_rate * z;
        let (s, co) = libm::sincosf(steer[i]);
        // Rotate into the wheel frame (heading turned left by δ).
        let wf = vf * co + vl * s;
        let wl = -vf * s + vl * co;
        out[i] = slip_angle(wf, wl, min_speed);
    }
    out
}

/// Lateral friction coefficient from slip angle, paper eq. 3.1.2 clamped at max grip:
/// clamp(α·C_cs, −μ, μ).
pub fn lateral_mu_linear(alpha: f32, cornering_stiffness: f32, max_grip: f32) -> f32 {
    (alpha * cornering_stiffness).clamp(-max_grip, max_grip)
}

/// Lateral friction coefficient of the Magic-Formula shape μ·sin(C·atan(B·α)) (B·C·μ = C_cs, so
/// its initial slope equals the linear model's).
pub fn lateral_mu_magic(alpha: f32, b: f32, c: f32, max_grip: f32) -> f32 {
    magic_formula(alpha, b, c, max_grip, 0.0)
}

/// Lateral force of a wheel (N, positive left), paper eq. 3.1.3: μ_wheel·W_wheel.
pub fn lateral_force(mu_wheel: f32, load: f32) -> f32 {
    mu_wheel * load
}

/// The four wheel loads (N) after eqs. 4.1.7–4.1.9, in `Corner` order.
#[allow(clippy::too_many_arguments)]
pub fn wheel_loads(
    mass: f32,
    gravity: f32,
    b: f32,
    c: f32,
    h: f32,
    tracks: [f32; 2],
    a_forward: f32,
    a_right: f32,
    max: [f32; 3],
) -> [f32; 4] {
    let [wf, wr] = static_wheel_loads(mass * gravity, b, c);
    let dl = longitudinal_transfer(h, b + c, mass, a_forward, max[0]);
    let (wf, wr) = (wf - dl * 0.5, wr + dl * 0.5);
    let df = lateral_transfer(a_right, gravity, 2.0 * wf, h, tracks[0], max[1]);
    let dr = lateral_transfer(a_right, gravity, 2.0 * wr, h, tracks[1], max[2]);
    [wf + df, wf - df, wr + dr, wr - dr]
}

/// A body-frame direction in world space (paper `TransformDirection`).
pub fn local_to_world_direction(rotation: Quat, local_direction: Vec3) -> Vec3 {
    rotation * local_direction
}

/// A world direction in the body frame (paper `InverseTransformDirection`).
pub fn world_to_local_direction(rotation: Quat, world_direction: Vec3) -> Vec3 {
    rotation.inverse() * world_direction
}

/// A body-frame point in world space (paper `GetGlobalPosition`); `position` is the body origin.
pub fn local_to_world_point(position: Vec3, rotation: Quat, local_point: Vec3) -> Vec3 {
    position + rotation * local_point
}

/// Velocity of a world point fixed to a rigid body (paper `GetPointVelocity`):
/// v + ω × (p − centre of mass).
pub fn point_velocity(linear: Vec3, angular: Vec3, centre_of_mass: Vec3, point: Vec3) -> Vec3 {
    linear + angular.cross(point - centre_of_mass)
}

/// The component of `v` in the plane with normal `normal` (paper `ProjectOnPlane`); zero for a
/// zero or non-finite normal.
pub fn project_on_plane(v: Vec3, normal: Vec3) -> Vec3 {
    let n = normal.normalize_or_zero();
    if n == Vec3::ZERO {
        return Vec3::ZERO;
    }
    v - n * v.dot(n)
}

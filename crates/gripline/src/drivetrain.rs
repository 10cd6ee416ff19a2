//! Engine, clutch and gearbox state over time: idle and launch, rev limiter, automatic shifting
//! with hysteresis and a shift time, reverse (paper §4.1–4.2 plus ERRATA 7).

use crate::engine::{torque_at, wheel_torque};
use crate::input::Selector;
use crate::valid::ValidCarSpec;

/// The selected gear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Gear {
    /// Reverse.
    Reverse,
    /// Neutral: the engine is disconnected.
    #[default]
    Neutral,
    /// Forward gear n, 1-based.
    Forward(u8),
}

impl Gear {
    /// −1, 0 or n, for display and hashing.
    pub fn number(self) -> i32 {
        match self {
            Gear::Reverse => -1,
            Gear::Neutral => 0,
            Gear::Forward(n) => n as i32,
        }
    }
    /// `R`, `N` or the gear number.
    pub fn label(self) -> String {
        match self {
            Gear::Reverse => "R".into(),
            Gear::Neutral => "N".into(),
            Gear::Forward(n) => n.to_string(),
        }
    }
}

/// Runtime state of engine and gearbox. Holds no spec values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DrivetrainState {
    /// Engine speed (rad/s).
    pub engine_speed: f32,
    /// Engaged gear.
    pub gear: Gear,
    /// Gear being shifted into, while the clutch is open.
    pub shift_target: Option<Gear>,
    /// Time left in the current shift (s).
    pub shift_remaining: f32,
    /// The rev limiter is cutting fuel.
    pub limiter_cut: bool,
    /// The clutch is slipping (launch).
    pub clutch_slipping: bool,
    /// The engine has been started (speed initialised to idle).
    pub running: bool,
}

/// What the drivetrain delivers this substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct DriveOutput {
    /// Total drive torque at the driven wheels (N·m, positive forward).
    pub wheel_torque: f32,
    /// Engine torque (N·m).
    pub engine_torque: f32,
    /// The selector holds the driven wheels (Park).
    pub park_lock: bool,
}

impl DrivetrainState {
    /// Signed overall ratio g_k·G_0 of a gear (negative in reverse, 0 in neutral).
    pub(crate) fn ratio(spec: &ValidCarSpec, gear: Gear) -> f32 {
        let g = &spec.gearbox;
        match gear {
            Gear::Reverse => -g.reverse * g.final_drive,
            Gear::Neutral => 0.0,
            Gear::Forward(n) => g
                .ratios
                .get((n as usize).wrapping_sub(1))
                .map_or(0.0, |r| r * g.final_drive),
        }
    }

    fn start_shift(&mut self, spec: &ValidCarSpec, to: Gear) {
        if to == self.gear {
            return;
        }
        let t = spec.gearbox.shift_time;
        if t <= 0.0 || self.gear == Gear::Neutral || to == Gear::Neutral {
            self.gear = to;
            self.shift_target = None;
            self.shift_remaining = 0.0;
        } else {
            self.shift_target = Some(to);
            self.shift_remaining = t;
        }
    }

    /// One substep of the drivetrain. `wheel_spin` is the mean spin of the driven wheels
    /// (rad/s, positive rolling forward), `v_forward` the car's forward speed (m/s).
    pub(crate) fn update(
        &mut self,
        spec: &ValidCarSpec,
        selector: Selector,
        throttle: f32,
        wheel_spin: f32,
        v_forward: f32,
        dt: f32,
    ) -> DriveOutput {
        let e = &spec.engine;
        let g = &spec.gearbox;
        if !self.running || !self.engine_speed.is_finite() {
            self.engine_speed = e.idle;
            self.running = true;
        }
        // Finish a shift in progress.
        if let Some(target) = self.shift_target {
            self.shift_remaining -= dt;
            if self.shift_remaining <= 0.0 {
                self.gear = target;
                self.shift_target = None;
                self.shift_remaining = 0.0;
            }
        }
        let n_gears = g.ratios.len() as u8;
        let wheel_engine = |gear: Gear| wheel_spin * Self::ratio(spec, gear);
        // Selector and automatic shifting.
        if self.shift_target.is_none() {
            match selector {
                Selector::Neutral | Selector::Park => self.start_shift(spec, Gear::Neutral),
                Selector::Reverse => {
                    if self.gear != Gear::Reverse && v_forward < 1.0 {
                        self.start_shift(spec, Gear::Reverse);
                    }
                }
                Selector::Manual(n) => {
                    let n = n.clamp(1, n_gears);
                    self.start_shift(spec, Gear::Forward(n));
                }
                Selector::Drive => match self.gear {
                    Gear::Forward(k) if g.automatic => {
                        let scale =
                            g.part_throttle_scale + (1.0 - g.part_throttle_scale) * throttle;
                        let up = g.upshift * scale;
                        let down = g.downshift * scale;
                        let now = wheel_engine(Gear::Forward(k));
                        if k < n_gears && now >= up {
                            self.start_shift(spec, Gear::Forward(k + 1));
                        } else if k > 1 && now < down && wheel_engine(Gear::Forward(k - 1)) < up {
                            self.start_shift(spec, Gear::Forward(k - 1));
                        } else if k > n_gears {
                            self.start_shift(spec, Gear::Forward(n_gears));
                        }
                    }
                    // A manual box in Drive holds its gear; Manual(n) changes it.
                    Gear::Forward(_) => {}
                    _ => {
                        if v_forward > -1.0 {
                            self.start_shift(spec, Gear::Forward(1));
                        }
                    }
                },
            }
        }

        let park_lock = selector == Selector::Park;
        let ratio = if self.shift_target.is_some() {
            0.0
        } else {
            Self::ratio(spec, self.gear)
        };
        self.clutch_slipping = false;
        if ratio == 0.0 {
            // Clutch open: the engine revs freely toward a throttle-set speed.
            let target = e.idle + throttle * (e.redline - e.idle);
            let rate = 1.0 - crate::fastmath::exp(-dt / 0.25);
            self.engine_speed += (target - self.engine_speed) * rate;
            self.update_limiter(spec);
            return DriveOutput {
                wheel_torque: 0.0,
                engine_torque: 0.0,
                park_lock,
            };
        }
        let from_wheels = wheel_spin * ratio;
        // Launch (ERRATA 7): below the launch speed a slipping clutch holds the engine there and
        // passes the engine's full torque; with the throttle closed the clutch opens at idle.
        let launch = e.idle + throttle * (e.launch - e.idle);
        let (speed, engaged) = if from_wheels >= launch.max(e.idle) {
            (from_wheels, true)
        } else if throttle > 0.0 {
            self.clutch_slipping = true;
            (launch.max(e.idle), false)
        } else {
            (e.idle, false)
        };
        self.engine_speed = speed;
        self.update_limiter(spec);
        let fuel = if self.limiter_cut { 0.0 } else { throttle };
        let mut engine_torque = torque_at(&e.curve, speed) * fuel;
        if engaged {
            // Engine braking grows with speed; it fades out as the throttle opens.
            engine_torque -= (1.0 - fuel) * e.brake_torque * (speed / e.redline);
        } else if !self.clutch_slipping {
            engine_torque = 0.0;
        }
        // eq. 4.1.3 with the throttle already inside engine_torque (TP = 1 here).
        let wheel = wheel_torque(engine_torque, ratio, 1.0, g.loss, 1.0);
        DriveOutput {
            wheel_torque: wheel,
            engine_torque,
            park_lock,
        }
    }

    fn update_limiter(&mut self, spec: &ValidCarSpec) {
        let e = &spec.engine;
        if self.engine_speed >= e.redline {
            self.limiter_cut = true;
        } else if self.engine_speed < e.redline - e.hysteresis {
            self.limiter_cut = false;
        }
    }
}

use gripline::sandbox::{FlatGround, Sandbox};
use gripline::*;

#[test]
fn explore() {
    let spec = load_car_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cars/boxster-s-2004.toml")).unwrap();
    let mut sim = Sandbox::new(spec.clone(), FlatGround::default());
    for _ in 0..120 { sim.step(&DriverInput::default(), 1.0/60.0); }
    let o = sim.output();
    let fsum: f32 = o.forces[..4].iter().map(|f| f.force_world.y).sum();
    println!("settle: pos {:?} v {:?} susp sum {} mg {}", sim.chassis().position_world, sim.chassis().linear_velocity_world, fsum, spec.mass()*9.81);
    let mut t = 0.0; let mut printed = 0;
    let inp = DriverInput { throttle: 1.0, ..Default::default() };
    let mut last_gear = 0;
    while t < 60.0 {
        sim.step(&inp, 1.0/120.0); t += 1.0/120.0;
        let tel = sim.telemetry();
        if tel.gear.number() != last_gear || (t as i32) > printed {
            if (t as i32) > printed { printed = t as i32; }
            last_gear = tel.gear.number();
            println!("t {:.2} v {:.1} km/h gear {} rpm {:.0} loads {:?} acc {:?} slip {}", t, tel.speed_m_s*3.6, tel.gear.label(), engine::rpm(tel.engine_speed_rad_s), tel.wheels.map(|w| w.load_n as i32), tel.acceleration_body, tel.clutch_slipping);
        }
    }
}

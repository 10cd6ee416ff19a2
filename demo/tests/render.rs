//! The demo under Xvfb with Mesa's software Vulkan: a few hundred frames of the scripted
//! handbrake turn on the test area, then the screenshot must show sky and ground in many colours
//! and the car's tyres, the car must have driven forward and turned, and skid marks must lie
//! where the rear tyres slid. Needs `xvfb-run` (Debian: xvfb, mesa-vulkan-drivers); skipped without it
//! unless GRIPLINE_RENDER_TEST=1, which CI sets.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::Command;

#[test]
fn the_demo_renders_a_car_on_a_mountain_road() {
    if let Some(line) = render(&[]) {
        assert!(line.contains("\"physics\":\"rapier\""), "{line}");
    }
}

/// The same drive on Avian (`--physics avian`): the same checks of the handbrake turn, the HUD
/// and the picture.
#[test]
fn the_demo_renders_the_same_drive_on_avian() {
    if let Some(line) = render(&["--physics", "avian"]) {
        assert!(line.contains("\"physics\":\"avian\""), "{line}");
    }
}

/// Runs the headless handbrake drive with `extra` arguments and checks what it printed and
/// drew; the telemetry line, or `None` where xvfb-run is missing (the test is then skipped).
fn render(extra: &[&str]) -> Option<String> {
    let required = std::env::var("GRIPLINE_RENDER_TEST").is_ok_and(|v| v == "1");
    if !common::have("xvfb-run") {
        assert!(
            !required,
            "GRIPLINE_RENDER_TEST=1 but xvfb-run is not installed"
        );
        eprintln!("skipped: xvfb-run is not installed (apt-get install xvfb mesa-vulkan-drivers)");
        return None;
    }
    let tag = format!("{}-{}", std::process::id(), extra.join("-"));
    let shot = std::env::temp_dir().join(format!("gripline-demo-{tag}.png"));
    let runtime = std::env::temp_dir().join(format!("gripline-demo-xdg-{tag}"));
    std::fs::create_dir_all(&runtime).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x720x24"])
        .arg(env!("CARGO_BIN_EXE_gripline-demo"))
        // The same 5.5 s drive as 330 frames at one step each, drawn as 165 smaller frames:
        // lavapipe's cost is per pixel and per frame.
        .args([
            "--frames",
            "165",
            "--steps-per-frame",
            "2",
            "--size",
            "640x360",
            "--autodrive",
            "handbrake",
            "--screenshot",
        ])
        .arg(&shot)
        .args(extra)
        .env("WGPU_BACKEND", "vulkan")
        // Without a runtime directory the X client libraries complain on stderr.
        .env("XDG_RUNTIME_DIR", &runtime)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "demo failed:\n{stdout}\n{stderr}");
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .expect("a telemetry line");
    common::check_handbrake_turn(line);
    common::check_hud(line);
    // Nothing on stderr but the demo's own log lines: no error from the environment.
    let noise: Vec<&str> = stderr
        .lines()
        .filter(|l| {
            l.contains("ERROR") || l.to_lowercase().contains("error:") || l.contains("WARN")
        })
        .collect();
    assert!(
        noise.is_empty(),
        "the demo's stderr has errors or warnings:\n{}",
        noise.join("\n")
    );
    let png = std::fs::read(&shot).expect("the screenshot was written");
    common::check_picture(&png, line);
    let keep = std::env::var("GRIPLINE_SCREENSHOT").ok();
    if let Some(p) = keep {
        std::fs::copy(&shot, p).unwrap();
    }
    std::fs::remove_file(&shot).ok();
    std::fs::remove_dir_all(&runtime).ok();
    Some(line.to_string())
}

//! The web build in a real browser: headless Chromium with its software GL (SwiftShader) opens
//! `web/dist/` (built by `scripts/web.sh`) from a local server, the page runs the scripted
//! handbrake turn, and then
//! - the telemetry line the page writes into `#telemetry` must show the turn as natively (the car
//!   drove forward and turned, its tyres slid and locked, skid marks where the rear tyres slid);
//! - the page's reference-drive hash must equal the native one (the physics is bit-identical);
//! - the screenshot must show sky, ground and the car's tyres.
//!
//! Chromium is driven over its DevTools protocol. Skipped unless GRIPLINE_WEB_TEST=1
//! (`scripts/web.sh test` sets it); the screenshot is written to GRIPLINE_WEB_SCREENSHOT (default: a
//! file in the temporary folder, named in the output).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// Frames of the scripted drive (as the render test; GRIPLINE_WEB_FRAMES overrides it, to look at
/// the page sooner while debugging).
const FRAMES: u32 = 330;
/// The page must have written its telemetry within this.
const TIMEOUT: Duration = Duration::from_secs(30 * 60);

#[test]
fn the_demo_drives_in_a_headless_browser() {
    if std::env::var("GRIPLINE_WEB_TEST").ok().as_deref() != Some("1") {
        eprintln!("skipped: set GRIPLINE_WEB_TEST=1 (scripts/web.sh test builds and runs it)");
        return;
    }
    let dist = Path::new(env!("CARGO_MANIFEST_DIR")).join("../web/dist");
    assert!(
        dist.join("index.html").is_file() && dist.join("gripline-demo_bg.wasm").is_file(),
        "{} is not built: run scripts/web.sh",
        dist.display()
    );
    let browser = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| common::have(c))
        .expect("no chromium on the PATH (Debian: apt-get install chromium)");
    let port = serve(dist.clone());
    let mut chrome = Browser::launch(browser);
    let mut cdp = Cdp::connect(&chrome.ws_url);

    let target = cdp.call(None, "Target.createTarget", json!({"url": "about:blank"}));
    let target_id = target["targetId"].as_str().unwrap().to_string();
    let attached = cdp.call(
        None,
        "Target.attachToTarget",
        json!({"targetId": target_id, "flatten": true}),
    );
    let session = attached["sessionId"].as_str().unwrap().to_string();
    let s = Some(session.as_str());
    cdp.call(s, "Page.enable", json!({}));
    // The page 960 × 540, as the native headless window (a headless window's viewport is smaller).
    cdp.call(
        s,
        "Emulation.setDeviceMetricsOverride",
        json!({"width": 960, "height": 540, "deviceScaleFactor": 1, "mobile": false}),
    );
    let frames: u32 = std::env::var("GRIPLINE_WEB_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(FRAMES);
    let url = format!("http://127.0.0.1:{port}/?frames={frames}&autodrive=handbrake");
    let opened = Instant::now();
    cdp.call(s, "Page.navigate", json!({ "url": url }));

    let probe = "JSON.stringify({telemetry: document.getElementById('telemetry').textContent, \
                 first: document.body.dataset.firstFrameMs || '', \
                 loading: (document.getElementById('loading-text') || {}).textContent || ''})";
    let (line, first_frame_ms) = loop {
        std::thread::sleep(Duration::from_secs(2));
        let r = cdp.call(
            s,
            "Runtime.evaluate",
            json!({"expression": probe, "returnByValue": true}),
        );
        let v: Value = serde_json::from_str(r["result"]["value"].as_str().unwrap_or("{}"))
            .unwrap_or(Value::Null);
        let loading = v["loading"].as_str().unwrap_or("");
        assert!(
            !loading.contains("could not start"),
            "the page failed: {loading}"
        );
        let telemetry = v["telemetry"].as_str().unwrap_or("").to_string();
        if !telemetry.is_empty() {
            break (telemetry, v["first"].as_str().unwrap_or("").to_string());
        }
        assert!(
            opened.elapsed() < TIMEOUT,
            "no telemetry after {TIMEOUT:?} (page: {v})"
        );
    };
    let wall = opened.elapsed();
    let shot = cdp.call(s, "Page.captureScreenshot", json!({"format": "png"}));
    let png = base64_decode(shot["data"].as_str().expect("screenshot data"));
    chrome.close();

    let keep = std::env::var("GRIPLINE_WEB_SCREENSHOT").map_or_else(
        |_| std::env::temp_dir().join(format!("gripline-web-{}.png", std::process::id())),
        PathBuf::from,
    );
    std::fs::write(&keep, &png).unwrap();
    eprintln!(
        "browser: first frame {first_frame_ms} ms after the page opened; {frames} frames in {:.0} s; \
         screenshot {}\n{line}",
        wall.as_secs_f64(),
        keep.display()
    );
    assert!(
        first_frame_ms.parse::<f64>().is_ok_and(|ms| ms > 0.0),
        "the page never noted its first frame"
    );
    common::check_handbrake_turn(&line);
    common::check_picture(&png, &line);

    let spec = gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let native = format!("{:#018x}", gripline::sandbox::reference_drive(spec));
    let web: Value = serde_json::from_str(&line).expect("the telemetry line is JSON");
    assert_eq!(
        web["reference_drive_hash"].as_str(),
        Some(native.as_str()),
        "the browser's physics differs from native"
    );
}

/// Serves `root` on a free local port (GET only, one thread per connection).
fn serve(root: PathBuf) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let root = root.clone();
            std::thread::spawn(move || respond(stream, &root));
        }
    });
    port
}

fn respond(mut stream: TcpStream, root: &Path) {
    let mut reader = BufReader::new(stream.try_clone().unwrap());
    let mut request = String::new();
    if reader.read_line(&mut request).is_err() {
        return;
    }
    // Skip the headers.
    let mut header = String::new();
    while reader.read_line(&mut header).is_ok_and(|n| n > 2) {
        header.clear();
    }
    let path = request.split_whitespace().nth(1).unwrap_or("/");
    let path = path.split(['?', '#']).next().unwrap_or("/");
    let rel = if path == "/" {
        "index.html"
    } else {
        path.trim_start_matches('/')
    };
    let file = root.join(rel);
    let body = if rel.contains("..") {
        None
    } else {
        std::fs::read(&file).ok()
    };
    let (status, body) = match body {
        Some(b) => ("200 OK", b),
        None => ("404 Not Found", b"not found".to_vec()),
    };
    let mime = match file.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        _ => "text/plain; charset=utf-8",
    };
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(&body);
}

/// Headless Chromium with SwiftShader for WebGL, its DevTools on a free port.
struct Browser {
    child: Child,
    ws_url: String,
    _profile: TempDir,
}

impl Browser {
    fn launch(cmd: &str) -> Self {
        let profile = TempDir::new("gripline-chromium");
        let mut child = Command::new(cmd)
            .args([
                "--headless=new",
                "--no-sandbox",
                "--no-first-run",
                "--no-default-browser-check",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--ignore-gpu-blocklist",
                "--window-size=960,540",
                "--remote-debugging-port=0",
            ])
            .arg(format!("--user-data-dir={}", profile.0.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        let ws_url = loop {
            match lines.next() {
                Some(Ok(l)) => {
                    if let Some(url) = l.strip_prefix("DevTools listening on ") {
                        break url.trim().to_string();
                    }
                }
                _ => panic!("chromium exited before its DevTools listened"),
            }
        };
        // Keep draining chromium's log so it never blocks on a full pipe.
        std::thread::spawn(move || for _ in lines {});
        Self {
            child,
            ws_url,
            _profile: profile,
        }
    }

    fn close(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        self.close();
    }
}

/// A DevTools protocol connection (commands answered in order; events skipped).
struct Cdp {
    ws: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next: u64,
}

impl Cdp {
    fn connect(url: &str) -> Self {
        let (ws, _) = tungstenite::connect(url).unwrap();
        Self { ws, next: 1 }
    }

    fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        let id = self.next;
        self.next += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(tungstenite::Message::text(msg.to_string()))
            .unwrap();
        loop {
            let m = self.ws.read().unwrap();
            let Ok(text) = m.to_text() else { continue };
            let v: Value = serde_json::from_str(text).unwrap_or(Value::Null);
            if v["id"].as_u64() == Some(id) {
                assert!(v["error"].is_null(), "{method}: {}", v["error"]);
                return v["result"].clone();
            }
        }
    }
}

/// A folder removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(prefix: &str) -> Self {
        let p = std::env::temp_dir().join(format!("{prefix}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Standard base64 (the screenshot's encoding).
fn base64_decode(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0;
    for c in s.bytes().filter(|&c| c != b'=') {
        acc = (acc << 6) | u32::from(value(c));
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

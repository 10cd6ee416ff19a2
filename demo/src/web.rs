//! The demo in a browser: options from the page's URL, the telemetry line into the page, the
//! loading indicator taken down at the first frame.

use wasm_bindgen::JsCast;

fn document() -> Option<web_sys::Document> {
    web_sys::window()?.document()
}

/// The page URL's query (`?car=cars/x.toml&frames=330&autodrive=handbrake&no-effects`) as the
/// demo's command-line arguments.
pub fn query_args() -> Vec<String> {
    let Some(search) = web_sys::window().and_then(|w| w.location().search().ok()) else {
        return Vec::new();
    };
    let Ok(params) = web_sys::UrlSearchParams::new_with_str(&search) else {
        return Vec::new();
    };
    let mut args = Vec::new();
    for (key, flag) in [("car", "--car"), ("frames", "--frames")] {
        if let Some(v) = params.get(key) {
            args.extend([flag.to_string(), v]);
        }
    }
    if let Some(v) = params.get("autodrive") {
        args.push("--autodrive".into());
        if !v.is_empty() {
            args.push(v);
        }
    }
    if params.has("no-effects") {
        args.push("--no-effects".into());
    }
    args
}

/// Writes the headless run's telemetry line to the console and into `#telemetry`.
pub fn report(line: &str) {
    web_sys::console::log_1(&line.into());
    if let Some(el) = document().and_then(|d| d.get_element_by_id("telemetry")) {
        el.set_text_content(Some(line));
    }
}

/// Shows an error in place of the loading indicator.
pub fn fail(message: &str) {
    web_sys::console::error_1(&message.into());
    if let Some(el) = document().and_then(|d| d.get_element_by_id("loading-text")) {
        el.set_text_content(Some(&format!("gripline could not start: {message}")));
    }
    if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
        let _ = el.class_list().add_1("failed");
    }
}

/// The first frame is drawn: hide the loading indicator, note the time since the page opened
/// (`data-first-frame-ms` on `<body>`), give the canvas the keyboard.
pub fn first_frame() {
    let Some(doc) = document() else { return };
    if let Some(el) = doc.get_element_by_id("loading") {
        el.remove();
    }
    let now = web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now());
    if let Some(body) = doc.body() {
        let _ = body.set_attribute("data-first-frame-ms", &format!("{now:.0}"));
    }
    if let Some(canvas) = doc
        .get_element_by_id("gripline")
        .and_then(|e| e.dyn_into::<web_sys::HtmlElement>().ok())
    {
        let _ = canvas.focus();
    }
}

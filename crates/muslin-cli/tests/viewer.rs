//! The viewer page, preview.png, `muslin render` and `muslin view`
//! (docs/viewer.md). Pictures are checked by structure (garment-coloured
//! pixels where the garment is, a body silhouette), never against a stored
//! image. The browser test drives Debian's `chromium` over the DevTools
//! protocol and is skipped, saying so, only when chromium is not installed.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn muslin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_muslin"))
        .args(args)
        .output()
        .expect("muslin runs")
}

fn succeeded(o: &Output) {
    assert!(
        o.status.success(),
        "muslin failed ({:?}): {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A cloth falling onto a sphere that it does not cover: the body shows
/// below it in every view. Frames every 20 steps.
const SMALL_SCENE: &str = r#"
name = "viewer sphere"
[simulation]
steps = 200
frames_every = 20

[[object]]
builtin = "sphere"
radius = 0.25
faces = 800

[[piece]]
name = "front panel"
rectangle = [0.4, 0.4]
spacing = 0.02
position = [0.0, 0.3, 0.0]
center = true
"#;

/// Runs the small scene into a fresh folder.
fn small_run() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, SMALL_SCENE).unwrap();
    let out = dir.path().join("out");
    succeeded(&muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]));
    (dir, out)
}

/// A pixel rectangle [x0, x1) × [y0, y1) as (x0, y0, x1, y1).
type Rect = (usize, usize, usize, usize);

struct Picture {
    width: usize,
    height: usize,
    /// RGB bytes, row-major from the top.
    rgb: Vec<u8>,
}

impl Picture {
    fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Pixels in [x0, x1) × [y0, y1) for which `test` holds.
    fn count(
        &self,
        (x0, y0, x1, y1): (usize, usize, usize, usize),
        test: impl Fn([u8; 3]) -> bool,
    ) -> usize {
        let mut n = 0;
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                n += usize::from(test(self.pixel(x, y)));
            }
        }
        n
    }
}

fn decode_png(bytes: &[u8]) -> Picture {
    let decoder = png::Decoder::new(bytes);
    let mut reader = decoder.read_info().expect("a valid PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Picture {
        width: info.width as usize,
        height: info.height as usize,
        rgb,
    }
}

fn read_png(path: &Path) -> Picture {
    decode_png(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// The first piece's colour, shaded: clearly blue.
fn is_garment_blue([r, g, b]: [u8; 3]) -> bool {
    i32::from(b) > i32::from(r) + 50 && i32::from(b) > i32::from(g) + 15
}

/// The body's grey (shaded), not the light background.
fn is_body_grey([r, g, b]: [u8; 3]) -> bool {
    r.abs_diff(g) < 10 && g.abs_diff(b) < 10 && (40..200).contains(&g)
}

/// Strongly coloured (a map colour, not grey or cream).
fn is_saturated(p: [u8; 3]) -> bool {
    p.iter().max().unwrap() - p.iter().min().unwrap() > 60
}

#[test]
fn preview_png_shows_the_garment_and_the_body_in_three_views() {
    let (_tmp, out) = small_run();
    for file in ["index.html", "preview.png", "report.json"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let pic = read_png(&out.join("preview.png"));
    assert_eq!(
        (pic.width, pic.height),
        (1200, 600),
        "three 400 × 600 views"
    );
    for view in 0..3 {
        let panel = (400 * view, 0, 400 * (view + 1), 600);
        let area = 400 * 600;
        let garment = pic.count(panel, is_garment_blue);
        let body = pic.count(panel, is_body_grey);
        assert!(garment > area / 50, "view {view}: {garment} garment pixels");
        assert!(body > area / 100, "view {view}: {body} body pixels");
        // The garment hangs over the sphere: more of it in the top half.
        let top = pic.count((400 * view, 0, 400 * (view + 1), 300), is_garment_blue);
        assert!(
            2 * top > garment,
            "view {view}: garment pixels {top} of {garment} in the top half"
        );
    }
}

#[test]
fn render_draws_every_mode_and_view_of_a_saved_folder() {
    let (tmp, out) = small_run();
    let dir = out.to_str().unwrap();
    let mut saturated = Vec::new();
    for mode in ["fabric", "strain", "contact"] {
        let file = tmp.path().join(format!("{mode}.png"));
        succeeded(&muslin(&[
            "render",
            dir,
            "--mode",
            mode,
            "--out",
            file.to_str().unwrap(),
            "-q",
        ]));
        let pic = read_png(&file);
        assert_eq!((pic.width, pic.height), (1200, 600));
        saturated.push(pic.count((0, 0, 1200, 600), is_saturated));
        assert!(
            pic.count((0, 0, 1200, 600), is_body_grey) > 1000,
            "{mode}: body missing"
        );
    }
    assert!(
        saturated.iter().all(|&n| n > 1000),
        "every mode colours the garment: {saturated:?}"
    );
    for view in ["front", "side", "back"] {
        let file = tmp.path().join(format!("{view}.png"));
        succeeded(&muslin(&[
            "render",
            dir,
            "--view",
            view,
            "--size",
            "160x120",
            "--out",
            file.to_str().unwrap(),
        ]));
        let pic = read_png(&file);
        assert_eq!((pic.width, pic.height), (160, 120));
        assert!(pic.count((0, 0, 160, 120), is_garment_blue) > 100, "{view}");
    }
    let file = tmp.path().join("frame.png");
    succeeded(&muslin(&[
        "render",
        dir,
        "--frame",
        "0",
        "--view",
        "front",
        "--out",
        file.to_str().unwrap(),
    ]));
    // The first frame (step 20) is still high above the sphere: another picture.
    assert_ne!(
        read_png(&file).rgb,
        read_png(&tmp.path().join("front.png")).rgb
    );

    let bad = muslin(&["render", dir, "--size", "0x10", "--out", "x.png"]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = muslin(&["render", dir, "--frame", "99", "--out", "x.png"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("10 frames"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    // Without index.html the rest lengths are unknown: strain says so.
    std::fs::remove_file(out.join("index.html")).unwrap();
    let bad = muslin(&["render", dir, "--mode", "strain", "--out", "x.png"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("rest lengths"));
}

#[test]
fn page_holds_the_runs_data() {
    let (_tmp, out) = small_run();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        !html.contains("src=\"http") && !html.contains("href=\"http"),
        "no network"
    );
    let open = r#"<script type="application/json" id="muslin-data">"#;
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(data["format"], "muslin-viewer-1");
    assert_eq!(data["frames"]["count"], 10);
    assert_eq!(data["frames"]["particles"], data["report"]["particles"]);
    assert_eq!(data["report"]["steps"], 200);
    assert_eq!(data["cloth"]["pieces"][0]["name"], "front panel");
    assert!(
        data["cloth"]["rest_edges"].is_string() && data["cloth"]["contact_pressure"].is_string()
    );
    assert!(data["object"]["positions"].is_string());
}

/// A GET: the head and the body (by Content-Length, else to the close).
fn http_get(port: u16, path: &str) -> (String, Vec<u8>) {
    let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    let mut reader = BufReader::new(stream);
    write!(
        reader.get_mut(),
        "GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut head = String::new();
    let mut length = None;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).unwrap() == 0 || line == "\r\n" {
            break;
        }
        if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
            length = v.trim().parse::<usize>().ok();
        }
        head.push_str(&line);
    }
    let mut body = Vec::new();
    match length {
        Some(n) => {
            body.resize(n, 0);
            reader.read_exact(&mut body).unwrap();
        }
        None => {
            reader.read_to_end(&mut body).unwrap();
        }
    }
    (head, body)
}

/// Kills the child when dropped (a failing test leaves no server behind).
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn view_serves_the_folder_and_needs_no_browser() {
    let (_tmp, out) = small_run();
    let mut child = Reaped(
        Command::new(env!("CARGO_BIN_EXE_muslin"))
            .args(["view", out.to_str().unwrap(), "--port", "0", "--no-open"])
            .env_remove("DISPLAY")
            .stdout(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut line = String::new();
    BufReader::new(child.0.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"));
    assert!(line.contains("file://"), "{line}");
    let port: u16 = url
        .trim_start_matches("http://127.0.0.1:")
        .trim_end_matches('/')
        .parse()
        .unwrap();
    let (head, body) = http_get(port, "/");
    assert!(
        head.starts_with("HTTP/1.1 200") && head.contains("text/html"),
        "{head}"
    );
    assert_eq!(body, std::fs::read(out.join("index.html")).unwrap());
    let (head, body) = http_get(port, "/frames/index.json");
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(serde_json::from_slice::<Value>(&body).is_ok());
    assert!(http_get(port, "/../small.toml")
        .0
        .starts_with("HTTP/1.1 404"));

    let missing = muslin(&["view", "/no/such/folder", "--no-open"]);
    assert_eq!(missing.status.code(), Some(2));
}

// --- headless Chromium over the DevTools protocol ---------------------------

const CHROMIUM: &str = "/usr/bin/chromium";

/// One page of a headless Chromium, driven over the DevTools protocol.
struct Browser {
    _process: Reaped,
    _profile: tempfile::TempDir,
    socket: tungstenite::WebSocket<TcpStream>,
    next_id: u64,
    /// Console errors, uncaught exceptions and error log entries, as text.
    errors: Vec<String>,
    shots: usize,
}

impl Browser {
    /// Starts chromium (flags of docs/viewer.md) with a fresh profile and
    /// attaches to its blank page; `None` when chromium is not installed.
    fn start(width: u32, height: u32) -> Option<Browser> {
        if !Path::new(CHROMIUM).exists() {
            return None;
        }
        let profile = tempfile::tempdir().unwrap();
        let mut child = Reaped(
            Command::new(CHROMIUM)
                .args([
                    "--headless",
                    "--no-sandbox",
                    "--disable-gpu",
                    "--enable-unsafe-swiftshader",
                    "--disable-quic",
                    "--no-first-run",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                    "--remote-debugging-port=0",
                    &format!("--window-size={width},{height}"),
                    &format!("--user-data-dir={}", profile.path().display()),
                    "about:blank",
                ])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("chromium starts"),
        );
        // "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/…";
        // stderr is drained to the end, or a full pipe would stall chromium.
        let stderr = BufReader::new(child.0.stderr.take().unwrap());
        let (sender, receiver) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in stderr.lines().map_while(Result::ok) {
                if let Some(rest) = line.split("DevTools listening on ws://127.0.0.1:").nth(1) {
                    let _ = sender.send(rest.split('/').next().and_then(|p| p.parse::<u16>().ok()));
                }
            }
        });
        let port = receiver
            .recv_timeout(Duration::from_secs(30))
            .ok()
            .flatten();
        let port = port.expect("chromium prints its DevTools port");
        let (_, list) = http_get(port, "/json/list");
        let targets: Value = serde_json::from_slice(&list).unwrap();
        let page = targets
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["type"] == "page")
            .expect("a page target");
        let ws = page["webSocketDebuggerUrl"].as_str().unwrap().to_string();
        let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(60)))
            .unwrap();
        let (socket, _) = tungstenite::client(ws.as_str(), stream).expect("DevTools websocket");
        let mut browser = Browser {
            _process: child,
            _profile: profile,
            socket,
            next_id: 0,
            errors: Vec::new(),
            shots: 0,
        };
        for method in ["Runtime.enable", "Log.enable", "Page.enable"] {
            browser.call(method, json!({}));
        }
        Some(browser)
    }

    /// Sends a command and waits for its result, collecting error events.
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let message = json!({ "id": id, "method": method, "params": params }).to_string();
        self.socket
            .send(tungstenite::Message::text(message))
            .unwrap();
        loop {
            let message = self.socket.read().expect("a DevTools message");
            let Ok(text) = message.to_text() else {
                continue;
            };
            let Ok(value) = serde_json::from_str::<Value>(text) else {
                continue;
            };
            if value["id"] == id {
                assert!(value.get("error").is_none(), "{method}: {}", value["error"]);
                return value["result"].clone();
            }
            self.note_event(&value);
        }
    }

    fn note_event(&mut self, event: &Value) {
        let params = &event["params"];
        match event["method"].as_str() {
            Some("Runtime.consoleAPICalled") if params["type"] == "error" => {
                let args: Vec<String> = params["args"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|a| {
                        a["value"]
                            .as_str()
                            .map(String::from)
                            .unwrap_or_else(|| a["description"].to_string())
                    })
                    .collect();
                self.errors
                    .push(format!("console.error: {}", args.join(" ")));
            }
            Some("Runtime.exceptionThrown") => {
                self.errors
                    .push(format!("exception: {}", params["exceptionDetails"]));
            }
            Some("Log.entryAdded") if params["entry"]["level"] == "error" => {
                self.errors
                    .push(format!("log: {}", params["entry"]["text"]));
            }
            _ => {}
        }
    }

    /// Evaluates `expression` (awaiting a promise) and returns its value.
    fn eval(&mut self, expression: &str) -> Value {
        let result = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "awaitPromise": true, "returnByValue": true }),
        );
        assert!(
            result.get("exceptionDetails").is_none(),
            "{expression}: {}",
            result["exceptionDetails"]
        );
        result["result"]["value"].clone()
    }

    /// Opens `url` and waits until the viewer says it has drawn its scene.
    fn open_viewer(&mut self, url: &str, timeout: Duration) {
        self.call("Page.navigate", json!({ "url": url }));
        let start = Instant::now();
        while self.eval("window.muslinReady === true") != json!(true) {
            assert!(
                start.elapsed() < timeout,
                "the viewer was not ready in {timeout:?}; errors: {:?}",
                self.errors
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits two animation frames (a change is drawn), then takes a screenshot.
    fn screenshot(&mut self) -> Picture {
        self.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))");
        let shot = self.call("Page.captureScreenshot", json!({ "format": "png" }));
        let bytes = muslin_cli::render::base64::decode(shot["data"].as_str().unwrap()).unwrap();
        // MUSLIN_VIEWER_SHOTS=DIR keeps the screenshots, for a look.
        if let Some(dir) = std::env::var_os("MUSLIN_VIEWER_SHOTS") {
            self.shots += 1;
            let _ = std::fs::write(
                Path::new(&dir).join(format!("shot{}.png", self.shots)),
                &bytes,
            );
        }
        decode_png(&bytes)
    }
}

fn file_url(path: &Path) -> String {
    format!("file://{}", std::fs::canonicalize(path).unwrap().display())
}

/// The garment's screen box and the canvas, in page pixels.
fn garment_box(browser: &mut Browser) -> (Rect, Rect) {
    let b = browser.eval("JSON.parse(JSON.stringify(window.muslin.garmentBox()))");
    let px = |v: &Value| v.as_f64().unwrap().max(0.0) as usize;
    let canvas = &b["canvas"];
    (
        (
            px(&b["x0"]),
            px(&b["y0"]),
            px(&b["x1"]) + 1,
            px(&b["y1"]) + 1,
        ),
        (
            px(&canvas["left"]),
            px(&canvas["top"]),
            px(&canvas["right"]),
            px(&canvas["bottom"]),
        ),
    )
}

#[test]
fn page_draws_the_garment_in_headless_chromium() {
    let Some(mut browser) = Browser::start(1200, 800) else {
        eprintln!("SKIPPED page_draws_the_garment_in_headless_chromium: {CHROMIUM} is not installed (apt-get install -y chromium)");
        return;
    };
    let (_tmp, out) = small_run();
    browser.open_viewer(&file_url(&out.join("index.html")), Duration::from_secs(30));
    assert_eq!(
        browser.eval("window.muslin.frameCount()"),
        json!(11),
        "10 frames and the final state"
    );

    let fabric = browser.screenshot();
    let (garment, canvas) = garment_box(&mut browser);
    let (gx0, gy0, gx1, gy1) = garment;
    let box_area = (gx1 - gx0) * (gy1 - gy0);
    assert!(box_area > 2000, "the garment is on screen: {garment:?}");
    let inside = fabric.count(garment, is_garment_blue);
    assert!(
        inside > box_area / 5,
        "garment-blue pixels in the garment's box: {inside} of {box_area}"
    );
    let canvas_blue = fabric.count(canvas, is_garment_blue);
    assert!(
        canvas_blue - inside < inside / 20,
        "blue pixels outside the garment's box: {} (inside {inside})",
        canvas_blue - inside
    );
    assert!(
        fabric.count(canvas, is_body_grey) > 1000,
        "the body is drawn"
    );

    // The coarse mesh drawn while playing covers the same garment with
    // fewer triangles, in its colours.
    let counts = browser.eval("window.muslin.detail('coarse')");
    let (full, coarse) = (
        counts["full"].as_u64().unwrap(),
        counts["coarse"].as_u64().unwrap(),
    );
    assert!(coarse > 0 && coarse * 3 < full, "{counts}");
    let coarse_pic = browser.screenshot();
    let coarse_inside = coarse_pic.count(garment, is_garment_blue);
    assert!(
        coarse_inside * 10 > inside * 8 && coarse_inside * 100 < inside * 105,
        "coarse mesh: {coarse_inside} garment-blue pixels, full mesh {inside}"
    );
    assert!(coarse_pic.count(canvas, is_garment_blue) - coarse_inside < inside / 20);
    browser.eval("window.muslin.detail('auto')");

    for mode in ["strain", "contact", "seams"] {
        browser.eval(&format!("window.muslin.setMode('{mode}')"));
        let pic = browser.screenshot();
        assert_ne!(pic.rgb, fabric.rgb, "{mode}: the picture changed");
        if mode != "seams" {
            assert!(
                pic.count(garment, is_saturated) > box_area / 10,
                "{mode}: map colours on the garment"
            );
        }
        assert!(
            pic.count(garment, is_garment_blue) < inside,
            "{mode}: not the fabric colours"
        );
    }
    let note = browser.eval("document.getElementById('note').textContent");
    assert!(note.as_str().unwrap().contains("no seams"), "{note}");

    browser.eval("window.muslin.setMode('fabric'); window.muslin.setView('side')");
    let side = browser.screenshot();
    assert!(
        side.count(canvas, is_garment_blue) > box_area / 10,
        "side view shows the garment"
    );
    browser.eval("window.muslin.setFrame(0)");
    assert_ne!(
        browser.screenshot().rgb,
        side.rgb,
        "frame 0 differs from the final state"
    );
    let played = browser.eval("window.muslin.benchPlay(0.5)");
    assert!(played["shown"].as_u64().unwrap() > 0, "{played}");

    assert!(
        browser.errors.is_empty(),
        "console errors: {:#?}",
        browser.errors
    );
}

/// The page's speed with a 50 000-particle, 300-frame recording: load time
/// (navigation start to the first drawn scene) and the display rate while
/// playing one recorded frame per displayed frame. Not run by default (the
/// recording takes minutes); docs/viewer.md has the command and numbers.
/// Set MUSLIN_VIEWER_BENCH_DIR to an output folder of viewer/test/bench-50k.toml
/// to skip the run.
#[test]
#[ignore]
fn bench_page_with_50k_particles_and_300_frames() {
    let Some(mut browser) = Browser::start(1200, 800) else {
        eprintln!("SKIPPED: {CHROMIUM} is not installed");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = match std::env::var_os("MUSLIN_VIEWER_BENCH_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => {
            let scene = concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../viewer/test/bench-50k.toml"
            );
            let out = tmp.path().join("out");
            succeeded(&muslin(&[
                "run",
                scene,
                "--out",
                out.to_str().unwrap(),
                "-q",
            ]));
            out
        }
    };
    let size = std::fs::metadata(out.join("index.html")).unwrap().len();
    browser.open_viewer(&file_url(&out.join("index.html")), Duration::from_secs(60));
    let load_ms = browser.eval("window.muslinLoadMs").as_f64().unwrap();
    // The frames are decoded after the first draw; muslinReady waits for them.
    let frames_ms = browser.eval("window.muslinFramesMs").as_f64().unwrap();
    let frames = browser.eval("window.muslin.frameCount()");
    let update_ms = browser.eval(
        "(() => { const t = performance.now(); for (let i = 0; i < 20; i++) window.muslin.setFrame(i); return (performance.now() - t) / 20; })()",
    );
    eprintln!("frame update (JS, no drawing): {update_ms} ms");
    // The full mesh drawn while playing, then the default (auto: the
    // coarse mesh while playing a recording this large).
    let counts = browser.eval("window.muslin.detail('full')");
    let full = browser.eval("window.muslin.benchPlay(5)");
    browser.eval("window.muslin.detail('auto')");
    let played = browser.eval("window.muslin.benchPlay(5)");
    browser.eval("window.muslin.setMode('strain')");
    let strain = browser.eval("window.muslin.benchPlay(5)");
    let fps = |v: &Value| v["fps"].as_f64().unwrap();
    eprintln!(
        "page {:.1} MB, {frames} timeline entries: loaded (first drawn scene) in {load_ms:.0} ms, frames decoded in {frames_ms:.0} ms; playing {:.1} fps (fabric), {:.1} fps (strain); {:.1} fps drawing the full mesh (fabric); triangles {counts}",
        size as f64 / 1e6,
        fps(&played),
        fps(&strain),
        fps(&full),
    );
    assert!(
        browser.errors.is_empty(),
        "console errors: {:#?}",
        browser.errors
    );
    assert!(load_ms < 2000.0, "load took {load_ms} ms");
}

//! `muslin view DIR [--port P] [--no-open]`: serves an output folder on
//! 127.0.0.1 so its index.html (the viewer) can be opened in a browser, and
//! opens one when there is one. Writes index.html first when the folder has
//! none (a run of an older muslin): then without strain and contact maps.

use crate::error::CliError;
use crate::render::{page, saved};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};

#[derive(clap::Args)]
pub struct ViewArgs {
    /// Output folder of a run.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Port on 127.0.0.1 (0: any free port).
    #[arg(long, default_value_t = 8017)]
    pub port: u16,
    /// Do not try to open a browser.
    #[arg(long)]
    pub no_open: bool,
}

pub fn run(args: &ViewArgs, quiet: bool) -> Result<(), CliError> {
    let dir = &args.dir;
    if !dir.join("cloth.obj").is_file() && !dir.join("index.html").is_file() {
        return Err(CliError::input(format!(
            "{} is not a muslin output folder (no cloth.obj, no index.html)",
            dir.display()
        )));
    }
    if !dir.join("index.html").is_file() {
        page::write_page(dir, &saved::read_run(dir)?)?;
    }
    let listener = TcpListener::bind(("127.0.0.1", args.port))
        .map_err(|e| CliError::failure(format!("cannot listen on 127.0.0.1:{}: {e}", args.port)))?;
    let port = listener.local_addr().map(|a| a.port()).unwrap_or(args.port);
    let url = format!("http://127.0.0.1:{port}/");
    let file =
        std::fs::canonicalize(dir.join("index.html")).unwrap_or_else(|_| dir.join("index.html"));
    // The URL goes out even with --quiet: it is what the command is for.
    let _ = quiet;
    println!(
        "Serving {} at {url} (Ctrl-C stops); the page also opens as file://{}",
        dir.display(),
        file.display()
    );
    let _ = std::io::stdout().flush();
    if !args.no_open {
        open_browser(&url);
    }
    for stream in listener.incoming().flatten() {
        let root = dir.clone();
        std::thread::spawn(move || {
            let _ = serve(stream, &root);
        });
    }
    Ok(())
}

/// Starts the desktop's browser when there is a desktop; failing is fine.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        Some("open")
    } else if cfg!(target_os = "windows") {
        Some("explorer")
    } else if std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some()
    {
        Some("xdg-open")
    } else {
        None
    };
    if let Some(opener) = opener {
        let _ = std::process::Command::new(opener)
            .arg(url)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn();
    }
}

/// The file under `root` that a request path names, if it stays inside.
fn resolve(root: &Path, request: &str) -> Option<PathBuf> {
    let path = request.split(['?', '#']).next()?.trim_start_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    let relative = Path::new(path);
    relative
        .components()
        .all(|c| matches!(c, Component::Normal(_)))
        .then(|| root.join(relative))
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("json") => "application/json",
        Some("png") => "image/png",
        Some("obj") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// Answers one GET (or HEAD) request with a file of the folder.
fn serve(stream: TcpStream, root: &Path) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    reader.read_line(&mut request)?;
    let mut line = String::new();
    while reader.read_line(&mut line)? > 2 {
        line.clear();
    }
    let mut words = request.split_whitespace();
    let method = words.next().unwrap_or("");
    let target = words.next().unwrap_or("/");
    let mut out = stream;
    let file = resolve(root, target).filter(|p| p.is_file());
    match (method, file) {
        ("GET" | "HEAD", Some(path)) => {
            let body = std::fs::read(&path)?;
            write!(
                out,
                "HTTP/1.1 200 OK\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
                content_type(&path),
                body.len()
            )?;
            if method == "GET" {
                out.write_all(&body)?;
            }
        }
        ("GET" | "HEAD", None) => {
            out.write_all(b"HTTP/1.1 404 Not Found\r\nContent-Length: 10\r\nConnection: close\r\n\r\nnot found\n")?;
        }
        _ => {
            out.write_all(b"HTTP/1.1 405 Method Not Allowed\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")?;
        }
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_stay_inside_the_folder() {
        let root = Path::new("/out");
        assert_eq!(resolve(root, "/"), Some(root.join("index.html")));
        assert_eq!(
            resolve(root, "/frames/index.json?x=1"),
            Some(root.join("frames/index.json"))
        );
        assert_eq!(resolve(root, "/../etc/passwd"), None);
        assert_eq!(resolve(root, "//etc/passwd"), Some(root.join("etc/passwd")));
    }
}

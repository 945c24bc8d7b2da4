//! The live page: a small HTTP server (`--http 127.0.0.1:PORT`) with one page that shows each
//! step as it lands (foot, strike pattern and index, `T_c`, `T_c/T`, `m_e`, `mu_c`, and a
//! running chart of `m_e` per foot), pushed with server-sent events. The page is one
//! self-contained document: its script and style are inline, nothing is loaded from elsewhere.
//!
//! - `GET /` the page; `GET /events` the event stream: every step so far (a browser that
//!   connects late sees the whole capture), then each new one as it comes, one `data:` line of
//!   the replay's JSON-lines format per step, `id:` its index; an `end` event when the run is
//!   over, then the stream closes. A comment line every 15 s keeps idle connections open.
//! - Anything else is 404; a request that is not HTTP or is longer than 8 KiB is dropped.

use std::io::{self, BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

#[derive(Default)]
struct Shared {
    steps: Vec<String>,
    done: bool,
}

type State = Arc<(Mutex<Shared>, Condvar)>;

/// A running live page.
pub struct Page {
    addr: SocketAddr,
    state: State,
}

const PAGE: &str = include_str!("page.html");

impl Page {
    /// Listens on `addr` (port 0: any free one) and serves the page titled `title` on a
    /// thread of its own.
    pub fn start(addr: &str, title: &str) -> io::Result<Page> {
        let listener = TcpListener::bind(addr)?;
        let addr = listener.local_addr()?;
        let state: State = Arc::default();
        let html = PAGE.replace("{{TITLE}}", &escape(title));
        let s = state.clone();
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let s = s.clone();
                let html = html.clone();
                std::thread::spawn(move || {
                    let _ = handle(stream, &html, &s);
                });
            }
        });
        Ok(Page { addr, state })
    }

    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Pushes a step (one JSON line) to every open page.
    pub fn push(&self, json_line: String) {
        let (m, cv) = &*self.state;
        m.lock().expect("page state").steps.push(json_line);
        cv.notify_all();
    }

    /// The run is over: the event streams send `end` and close.
    pub fn finish(&self) {
        let (m, cv) = &*self.state;
        m.lock().expect("page state").done = true;
        cv.notify_all();
    }
}

/// `s` with HTML's special characters escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn handle(stream: TcpStream, html: &str, state: &State) -> io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    let mut head = 0usize;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line)? == 0 {
            return Ok(());
        }
        head += line.len();
        if head > 8192 {
            return Ok(());
        }
        if request.is_empty() {
            request = line.clone();
        }
        if line == "\r\n" || line == "\n" {
            break;
        }
    }
    let mut parts = request.split_whitespace();
    let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let mut out = stream;
    match (method, path.split('?').next().unwrap_or("")) {
        ("GET", "/") | ("GET", "/index.html") => {
            write!(
                out,
                "HTTP/1.1 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n{html}",
                html.len()
            )?;
            out.flush()
        }
        ("GET", "/events") => events(out, state),
        _ => {
            let body = "not found\n";
            write!(
                out,
                "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                body.len()
            )?;
            out.flush()
        }
    }
}

fn events(mut out: TcpStream, state: &State) -> io::Result<()> {
    out.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\n\r\nretry: 1000\n\n",
    )?;
    out.flush()?;
    let (m, cv) = &**state;
    let mut sent = 0usize;
    loop {
        let (new, done) = {
            let mut g = m.lock().expect("page state");
            if sent == g.steps.len() && !g.done {
                g = cv
                    .wait_timeout(g, Duration::from_secs(15))
                    .expect("page state")
                    .0;
            }
            (g.steps[sent..].to_vec(), g.done)
        };
        if new.is_empty() && !done {
            out.write_all(b": idle\n\n")?;
        }
        for s in new {
            write!(out, "id: {sent}\ndata: {s}\n\n")?;
            sent += 1;
        }
        if done && sent == m.lock().expect("page state").steps.len() {
            out.write_all(b"event: end\ndata: {}\n\n")?;
            out.flush()?;
            return Ok(());
        }
        out.flush()?;
    }
}

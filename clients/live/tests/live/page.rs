//! The live page in a real browser: `footstrike-live --http 127.0.0.1:0` follows our QTM
//! server playing a trial at its recorded timing; headless Chromium (Debian's package) opens
//! the page while the stream plays, and the DOM it built holds one row per touchdown, each
//! the step the replay finds, and the chart's points. The page itself loads nothing from
//! elsewhere; the HTTP side answers what it does not serve with 404. The event stream, read
//! raw: a browser that connects late gets every step so far, then the end.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::channel;
use std::time::Duration;

use footstrike_live::qtm::server::ServerOptions;
use footstrike_msgs::Foot;
use footstrike_testkit::files::scratch;

use crate::util::*;

const TRIAL: &str = "opensim-rajagopal-running/run4.toml";

/// One HTTP GET on 127.0.0.1: status line and body.
fn get(addr: &str, path: &str) -> (String, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    (
        head.lines().next().unwrap_or("").to_owned(),
        body.to_owned(),
    )
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

#[test]
fn the_live_page_shows_the_steps_in_headless_chromium() {
    let chromium = Path::new("/usr/bin/chromium");
    let (manifest, rec) = recording(TRIAL);
    let (_, reference) = reference(&manifest, &rec);
    let (_daemon, prefix) = daemon("live-page");
    let srv = server(
        &rec,
        ServerOptions {
            realtime: true,
            ..ServerOptions::default()
        },
    );
    let trial = gait(TRIAL);
    // Ends by itself 120 s after the run at the latest (--http-linger).
    let mut live = Command::new(env!("CARGO_BIN_EXE_footstrike-live"))
        .args([
            trial.to_str().unwrap(),
            "--qtm",
            &srv.addr,
            "--prefix",
            &prefix,
            "--json",
            "--http",
            "127.0.0.1:0",
            "--http-linger",
            "120",
            "--ready-timeout",
            "30",
            "--result-timeout",
            "30",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = channel();
    let stderr = live.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let url = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("the live page's address on stderr");
        if let Some(u) = line.strip_prefix("footstrike-live: live page on ") {
            break u.to_owned();
        }
    };
    let addr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    assert!(addr.starts_with("127.0.0.1:"), "{url}");

    // The page as served: self-contained.
    let (status, html) = get(&addr, "/");
    assert!(status.contains("200"), "{status}");
    for bad in ["src=", "<link", "@import", "http://", "https://", "url("] {
        assert!(!html.contains(bad), "the page has {bad:?}");
    }
    assert!(html.contains("new EventSource(\"/events\")"));
    assert!(get(&addr, "/nothing").0.contains("404"));

    if !chromium.exists() {
        let _ = live.kill();
        let _ = live.wait();
        eprintln!(
            "skipping the browser check: /usr/bin/chromium is not installed \
             (apt-get install -y chromium; .ci/run installs it)"
        );
        return;
    }
    // While the stream plays (5.1 s at the recorded timing). The event stream is a fetch
    // that stays pending until the run is over, so the virtual-time budget runs out only
    // after the `end` event closed it: the DOM is dumped with every step in.
    let profile = scratch("live-page-chromium");
    let out = Command::new("timeout")
        .arg("180")
        .arg(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--disable-quic",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--virtual-time-budget=60000", "--dump-dom"])
        .arg(&url)
        .output()
        .expect("chromium runs");
    let _ = live.kill();
    let _ = live.wait();
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = dom
        .split("<tr ")
        .skip(1)
        .filter(|t| t.contains("data-id=\""))
        .map(|t| &t[..t.find('>').unwrap()])
        .collect();
    assert_eq!(rows.len(), reference.len(), "one row per touchdown: {dom}");
    for (tag, r) in rows.iter().zip(&reference) {
        assert_eq!(attr(tag, "data-id"), Some(r.id.to_string().as_str()));
        let t: f64 = attr(tag, "data-time").unwrap().parse().unwrap();
        assert_eq!(Some(t), r.time_s);
        let foot = match r.foot {
            Foot::Left => "left",
            Foot::Right => "right",
            _ => "unknown",
        };
        assert_eq!(attr(tag, "data-foot"), Some(foot));
        assert_eq!(attr(tag, "data-status"), Some("ok"), "{tag}");
    }
    assert!(dom.contains("data-state=\"ended\""), "{dom}");
    let svg = &dom[dom.find("<svg id=\"chart\"").expect("the chart")..];
    let svg = &svg[..svg.find("</svg>").expect("the chart's end")];
    assert_eq!(
        svg.matches("<circle").count(),
        reference.len(),
        "one chart point per step"
    );
}

#[test]
fn the_event_stream_replays_the_steps_to_a_late_browser_and_ends() {
    use footstrike_live::page::Page;
    let page = Page::start("127.0.0.1:0", "a <trial> & more").unwrap();
    let addr = page.addr().to_string();
    let (status, html) = get(&addr, "/");
    assert!(status.contains("200"), "{status}");
    assert!(html.contains("<title>a &lt;trial&gt; &amp; more: footstrike live</title>"));
    for k in 0..3 {
        page.push(format!("{{\"id\":{k}}}"));
    }
    page.finish();
    let (status, body) = get(&addr, "/events");
    assert!(status.contains("200"), "{status}");
    let data: Vec<&str> = body
        .lines()
        .filter(|l| l.starts_with("data: {\"id\""))
        .collect();
    assert_eq!(
        data,
        ["data: {\"id\":0}", "data: {\"id\":1}", "data: {\"id\":2}"]
    );
    assert!(
        body.contains("id: 2\n") && body.ends_with("event: end\ndata: {}\n\n"),
        "{body:?}"
    );
    assert!(get(&addr, "/events/x").0.contains("404"));
    // A request head over 8 KiB is dropped, and the page is still served after it.
    let mut s = TcpStream::connect(&addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let _ = write!(s, "GET / HTTP/1.1\r\nX: {}\r\n\r\n", "a".repeat(9000));
    let mut rest = String::new();
    let _ = s.read_to_string(&mut rest);
    assert!(rest.is_empty(), "{rest}");
    assert!(get(&addr, "/").0.contains("200"));
}

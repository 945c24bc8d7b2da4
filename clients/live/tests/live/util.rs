//! What the live tests share: trials under `data/gait`, the daemon as a child process, our
//! QTM server on a thread (127.0.0.1, an ephemeral port), a live run under a watchdog, and
//! the reference: the replay of the very stream the server sends.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::mpsc::channel;
use std::time::Duration;

use footstrike_live::capture::Capture;
use footstrike_live::qtm::server::{Faults, Recording, ServerOptions, serve};
use footstrike_live::session::{LiveError, LiveOptions, LiveRun, run};
use footstrike_msgs::ModelOptions;
use footstrike_replay::manifest::LoadedManifest;
use footstrike_replay::plan::{Item, from_trial};
use footstrike_replay::replay::Options;
use footstrike_replay::trial::{Calibration, Trial};
use footstrike_testkit::daemon::ChildDaemon;
use footstrike_testkit::unique_prefix;

/// A file under `data/gait`.
pub fn gait(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/gait")
        .join(rel)
}

/// The `footstrike` binary of this build profile, built once per test binary (`cargo build`
/// is a no-op when it is up to date).
pub fn footstrike_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("the test binary's path");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>");
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut cmd = std::process::Command::new(std::env::var("CARGO").unwrap_or("cargo".into()));
        cmd.current_dir(&root)
            .args(["build", "-p", "footstrike", "--bin", "footstrike"]);
        if release {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("cargo runs");
        assert!(status.success(), "cargo build -p footstrike failed");
        let bin = profile_dir.join("footstrike");
        assert!(bin.exists(), "{} after cargo build", bin.display());
        bin
    })
}

/// `footstrike serve --prefix <unique>` as a child, ready.
pub fn daemon(test: &str) -> (ChildDaemon, String) {
    let prefix = unique_prefix(test);
    let d = ChildDaemon::ready(footstrike_bin(), &["--prefix", &prefix]);
    (d, prefix)
}

/// A trial's manifest and its recording as QTM frames.
pub fn recording(rel: &str) -> (LoadedManifest, Recording) {
    let manifest = LoadedManifest::load(&gait(rel)).unwrap();
    let rec = Recording::of_trial(&manifest).unwrap();
    (manifest, rec)
}

/// The replay of the whole stream: every frame of `rec` decoded as the live client decodes
/// it ([`Capture`]), the trial made of them, its touchdowns and states by the replay.
pub fn reference(manifest: &LoadedManifest, rec: &Recording) -> (Trial, Vec<Item>) {
    let mut c = Capture::new(&rec.params, &manifest.manifest).unwrap();
    for f in &rec.frames {
        c.push(f).unwrap();
    }
    let cal = Calibration::load(manifest);
    let t = Trial::from_parts(manifest.clone(), c.markers, c.plates, &cal).unwrap();
    let items = from_trial(&t);
    (t, items)
}

/// Our QTM server on a thread, listening on 127.0.0.1 with an ephemeral port.
pub struct Server {
    /// `127.0.0.1:<port>`.
    pub addr: String,
}

/// Starts a server for `rec`; it ends when the trial has been played and its client has gone.
pub fn server(rec: &Recording, opts: ServerOptions) -> Server {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let rec = rec.clone();
    std::thread::spawn(move || {
        let _ = serve(&listener, &rec, &opts);
    });
    Server { addr }
}

/// Live options against `addr` and the daemon at `prefix`: generous timeouts (watchdogs).
pub fn options(addr: &str, prefix: &str) -> LiveOptions {
    LiveOptions {
        qtm: addr.to_owned(),
        version: footstrike_live::qtm::command::Version::DEFAULT,
        connect_timeout: Duration::from_secs(30),
        reconnect: Duration::from_secs(30),
        stall: Some(Duration::from_secs(60)),
        history_s: 10.0,
        json: false,
        kinematic: false,
        daemon: Options {
            prefix: prefix.to_owned(),
            speed: 0.0,
            ready_timeout: Duration::from_secs(30),
            result_timeout: Duration::from_secs(30),
            progress: false,
            model: ModelOptions::PAPER,
            body: None,
            remote: false,
        },
        daemon_body: false,
    }
}

/// A live run of `rel`'s manifest, failing the test after 300 s; the table it printed.
pub fn live(rel: &str, opts: &LiveOptions) -> (Result<LiveRun, LiveError>, String) {
    let path = gait(rel);
    let opts = opts.clone();
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut out = Vec::new();
        let r = run(&path, &opts, &mut out);
        let _ = tx.send((r, String::from_utf8_lossy(&out).into_owned()));
    });
    rx.recv_timeout(Duration::from_secs(300))
        .expect("the live run ends within 300 s")
}

/// `rec` as a live client sees it when the server drops frames and hides markers: the
/// markers of each dropped frame missing, and each vanished label missing over its frames.
pub fn as_seen(rec: &Recording, faults: &Faults) -> Recording {
    let mut seen = rec.clone();
    let mut blank = |f: usize, label: Option<usize>| {
        if let Some(m) = seen.frames.get_mut(f).and_then(|x| x.markers.as_mut()) {
            for (i, p) in m.iter_mut().enumerate() {
                if label.is_none_or(|l| l == i) {
                    *p = [f32::NAN; 3];
                }
            }
        }
    };
    for &(first, n) in &faults.drop {
        (first..first + n).for_each(|f| blank(f, None));
    }
    for (name, first, n) in &faults.vanish {
        let l = rec.params.labels.iter().position(|x| x == name);
        (*first..first + n).for_each(|f| blank(f, l));
    }
    seen
}

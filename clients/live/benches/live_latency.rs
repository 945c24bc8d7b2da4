//! Latency of the live client: from the arrival of the frame that confirms a touchdown to its
//! result from the daemon, beside a bare iceoryx2 echo and the daemon's own round trip,
//! measured in the same run.
//!
//! ```text
//! cargo bench -p footstrike-live --bench live_latency              # full run, about a minute
//! cargo bench -p footstrike-live --bench live_latency -- --quick   # a few seconds
//! ```
//!
//! Rows (each: p50, p99, max over the samples):
//!
//! - **echo round trip**: the live client's publisher (the replay's `Publisher`, the client
//!   library) sends a touchdown state and busy-polls for the answer of a bare echo: a thread
//!   of this process with its own iceoryx2 node on the daemon's version-2 services and QoS,
//!   woken by the touchdown event, which copies source and sequence into a result (a
//!   notification after every sample).
//! - **daemon round trip**: the same, answered by `footstrike serve` (a child process).
//! - **live: frame -> state**: a committed trial's frames, each encoded as QTM's data packet,
//!   decoded and pushed into the online touchdown finder one by one as fast as possible; the
//!   time from taking the packet of the frame that completes a touchdown to its state built.
//! - **live: frame -> result**: the same, then published to the daemon and its result received
//!   (busy-polling), per touchdown.
//!
//! Trials: Rajagopal RUN4 (100 Hz, two 1 kHz plates, 14 touchdowns) and Fukuchi RBDS001 T25
//! (150 Hz, one 300 Hz plate under both feet, 78 touchdowns), each played repeatedly. The
//! state of a touchdown is built over the last `history` seconds of the capture (10 s, the
//! client's default, and 2 s).

use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use footstrike_live::online::Online;
use footstrike_live::qtm::data::DataFrame;
use footstrike_live::qtm::server::Recording;
use footstrike_msgs::service::{
    ServiceLimits, open_event, open_existing_event, open_existing_publish_subscribe,
    open_publish_subscribe, probe,
};
use footstrike_msgs::{
    Foot, ImpactResultV2, ModelOptions, ServiceNames, TouchdownState, TouchdownStateV2,
};
use footstrike_replay::manifest::LoadedManifest;
use footstrike_replay::replay::{Options, Outcome, Publisher};
use footstrike_replay::trial::{Calibration, Trial};
use footstrike_testkit::ports::answer_to_v2;
use footstrike_testkit::{ChildDaemon, unique_prefix};
use iceoryx2::prelude::*;

type BenchResult<T> = Result<T, Box<dyn Error>>;

const TRIALS: [&str; 2] = [
    "opensim-rajagopal-running/run4.toml",
    "fukuchi2017-running/RBDS001runT25.toml",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `footstrike` binary of this profile (built when missing).
fn footstrike_bin() -> BenchResult<PathBuf> {
    let exe = std::env::current_exe()?;
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .ok_or("target/<profile>")?
        .to_path_buf();
    let bin = profile_dir.join("footstrike");
    if !bin.exists() {
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let mut cmd = std::process::Command::new(std::env::var("CARGO").unwrap_or("cargo".into()));
        cmd.current_dir(root())
            .args(["build", "-p", "footstrike", "--bin", "footstrike"]);
        if release {
            cmd.arg("--release");
        }
        if !cmd.status()?.success() {
            return Err("cargo build -p footstrike failed".into());
        }
    }
    Ok(bin)
}

struct Played {
    name: String,
    manifest: LoadedManifest,
    calibration: Calibration,
    rec: Recording,
    /// Each frame as the payload of QTM's data packet.
    packets: Vec<Vec<u8>>,
}

fn load(rel: &str) -> BenchResult<Played> {
    let manifest = LoadedManifest::load(&root().join("data/gait").join(rel))?;
    let rec = Recording::of_trial(&manifest)?;
    let packets = rec.frames.iter().map(DataFrame::encode).collect();
    Ok(Played {
        name: rel.split('/').next().unwrap_or(rel).to_owned(),
        calibration: Calibration::load(&manifest),
        manifest,
        rec,
        packets,
    })
}

// ---------------------------------------------------------------------------------------------
// The bare echo

/// A thread with its own node answering version-2 touchdowns (probes with a pong, the rest
/// with source and sequence copied), sleeping on a WaitSet attached to the touchdown listener
/// between them (as the daemon waits; on two cores a second spinner would compete with the
/// client's).
struct Echo {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<u64, String>>>,
}

impl Echo {
    fn start(prefix: &str) -> BenchResult<Echo> {
        let names = ServiceNames::new(prefix);
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let (tx, rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let thread = std::thread::spawn(move || {
            let run = || -> BenchResult<u64> {
                let node = NodeBuilder::new()
                    .signal_handling_mode(SignalHandlingMode::Disabled)
                    .create::<ipc::Service>()?;
                let td = open_publish_subscribe::<TouchdownStateV2>(
                    &node,
                    &names.touchdown_v2,
                    ServiceLimits::TOUCHDOWN,
                )?;
                let td_event = open_event(&node, &names.touchdown_v2, ServiceLimits::TOUCHDOWN)?;
                let subscriber = td.subscriber_builder().create()?;
                let listener = td_event.listener_builder().create()?;
                // Each version-2 client reads its results on a service of its own, which it
                // created before its readiness probe (as the daemon does, the echo opens it on
                // the client's first message).
                let mut clients = std::collections::HashMap::new();
                let _ = tx.send(Ok(()));
                let waitset = WaitSetBuilder::new()
                    .signal_handling_mode(SignalHandlingMode::Disabled)
                    .create::<ipc::Service>()?;
                let _guard = waitset.attach_notification(&listener)?;
                let _tick = waitset.attach_interval(Duration::from_millis(50))?;
                let mut answered = 0u64;
                while !flag.load(Ordering::Relaxed) {
                    waitset.wait_and_process_once(|_| CallbackProgression::Continue)?;
                    listener.try_wait(|_| {})?;
                    while let Some(s) = subscriber.receive()? {
                        let r = if probe::is_probe_v2(&s) {
                            probe::pong_v2(&s, 0)
                        } else {
                            answer_to_v2(&s)
                        };
                        let client = s.client();
                        drop(s);
                        if let std::collections::hash_map::Entry::Vacant(e) = clients.entry(client)
                        {
                            let name = names.client_impact(client);
                            let limits = ServiceLimits::CLIENT_IMPACT;
                            let im = open_existing_publish_subscribe::<ImpactResultV2>(
                                &node, &name, limits,
                            )?;
                            let im_event = open_existing_event(&node, &name, limits)?;
                            let publisher = im.publisher_builder().create()?;
                            let notifier = im_event.notifier_builder().create()?;
                            e.insert((publisher, notifier, im, im_event));
                        }
                        let (publisher, notifier, _, _) = &clients[&client];
                        publisher.loan_uninit()?.write_payload(r).send()?;
                        notifier.notify()?;
                        answered += 1;
                    }
                }
                Ok(answered)
            };
            run().map_err(|e| {
                let m = e.to_string();
                let _ = tx.send(Err(m.clone()));
                m
            })
        });
        match rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Ok(())) => Ok(Echo {
                stop,
                thread: Some(thread),
            }),
            Ok(Err(e)) => Err(format!("echo: {e}").into()),
            Err(_) => Err("echo did not start".into()),
        }
    }
}

impl Drop for Echo {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Measurements

fn options(prefix: &str) -> Options {
    Options {
        prefix: prefix.to_owned(),
        speed: 0.0,
        ready_timeout: Duration::from_secs(30),
        result_timeout: Duration::from_secs(5),
        progress: false,
        model: ModelOptions::PAPER,
        body: None,
        remote: false,
    }
}

/// Waits (busy-polling) for the outcome of `key`.
fn wait_for(p: &mut Publisher, key: usize) -> BenchResult<Outcome> {
    let due = Instant::now() + Duration::from_secs(5);
    loop {
        for (k, o) in p.poll()? {
            if k == key {
                return Ok(o);
            }
        }
        if Instant::now() > due {
            return Err(format!("no answer for touchdown {key} within 5 s").into());
        }
        std::hint::spin_loop();
    }
}

/// Round trips of one fixed state through `p`.
fn round_trips(p: &mut Publisher, state: &TouchdownState, n: usize) -> BenchResult<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for key in 0..n {
        let t0 = Instant::now();
        let early = p.send(key, *state, Foot::Left)?;
        let o = if let Some((_, o)) = early.into_iter().find(|(k, _)| *k == key) {
            o
        } else {
            wait_for(p, key)?
        };
        out.push(t0.elapsed().as_secs_f64() * 1e6);
        if let Outcome::Error(e) = o {
            return Err(e.into());
        }
    }
    Ok(out)
}

/// Plays `t`'s packets `passes` times; per touchdown, the time from taking the packet of the
/// frame that completed it to its state built (`to_state`) and, with a publisher, to its
/// result received (`to_result`).
fn live(
    t: &Played,
    history_s: f64,
    passes: usize,
    mut publisher: Option<&mut Publisher>,
) -> BenchResult<(Vec<f64>, Vec<f64>, usize)> {
    let (mut to_state, mut to_result) = (Vec::new(), Vec::new());
    let mut touchdowns = 0;
    let mut key = 0usize;
    for _ in 0..passes {
        let mut on = Online::new(
            t.manifest.clone(),
            t.calibration.clone(),
            t.rec.params.clone(),
            history_s,
        )?;
        for packet in &t.packets {
            let t0 = Instant::now();
            let frame = DataFrame::decode(packet)?;
            let items = on.push(&frame)?;
            if items.is_empty() {
                continue;
            }
            let built = t0.elapsed().as_secs_f64() * 1e6;
            for it in items {
                touchdowns += 1;
                to_state.push(built);
                let (Some(p), Ok(s)) = (publisher.as_deref_mut(), it.state) else {
                    continue;
                };
                let early = p.send(key, s, it.foot)?;
                let o = match early.into_iter().find(|(k, _)| *k == key) {
                    Some((_, o)) => o,
                    None => wait_for(p, key)?,
                };
                to_result.push(t0.elapsed().as_secs_f64() * 1e6);
                if let Outcome::Error(e) = o {
                    return Err(e.into());
                }
                key += 1;
            }
        }
    }
    Ok((to_state, to_result, touchdowns))
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn row(name: &str, v: &mut [f64]) {
    if v.is_empty() {
        println!("| {name} | - | - | - | 0 |");
        return;
    }
    let (p50, p99) = (quantile(v, 0.5), quantile(v, 0.99));
    let max = v.iter().copied().fold(0.0, f64::max);
    println!("| {name} | {p50:.1} | {p99:.1} | {max:.1} | {} |", v.len());
}

fn main() -> BenchResult<()> {
    let quick = std::env::args().any(|a| a == "--quick")
        || std::env::var("FOOTSTRIKE_BENCH_QUICK").is_ok_and(|v| !v.is_empty() && v != "0");
    // `cargo bench` passes --bench; `cargo test --benches` runs it once, quickly.
    let as_test = !std::env::args().any(|a| a == "--bench");
    let (n_rt, passes) = if as_test {
        (50, 1)
    } else if quick {
        (2_000, 3)
    } else {
        (20_000, 20)
    };
    let trials: Vec<Played> = TRIALS.iter().map(|r| load(r)).collect::<BenchResult<_>>()?;
    let state = {
        let it = footstrike_replay::plan::from_trial(&Trial::load(
            &root().join("data/gait").join(TRIALS[0]),
        )?);
        it.into_iter()
            .find_map(|i| i.state.ok())
            .ok_or("a touchdown state")?
    };

    let echo_prefix = unique_prefix("bench-live-echo");
    let _echo = Echo::start(&echo_prefix)?;
    let mut to_echo = Publisher::connect(1, 1, &options(&echo_prefix))?;
    let daemon_prefix = unique_prefix("bench-live-daemon");
    let daemon = ChildDaemon::ready(footstrike_bin()?, &["--prefix", &daemon_prefix]);
    let mut to_daemon = Publisher::connect(1, 1, &options(&daemon_prefix))?;

    // Warm up both paths.
    round_trips(&mut to_echo, &state, n_rt / 10 + 1)?;
    round_trips(&mut to_daemon, &state, n_rt / 10 + 1)?;

    println!(
        "live_latency: {} round trips per server, {passes} passes per trial; microseconds",
        n_rt
    );
    println!();
    println!("| path | p50 | p99 | max | samples |");
    println!("|---|---:|---:|---:|---:|");
    // Interleaved in blocks, so that both servers see the same load.
    let blocks = 10;
    let (mut echo, mut serve) = (Vec::new(), Vec::new());
    for _ in 0..blocks {
        echo.extend(round_trips(&mut to_echo, &state, n_rt / blocks)?);
        serve.extend(round_trips(&mut to_daemon, &state, n_rt / blocks)?);
    }
    row("bare iceoryx2 echo, round trip", &mut echo);
    row("daemon, round trip", &mut serve);
    for t in &trials {
        for history in [10.0, 2.0] {
            let (mut st, _, n) = live(t, history, passes, None)?;
            let (_, mut res, m) = live(t, history, passes, Some(&mut to_daemon))?;
            assert_eq!(n, m);
            row(
                &format!("{}, history {history} s: frame -> state", t.name),
                &mut st,
            );
            row(
                &format!("{}, history {history} s: frame -> daemon's result", t.name),
                &mut res,
            );
        }
    }
    drop(to_daemon);
    daemon.stop()?;
    Ok(())
}

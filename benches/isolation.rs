//! Isolation of a paced pipeline from a flooder: the paced pipeline's round-trip latency
//! (p50, p99, p99.9, max) without and with a flooder beside it, against the same daemon in
//! the same run, and what each received.
//!
//! ```text
//! cargo bench --bench isolation              # 3000 paced touchdowns per phase, about 15 s
//! cargo bench --bench isolation -- --quick   # 500 per phase (or FOOTSTRIKE_BENCH_QUICK=1)
//! ```
//!
//! The daemon is the built `footstrike serve --prefix <unique>` as a child process. Both
//! clients are `footstrike_client::Client`s (wire version 2, each with its own result
//! service), on threads of this process:
//!
//! - **paced**: one touchdown every 2 ms (a 500 Hz capture pipeline), `evaluate` (submit,
//!   wait for its result, woken by the result event); latency from submit to result.
//! - **flooder**: submits as fast as the daemon takes them, up to the client's in-flight
//!   limit (512); at the limit it waits for a result, else it reads them without waiting.
//!
//! Phases: paced alone, then paced beside the flooder, then eight paced pipelines at once
//! (each its own client and thread, no flooder). Printed: the latency quantiles of
//! each phase, their ratio, the flooder's rate, and whether the paced pipeline got every one
//! of its results and none of the flooder's. On the 2-core VM the three processes' threads
//! share two cores: the ratio, not the absolute figures, is the result.

use std::error::Error;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use footstrike_client::{Client, ClientError, ClientStats, Reply};
use footstrike_testkit::ports::{source, touchdown};
use footstrike_testkit::{ServeCommand, unique_prefix};

type BenchResult<T> = Result<T, Box<dyn Error>>;

const PACE: Duration = Duration::from_millis(2);
const TIMEOUT: Duration = Duration::from_secs(10);

fn quick() -> bool {
    std::env::args().any(|a| a == "--quick")
        || std::env::var("FOOTSTRIKE_BENCH_QUICK").is_ok_and(|v| v == "1")
}

/// Latencies of one paced phase, and what the paced client counted.
struct Phase {
    latencies: Vec<Duration>,
    /// From submit to the daemon's evaluation (its `compute_time_ns` minus the touchdown's
    /// `capture_time_ns`, both Unix time on this host).
    to_daemon: Vec<Duration>,
    stats: ClientStats,
    /// Replies that were not the paced pipeline's own result for its touchdown.
    others: u64,
}

fn paced(client: &mut Client, first: u64, n: u64) -> BenchResult<Phase> {
    let src = client.source();
    let mut latencies = Vec::with_capacity(n as usize);
    let mut to_daemon = Vec::with_capacity(n as usize);
    let mut others = 0;
    let mut next = Instant::now();
    for seq in first..first + n {
        next += PACE;
        let mut state = touchdown(src, seq);
        let start = Instant::now();
        state.capture_time_ns = unix_ns();
        let ticket = client.submit(state)?;
        loop {
            match client.recv_timeout(TIMEOUT)? {
                Reply::Result(r) if r.sequence == ticket.sequence && r.source == src => {
                    to_daemon.push(Duration::from_nanos(
                        r.compute_time_ns.saturating_sub(r.capture_time_ns),
                    ));
                    break;
                }
                _ => others += 1,
            }
        }
        latencies.push(start.elapsed());
        let now = Instant::now();
        if next > now {
            thread::sleep(next - now);
        } else {
            next = now;
        }
    }
    Ok(Phase {
        latencies,
        to_daemon,
        stats: client.stats(),
        others,
    })
}

fn quantile(sorted: &[Duration], q: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// p50, p99, p99.9 and max in microseconds.
fn summary(latencies: &[Duration]) -> [f64; 4] {
    let mut l = latencies.to_vec();
    l.sort();
    [
        us(quantile(&l, 0.5)),
        us(quantile(&l, 0.99)),
        us(quantile(&l, 0.999)),
        us(*l.last().unwrap()),
    ]
}

fn main() -> BenchResult<()> {
    // `cargo bench` passes `--bench`; a `cargo test --benches` run passes nothing to do.
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return Ok(());
    }
    let n: u64 = if quick() { 500 } else { 3000 };
    let prefix = unique_prefix("bench-isolation");
    // FOOTSTRIKE_BENCH_PIN=split: the daemon on CPU 1 (run the bench itself under
    // `taskset -c 0` to keep both clients on CPU 0).
    let split = std::env::var("FOOTSTRIKE_BENCH_PIN").is_ok_and(|v| v == "split");
    let mut daemon = ServeCommand::new(env!("CARGO_BIN_EXE_footstrike"))
        .args(["--prefix", &prefix, "--stats-interval", "3600"])
        .pin_to_cpu(split.then_some(1))
        .spawn()?;
    daemon.wait_ready(Duration::from_secs(30))?;

    let mut client = Client::builder(&prefix)
        .source(source(1))
        .ready_timeout(TIMEOUT)
        .connect()?;
    // Warm-up, not recorded.
    paced(&mut client, 0, 100)?;
    let alone = paced(&mut client, 100, n)?;

    let stop = Arc::new(AtomicBool::new(false));
    let flooded = Arc::new(AtomicU64::new(0));
    let flooder = {
        let (prefix, stop, flooded) = (prefix.clone(), stop.clone(), flooded.clone());
        thread::spawn(move || -> Result<(u64, ClientStats), ClientError> {
            let src = source(900);
            let mut f = Client::builder(&prefix)
                .source(src)
                .ready_timeout(TIMEOUT)
                .max_in_flight(512)
                .connect()?;
            let mut foreign = 0;
            while !stop.load(Ordering::Relaxed) {
                match f.submit(touchdown(src, f.next_sequence())) {
                    Ok(_) => {
                        flooded.fetch_add(1, Ordering::Relaxed);
                    }
                    // At the limit: wait for a result (as a pipeline does), not spin.
                    Err(ClientError::InFlightLimit { .. }) => {
                        if let Reply::Result(r) | Reply::Unknown(r) = f.recv_timeout(TIMEOUT)?
                            && r.source != src
                        {
                            foreign += 1;
                        }
                    }
                    Err(e) => return Err(e),
                }
                while let Some(reply) = f.try_recv()? {
                    if let Reply::Result(r) | Reply::Unknown(r) = reply
                        && r.source != src
                    {
                        foreign += 1;
                    }
                }
            }
            Ok((foreign, f.stats()))
        })
    };
    while flooded.load(Ordering::Relaxed) < 1000 {
        thread::sleep(Duration::from_millis(1));
    }
    let (flood_start, t0) = (flooded.load(Ordering::Relaxed), Instant::now());
    let beside = paced(&mut client, 100 + n, n)?;
    let flood_rate =
        (flooded.load(Ordering::Relaxed) - flood_start) as f64 / t0.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let (flooder_foreign, flooder_stats) = flooder.join().expect("the flooder ran")?;
    drop(client);

    // Eight paced pipelines at once, no flooder: each on its own thread and client.
    let eight: Vec<_> = (0..8u32)
        .map(|i| {
            let prefix = prefix.clone();
            thread::spawn(move || -> Result<Phase, String> {
                let mut c = Client::builder(&prefix)
                    .source(source(10 + i))
                    .ready_timeout(TIMEOUT)
                    .connect()
                    .map_err(|e| e.to_string())?;
                paced(&mut c, 0, 100).map_err(|e| e.to_string())?;
                paced(&mut c, 100, n).map_err(|e| e.to_string())
            })
        })
        .collect();
    let mut eight_latencies = Vec::new();
    let (mut eight_results, mut eight_others) = (0, 0);
    for t in eight {
        let p = t
            .join()
            .expect("a paced client ran")
            .map_err(|e| e.to_string())?;
        eight_latencies.extend(p.latencies);
        eight_results += p.stats.results - 100;
        eight_others += p.others + p.stats.foreign;
    }
    daemon.stop()?;

    let a = summary(&alone.latencies);
    let b = summary(&beside.latencies);
    let (da, db) = (summary(&alone.to_daemon), summary(&beside.to_daemon));
    let e = summary(&eight_latencies);
    println!("isolation: {n} paced touchdowns per phase, one every {PACE:?}");
    println!(
        "{:<24} {:>9} {:>9} {:>9} {:>9}",
        "paced pipeline", "p50 us", "p99 us", "p99.9 us", "max us"
    );
    for (name, s) in [
        ("alone", a),
        ("beside the flooder", b),
        ("  to the daemon, alone", da),
        ("  to the daemon, beside", db),
        ("8 paced at once", e),
    ] {
        println!(
            "{name:<24} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            s[0], s[1], s[2], s[3]
        );
    }
    println!(
        "{:<24} {:>9.2} {:>9.2} {:>9.2} {:>9.2}",
        "ratio",
        b[0] / a[0],
        b[1] / a[1],
        b[2] / a[2],
        b[3] / a[3]
    );
    println!(
        "flooder: {:.0} touchdowns/s while paced, {} results in all, {} of another source",
        flood_rate, flooder_stats.results, flooder_foreign
    );
    println!(
        "8 paced at once: {eight_results} of {} results, {eight_others} other replies",
        8 * n
    );
    let got = beside.stats.results - alone.stats.results;
    println!(
        "paced beside the flooder: {got} of {n} results, {} other replies, foreign {}, lost {}",
        beside.others, beside.stats.foreign, beside.stats.lost
    );
    Ok(())
}

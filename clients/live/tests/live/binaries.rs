//! The two binaries together: `footstrike-qtm-server` plays a trial on an ephemeral port of
//! 127.0.0.1 and `footstrike-live --json` follows it through a `footstrike serve` child; and
//! the live binary's error when QTM is not there.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use footstrike_testkit::run_binary;
use serde_json::Value;

use crate::util::*;

const TRIAL: &str = "opensim-rajagopal-running/run4.toml";

#[test]
fn the_server_binary_plays_and_the_live_binary_follows() {
    let (manifest, rec) = recording(TRIAL);
    let (_, reference) = reference(&manifest, &rec);
    let (_daemon, prefix) = daemon("live-binaries");
    let trial = gait(TRIAL);
    let mut server = Command::new(env!("CARGO_BIN_EXE_footstrike-qtm-server"))
        .args([
            trial.to_str().unwrap(),
            "--listen",
            "127.0.0.1:0",
            "--as-fast-as-possible",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut addr = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut addr)
        .unwrap();
    let addr = addr.trim().to_string();
    assert!(addr.starts_with("127.0.0.1:"), "{addr:?}");
    let out = run_binary(
        env!("CARGO_BIN_EXE_footstrike-live"),
        None,
        &[
            trial.to_str().unwrap(),
            "--qtm",
            &addr,
            "--prefix",
            &prefix,
            "--json",
            "--ready-timeout",
            "30",
            "--result-timeout",
            "30",
        ],
        b"",
    );
    let _ = server.kill();
    let _ = server.wait();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), reference.len(), "{stderr}");
    // Printed as the results came; each is one of the reference's touchdowns.
    let mut ids: Vec<u64> = lines.iter().map(|v| v["id"].as_u64().unwrap()).collect();
    ids.sort();
    assert_eq!(ids, (0..reference.len() as u64).collect::<Vec<_>>());
    for v in &lines {
        let r = &reference[v["id"].as_u64().unwrap() as usize];
        assert_eq!(v["status"], "ok", "{v}");
        assert_eq!(v["time"].as_f64(), r.time_s);
        assert!(v["cmske_ratio"].as_f64().unwrap() > 0.0);
        assert_eq!(
            v["state"]["q"][3].as_f64(),
            Some(r.state.as_ref().unwrap().q[3])
        );
    }
    assert!(stderr.contains("14 touchdowns"), "{stderr}");
}

#[test]
fn the_live_binary_says_when_qtm_is_not_there() {
    let (_daemon, prefix) = daemon("live-binaries-noqtm");
    let nobody = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().to_string()
    };
    let out = run_binary(
        env!("CARGO_BIN_EXE_footstrike-live"),
        None,
        &[
            gait(TRIAL).to_str().unwrap(),
            "--qtm",
            &nobody,
            "--prefix",
            &prefix,
            "--reconnect",
            "1",
            "--ready-timeout",
            "30",
        ],
        b"",
    );
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("QTM at {nobody} did not come back within 1 s"))
            && stderr.contains("cannot connect"),
        "{stderr}"
    );
}

#[test]
fn lsl_output_without_liblsl_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_footstrike-live"))
        .args([
            gait(TRIAL).to_str().unwrap(),
            "--qtm",
            "127.0.0.1:9",
            "--lsl-out",
            "footstrike-test",
        ])
        .env("FOOTSTRIKE_LIBLSL", "/nonexistent/liblsl.so")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("cannot load liblsl (/nonexistent/liblsl.so)")
            && stderr.contains("FOOTSTRIKE_LIBLSL"),
        "{stderr}"
    );
}

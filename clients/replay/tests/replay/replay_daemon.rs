//! Replays through a real daemon (`footstrike::service::Daemon` on a thread of the test
//! process, real iceoryx2 services on a unique prefix per test): the library path and the
//! `footstrike-replay` binary, trials and recordings.

use std::process::Command;
use std::time::{Duration, Instant};

use footstrike::evaluation::impact_result;
use footstrike::model::Body;
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon};
use footstrike_msgs::Foot;
use footstrike_replay::plan::{from_recording, from_trial, to_recording};
use footstrike_replay::recording::{decode_binary, encode_binary};
use footstrike_replay::replay::{Options, Outcome, replay};
use footstrike_replay::scaling::{body_table, scaled_body};
use footstrike_replay::trial::Trial;
use footstrike_testkit::unique_prefix;
use serde_json::Value;

use crate::util::*;

fn spawn(config: DaemonConfig) -> RunningDaemon {
    Daemon::spawn(config).expect("daemon starts")
}

fn options(prefix: &str) -> Options {
    Options {
        prefix: prefix.into(),
        speed: 0.0,
        ready_timeout: Duration::from_secs(20),
        result_timeout: Duration::from_secs(20),
        progress: false,
        model: footstrike_msgs::ModelOptions::PAPER,
        body: None,
        remote: false,
    }
}

#[test]
fn every_touchdown_of_a_trial_gets_the_models_result() {
    let prefix = unique_prefix("lib");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let trial = Trial::load(&gait("opensim-rajagopal-running/run4.toml")).unwrap();
    let items = from_trial(&trial);
    assert_eq!(items.len(), 14);
    let outcomes = replay(&items, trial.manifest.manifest.ids, &options(&prefix)).unwrap();
    assert_eq!(outcomes.len(), 14);
    let body = Body::table_1();
    for (it, o) in items.iter().zip(&outcomes) {
        let Outcome::Result(r) = o else {
            panic!("{o:?}")
        };
        assert!(r.is_ok(), "{r:?}");
        // The daemon's answer is the shared evaluation path applied to the state we sent.
        let local = impact_result(it.state.as_ref().unwrap(), Some(&body), 0);
        assert_eq!(r.cmske_ratio, local.cmske_ratio);
        assert_eq!(r.effective_mass, local.effective_mass);
        assert_eq!(r.critical_friction, local.critical_friction);
        assert_eq!(r.source.foot(), it.foot);
        assert_eq!(r.source.pipeline, 2, "the manifest's pipeline id");
        assert!(r.cmske_ratio > 0.0 && r.cmske_ratio < 1.0);
    }
    daemon.stop().unwrap();
}

/// With a model variant (here the locked ankle and a slippery floor), every touchdown goes to
/// the daemon asking for it and comes back as the model's variant computes it locally, bit for
/// bit; the manifest's `[model]` section parses into the same options.
#[test]
fn a_replay_with_a_model_variant_gets_the_variants_results() {
    let prefix = unique_prefix("variant");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let trial = Trial::load(&gait("opensim-rajagopal-running/run4.toml")).unwrap();
    let items = from_trial(&trial);
    let model = footstrike_msgs::ModelOptions {
        ankle: footstrike_msgs::JointSetting::Locked,
        friction: Some(0.3),
        ..footstrike_msgs::ModelOptions::PAPER
    };
    let outcomes = replay(
        &items,
        trial.manifest.manifest.ids,
        &Options {
            model,
            ..options(&prefix)
        },
    )
    .unwrap();
    let local = footstrike_replay::local::evaluate_items_with(&Body::table_1(), &items, &model);
    let mut locked = 0;
    for ((it, o), l) in items.iter().zip(&outcomes).zip(&local) {
        let (Outcome::Result(r), Outcome::Result(l)) = (o, l) else {
            panic!("{o:?} / {l:?}")
        };
        assert!(r.is_ok(), "{r:?}");
        assert_eq!(r.options, footstrike_msgs::WireOptions::from(model));
        for (got, want) in [
            (r.cmske_ratio, l.cmske_ratio),
            (r.effective_mass, l.effective_mass),
            (r.joint_impulse[0], l.joint_impulse[0]),
            (r.slip_velocity, l.slip_velocity),
        ] {
            assert_eq!(got.to_bits(), want.to_bits(), "touchdown {}", it.id);
        }
        assert_eq!(r.slid, l.slid);
        locked += usize::from(r.joint_impulse[0] != 0.0);
    }
    assert!(locked > 0, "the ankle carried no impulse at any touchdown");
    // The same options from a manifest's [model] section.
    let section: footstrike_replay::manifest::ModelSection =
        toml::from_str("ankle = \"locked\"\nfriction = 0.3").unwrap();
    assert_eq!(section.over(footstrike_msgs::ModelOptions::PAPER), model);
    assert!(
        toml::from_str::<footstrike_replay::manifest::ModelSection>("ankel = \"locked\"").is_err()
    );
    daemon.stop().unwrap();
}

#[test]
fn a_scaled_body_set_is_used_when_the_manifest_names_it() {
    let prefix = unique_prefix("body");
    let trial = Trial::load(&gait("fukuchi2017-running/RBDS001runT25.toml")).unwrap();
    let s = &trial.manifest.manifest.subject;
    let p = scaled_body(s.mass_kg, s.height_m).unwrap();
    let config = format!("prefix = \"{prefix}\"\n{}", body_table(5, "RBDS001", &p));
    let daemon = spawn(DaemonConfig::from_toml_str(&config).unwrap());
    let mut items = from_trial(&trial);
    items.truncate(6);
    for it in &mut items {
        it.state.as_mut().unwrap().body_id = 5;
    }
    let outcomes = replay(&items, trial.manifest.manifest.ids, &options(&prefix)).unwrap();
    let scaled = Body::new(p).unwrap();
    for (it, o) in items.iter().zip(&outcomes) {
        let Outcome::Result(r) = o else {
            panic!("{o:?}")
        };
        assert_eq!(r.body_id, 5);
        let local = impact_result(it.state.as_ref().unwrap(), Some(&scaled), 0);
        assert_eq!(r.effective_mass, local.effective_mass);
        let table1 = impact_result(it.state.as_ref().unwrap(), Some(&Body::table_1()), 0);
        assert_ne!(
            r.effective_mass, table1.effective_mass,
            "62 kg is not Table 1's 73 kg"
        );
    }
    daemon.stop().unwrap();
}

/// Against a daemon with its default configuration, a replay that registers the subject's
/// scaled body gets that body's numbers, bit for bit, for every touchdown, and the daemon
/// forgets the body when the replay ends; the binary does it by itself for a trial manifest.
#[test]
fn a_replay_registers_the_subjects_body_with_a_default_daemon() {
    let prefix = unique_prefix("register");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let manifest = gait("fukuchi2017-running/RBDS001runT25.toml");
    let trial = Trial::load(&manifest).unwrap();
    let s = &trial.manifest.manifest.subject;
    let p = scaled_body(s.mass_kg, s.height_m).unwrap();
    let scaled = Body::new(p).unwrap();
    let items = from_trial(&trial);
    let outcomes = replay(
        &items,
        trial.manifest.manifest.ids,
        &Options {
            body: Some(p),
            ..options(&prefix)
        },
    )
    .unwrap();
    let mut evaluated = 0;
    for (it, o) in items.iter().zip(&outcomes) {
        let Ok(state) = it.state.as_ref() else {
            continue;
        };
        let Outcome::Result(r) = o else {
            panic!("{o:?}")
        };
        assert!(
            r.body_id >= footstrike_msgs::REGISTERED_BODY_IDS.start,
            "{r:?}"
        );
        let local = impact_result(state, Some(&scaled), 0);
        assert_eq!(r.status, local.status, "touchdown {}", it.id);
        assert_eq!(r.effective_mass.to_bits(), local.effective_mass.to_bits());
        assert_eq!(r.cmske_ratio.to_bits(), local.cmske_ratio.to_bits());
        let table1 = impact_result(state, Some(&Body::table_1()), 0);
        assert_ne!(r.effective_mass, table1.effective_mass);
        evaluated += usize::from(r.is_ok());
    }
    assert!(evaluated > 10, "{evaluated} touchdowns evaluated");

    // The binary: the same numbers in its JSON lines, with no flag.
    let m = manifest.to_str().unwrap();
    let (status, json, err) = replay_bin(&[m, "--prefix", &prefix, "--speed", "0", "--json"]);
    assert!(status.success(), "{err}");
    let lines: Vec<Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), outcomes.len());
    for (v, o) in lines.iter().zip(&outcomes) {
        if let Outcome::Result(r) = o
            && r.is_ok()
        {
            assert_eq!(v["effective_mass"].as_f64(), Some(r.effective_mass), "{v}");
        }
    }
    // --daemon-body: the daemon's default body, Table 1.
    let (status, json, err) = replay_bin(&[
        m,
        "--prefix",
        &prefix,
        "--speed",
        "0",
        "--json",
        "--daemon-body",
    ]);
    assert!(status.success(), "{err}");
    let (i, state) = items
        .iter()
        .enumerate()
        .find_map(|(i, it)| it.state.as_ref().ok().map(|s| (i, s)))
        .unwrap();
    let line: Value = serde_json::from_str(json.lines().nth(i).unwrap()).unwrap();
    let table1 = impact_result(state, Some(&Body::table_1()), 0);
    assert_eq!(line["effective_mass"].as_f64(), Some(table1.effective_mass));
    let stats = daemon.stop().unwrap();
    assert_eq!(stats.clients.bodies_registered, 2, "{:?}", stats.clients);
    assert_eq!(stats.clients.left, 3, "every replay said goodbye");
}

#[test]
fn no_daemon_is_a_clear_error() {
    let mut o = options(&unique_prefix("absent"));
    o.ready_timeout = Duration::from_millis(300);
    let trial = Trial::load(&gait("opensim-rajagopal-running/run4.toml")).unwrap();
    let e = replay(&from_trial(&trial), trial.manifest.manifest.ids, &o).unwrap_err();
    assert!(
        e.to_string().contains("no footstrike daemon answered"),
        "{e}"
    );
}

fn replay_bin(args: &[&str]) -> (std::process::ExitStatus, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_footstrike-replay"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status,
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn the_binary_replays_trials_and_recordings() {
    let prefix = unique_prefix("bin");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let manifest = gait("opensim-hamner2010-running/subject02_running.toml");
    let m = manifest.to_str().unwrap();

    // The table: one row per touchdown, per-foot summary.
    let (status, table, err) = replay_bin(&[m, "--prefix", &prefix, "--speed", "0"]);
    assert!(status.success(), "{err}");
    let rows = table.lines().filter(|l| l.contains(" RFS ")).count();
    assert_eq!(rows, 29, "{table}");
    assert!(
        table.contains("left    n=15") && table.contains("right   n=14"),
        "{table}"
    );

    // JSON lines: eval's fields plus time, foot, strike_pattern and the state. With the
    // daemon's body, as a recording (which names no subject) is replayed below.
    let (status, json, err) = replay_bin(&[
        m,
        "--prefix",
        &prefix,
        "--speed",
        "0",
        "--json",
        "--daemon-body",
    ]);
    assert!(status.success(), "{err}");
    let lines: Vec<Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 29);
    for (i, v) in lines.iter().enumerate() {
        assert_eq!(v["id"], i as u64);
        assert_eq!(v["status"], "ok");
        for k in [
            "qdot_plus",
            "kinetic_energy",
            "cmske",
            "cmske_ratio",
            "effective_mass",
            "critical_friction",
            "impulse",
            "time",
            "foot",
            "strike_pattern",
            "state",
        ] {
            assert!(v.get(k).is_some(), "line {i} lacks {k}");
        }
        assert_eq!(v["state"]["q"].as_array().unwrap().len(), 5);
    }

    // record -> binary recording -> replay gives the same results.
    let dir = scratch("bin");
    let bin = dir.join("hamner.bin");
    let (status, _, err) = replay_bin(&["record", m, "-o", bin.to_str().unwrap()]);
    assert!(
        status.success() && err.contains("recorded 29 of 29"),
        "{err}"
    );
    let (status, json2, err) = replay_bin(&[
        bin.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--speed",
        "0",
        "--json",
    ]);
    assert!(status.success(), "{err}");
    let lines2: Vec<Value> = json2
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines2.len(), 29);
    for (a, b) in lines.iter().zip(&lines2) {
        assert_eq!(a["cmske_ratio"], b["cmske_ratio"]);
        assert_eq!(a["time"], b["time"]);
        assert_eq!(a["foot"], b["foot"]);
    }

    // A JSON-lines recording in the eval input format (one line invalid: an explicit error).
    let jsonl = dir.join("two.jsonl");
    std::fs::write(
        &jsonl,
        "{\"id\": 10, \"strike_index\": 0.0, \"q\": [0, 0, 0, 0.2618, 0.2618], \"qdot\": [0, -1, 0, 0, 0]}\n\
         {\"id\": 11, \"strike_index\": 1.5, \"q\": [0, 0, 0, 0, 0], \"qdot\": [0, -1, 0, 0, 0]}\n",
    )
    .unwrap();
    let (status, out, _) = replay_bin(&[jsonl.to_str().unwrap(), "--prefix", &prefix, "--json"]);
    assert_eq!(
        status.code(),
        Some(1),
        "a rejected touchdown makes the exit status 1"
    );
    let v: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(
        (v[0]["id"].as_u64(), v[1]["id"].as_u64()),
        (Some(10), Some(11))
    );
    // README example: heel strike, shank 15 deg forward, 1 m/s down: T_c/T = 0.925.
    assert!(
        (v[0]["cmske_ratio"].as_f64().unwrap() - 0.925).abs() < 0.001,
        "{}",
        v[0]
    );
    assert_eq!(v[1]["status"], "error");
    assert!(v[1]["error"].as_str().unwrap().contains("outside [0, 1]"));

    // A corrupted binary recording is refused with its byte offset, before any daemon call.
    let bad = dir.join("bad.bin");
    let bytes = std::fs::read(&bin).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() - 7]).unwrap();
    let (status, _, err) = replay_bin(&[bad.to_str().unwrap(), "--prefix", &prefix]);
    assert_eq!(status.code(), Some(2));
    assert!(
        err.contains("bad.bin: byte") && err.contains("truncated"),
        "{err}"
    );
    daemon.stop().unwrap();
}

#[test]
fn speed_one_keeps_the_recorded_timing() {
    let prefix = unique_prefix("timing");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let trial = Trial::load(&gait("opensim-rajagopal-running/run4.toml")).unwrap();
    let items = from_trial(&trial);
    // Round trip through the binary format first (the recording keeps times and feet).
    let rec = decode_binary(
        &encode_binary(&to_recording(&items)),
        std::path::Path::new("x"),
    )
    .unwrap();
    let items2 = from_recording(&rec);
    assert_eq!(items2.len(), items.len());
    assert!(
        items2
            .iter()
            .zip(&items)
            .all(|(a, b)| a.time_s == b.time_s && a.foot == b.foot)
    );
    assert_eq!(items2.iter().filter(|i| i.foot == Foot::Left).count(), 7);
    let span = items.last().unwrap().time_s.unwrap() - items[0].time_s.unwrap();
    let mut o = options(&prefix);
    o.speed = 4.0;
    let start = Instant::now();
    let outcomes = replay(&items2, trial.manifest.manifest.ids, &o).unwrap();
    let took = start.elapsed().as_secs_f64();
    assert!(
        outcomes
            .iter()
            .all(|o| matches!(o, Outcome::Result(r) if r.is_ok()))
    );
    // 4.48 s of touchdowns at 4x: never sooner than 1.12 s (the pacing holds each touchdown
    // back to its time). How much later depends on the machine's load, so it is not asserted;
    // the replay's benchmarks measure it.
    assert!(took >= span / 4.0, "took {took} s for {span} s at 4x");
    daemon.stop().unwrap();
}

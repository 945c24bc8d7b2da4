//! The `footstrike eval` contract, end to end through the built binary.
//!
//! Every expected number comes from the library (`model::evaluate`), never from the binary's
//! own output; the binary must reproduce it bit for bit through JSON.

use std::path::PathBuf;
use std::process::Output;

use footstrike::model::{Body, BodyParameters, Touchdown, evaluate};
use footstrike_testkit::run_binary;
use serde_json::{Value, json};

use crate::util::BIN;

/// Runs `footstrike <args>` with `stdin` piped in.
fn run(args: &[&str], stdin: &str) -> Output {
    run_binary(BIN, None, args, stdin.as_bytes())
}

fn stdout_lines(out: &Output) -> Vec<Value> {
    String::from_utf8(out.stdout.clone())
        .expect("UTF-8 output")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l:?}: {e}")))
        .collect()
}

/// A file in the temp dir unique to this test process and `name`.
fn temp_file(name: &str, contents: &str) -> PathBuf {
    let path =
        std::env::temp_dir().join(format!("footstrike-eval-cli-{}-{name}", std::process::id()));
    std::fs::write(&path, contents).unwrap();
    path
}

fn line(id: u64, s: f64, q: [f64; 5], qdot: [f64; 5]) -> String {
    json!({"id": id, "strike_index": s, "q": q, "qdot": qdot}).to_string()
}

fn as_f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{v} is not an array"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The output line equals the library's report, field by field, exactly.
fn assert_matches_library(out: &Value, body: &Body, id: u64, td: &Touchdown) {
    let r = evaluate(body, td).expect("library accepts it");
    assert_eq!(out["id"], json!(id), "{out}");
    assert_eq!(out["status"], "ok", "{out}");
    assert_eq!(as_f64s(&out["qdot_plus"]), r.qdot_plus.as_slice(), "{out}");
    assert_eq!(out["kinetic_energy"].as_f64(), Some(r.kinetic_energy));
    assert_eq!(
        out["kinetic_energy_after"].as_f64(),
        Some(r.kinetic_energy_after)
    );
    assert_eq!(out["cmske"].as_f64(), Some(r.cmske));
    assert_eq!(out["cmske_ratio"].as_f64(), Some(r.cmske_ratio));
    assert_eq!(out["effective_mass"].as_f64(), Some(r.effective_mass));
    assert_eq!(out["critical_friction"].as_f64(), Some(r.critical_friction));
    assert_eq!(as_f64s(&out["impulse"]), r.impulse.as_slice());
    assert!(out.get("error").is_none());
}

/// Deterministic pseudo-random touchdowns (xorshift), all valid.
fn touchdowns(n: usize) -> Vec<(u64, Touchdown)> {
    let mut next = footstrike_testkit::random::uniform(0x9E37_79B9_7F4A_7C15);
    (0..n)
        .map(|i| {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * next();
            let q = [
                u(-0.5, 0.5),
                u(-0.1, 0.1),
                u(-0.5, 0.8),
                u(-0.5, 0.5),
                u(-0.3, 0.6),
            ];
            let qdot = [
                u(0.0, 5.0),
                u(-3.0, -0.2),
                u(-5.0, 5.0),
                u(-5.0, 5.0),
                u(-5.0, 5.0),
            ];
            let s = if i % 10 == 0 {
                (i % 20 / 10) as f64
            } else {
                u(0.0, 1.0)
            };
            // ids out of order, including the extremes of u64.
            let id = match i {
                0 => u64::MAX,
                1 => 0,
                _ => (i as u64).wrapping_mul(0x2545_F491_4F6C_DD1D) >> 1,
            };
            (id, Touchdown::new(q, qdot, s))
        })
        .collect()
}

fn input_of(tds: &[(u64, Touchdown)]) -> String {
    tds.iter()
        .map(|(id, td)| {
            let q: [f64; 5] = td.q.into();
            let qdot: [f64; 5] = td.qdot.into();
            line(*id, td.strike_index, q, qdot) + "\n"
        })
        .collect()
}

#[test]
fn valid_lines_give_the_library_numbers_in_order() {
    let tds = touchdowns(300);
    let out = run(&["eval"], &input_of(&tds));
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = stdout_lines(&out);
    assert_eq!(lines.len(), tds.len());
    let body = Body::table_1();
    for (l, (id, td)) in lines.iter().zip(&tds) {
        assert_matches_library(l, &body, *id, td);
    }
}

#[test]
fn the_contract_example_line() {
    let out = run(
        &["eval"],
        r#"{"id": 7, "strike_index": 0.25, "q": [0, 0, 0, 0.26, 0.26], "qdot": [0, -1, 0, 0, 0]}"#,
    );
    assert!(out.status.success());
    let lines = stdout_lines(&out);
    assert_eq!(lines.len(), 1, "a last line without newline is still read");
    let td = Touchdown::new(
        [0.0, 0.0, 0.0, 0.26, 0.26],
        [0.0, -1.0, 0.0, 0.0, 0.0],
        0.25,
    );
    assert_matches_library(&lines[0], &Body::table_1(), 7, &td);
    for key in [
        "id",
        "status",
        "qdot_plus",
        "kinetic_energy",
        "cmske",
        "cmske_ratio",
        "effective_mass",
        "critical_friction",
        "impulse",
    ] {
        assert!(lines[0].get(key).is_some(), "missing {key}");
    }
}

#[test]
fn blank_lines_are_skipped() {
    let tds = touchdowns(3);
    let body: Vec<String> = input_of(&tds).lines().map(str::to_owned).collect();
    let input = format!("\n{}\n   \n\t\n{}\r\n\r\n{}\n\n", body[0], body[1], body[2]);
    let out = run(&["eval"], &input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = stdout_lines(&out);
    assert_eq!(lines.len(), 3);
    for (l, (id, td)) in lines.iter().zip(&tds) {
        assert_matches_library(l, &Body::table_1(), *id, td);
    }
}

/// Each bad line gives an error line with the right id (null when the line gives none) and a
/// message naming the field and the value; the good line after it is still evaluated.
#[test]
fn invalid_lines_are_reported_and_the_next_line_still_processed() {
    let good_td = Touchdown::new([0.0, 0.0, 0.1, 0.2, 0.3], [3.0, -1.0, 0.0, 0.0, 0.0], 0.3);
    let good = |id: u64| {
        line(
            id,
            0.3,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [3.0, -1.0, 0.0, 0.0, 0.0],
        )
    };
    // (line, expected id, fragments the message must contain)
    let cases: Vec<(String, Value, Vec<&str>)> = vec![
        (
            "not json at all".into(),
            Value::Null,
            vec!["not valid JSON"],
        ),
        (
            r#"{"id": 5, "strike_index": 0.1, "q": [0,0,0,0,0]"#.into(),
            Value::Null,
            vec!["not valid JSON"],
        ),
        (
            "[1, 2, 3]".into(),
            Value::Null,
            vec!["expected a JSON object"],
        ),
        (
            r#"{"strike_index": 0, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            Value::Null,
            vec!["id"],
        ),
        (
            r#"{"id": -4, "strike_index": 0, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            Value::Null,
            vec!["id", "-4"],
        ),
        (
            r#"{"id": 11, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(11),
            vec!["missing", "strike_index"],
        ),
        (
            r#"{"id": 12, "strike_index": 0.5, "qdot": [0,-1,0,0,0]}"#.into(),
            json!(12),
            vec!["missing", "q"],
        ),
        (
            r#"{"id": 13, "strike_index": 0.5, "q": [0,0,0,0,0]}"#.into(),
            json!(13),
            vec!["missing", "qdot"],
        ),
        (
            r#"{"id": 14, "strike_index": 0.5, "q": [0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(14),
            vec!["q", "4 elements", "5"],
        ),
        (
            r#"{"id": 15, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0,0]}"#.into(),
            json!(15),
            vec!["qdot", "6 elements"],
        ),
        (
            r#"{"id": 16, "strike_index": 0.5, "q": [0,0,"x",0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(16),
            vec!["q[2]", "alpha", "\"x\"", "not a number"],
        ),
        (
            r#"{"id": 17, "strike_index": "heel", "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(17),
            vec!["strike_index", "\"heel\"", "not a number"],
        ),
        (
            r#"{"id": 18, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [0,null,0,0,0]}"#.into(),
            json!(18),
            vec!["qdot[1]", "null"],
        ),
        (
            r#"{"id": 19, "strike_index": 1.5, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(19),
            vec!["strike_index", "1.5", "[0, 1]"],
        ),
        (
            r#"{"id": 20, "strike_index": -0.25, "q": [0,0,0,0,0], "qdot": [0,-1,0,0,0]}"#.into(),
            json!(20),
            vec!["strike_index", "-0.25"],
        ),
        (
            r#"{"id": 21, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [0,0,0,0,0]}"#.into(),
            json!(21),
            vec!["qdot", "zero"],
        ),
        (
            r#"{"id": 22, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [1e200,0,0,0,0]}"#.into(),
            json!(22),
            vec!["too large"],
        ),
        (
            r#"{"id": 23, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": "fast"}"#.into(),
            json!(23),
            vec!["qdot", "\"fast\"", "array"],
        ),
        // Beyond f64 range: still named, and the line keeps its id.
        (
            r#"{"id": 24, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [1e400,0,0,0,0]}"#.into(),
            json!(24),
            vec!["qdot[0]", "1e400", "beyond the range of double precision"],
        ),
    ];
    let mut input = String::new();
    for (i, (bad, _, _)) in cases.iter().enumerate() {
        input += bad;
        input += "\n";
        input += &good(1000 + i as u64);
        input += "\n";
    }
    let out = run(&["eval"], &input);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a rejected line makes the exit status non-zero"
    );
    let lines = stdout_lines(&out);
    assert_eq!(
        lines.len(),
        2 * cases.len(),
        "one output line per input line"
    );
    let body = Body::table_1();
    for (i, (bad, id, fragments)) in cases.iter().enumerate() {
        let err = &lines[2 * i];
        assert_eq!(err["status"], "error", "{bad} -> {err}");
        assert_eq!(&err["id"], id, "{bad} -> {err}");
        let msg = err["error"].as_str().expect("error message");
        for f in fragments {
            assert!(msg.contains(f), "{bad}: message {msg:?} lacks {f:?}");
        }
        assert!(err.get("cmske").is_none() && err.get("qdot_plus").is_none());
        assert_matches_library(&lines[2 * i + 1], &body, 1000 + i as u64, &good_td);
    }
}

/// The contract's "a message that names the field and the bad value" also holds where the
/// value is a valid f64 whose energy overflows (`1e200`) and where the number lies beyond f64
/// altogether (`1e400`, a JSON syntax error for serde_json): both keep the line's id.
#[test]
fn overflow_errors_name_the_field_and_value() {
    let input = [
        r#"{"id": 22, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [1e200,0,0,0,0]}"#,
        r#"{"id": 24, "strike_index": 0.5, "q": [0,0,0,0,0], "qdot": [1e400,0,0,0,0]}"#,
    ]
    .join("\n");
    let lines = stdout_lines(&run(&["eval"], &input));
    for (l, (id, value)) in lines.iter().zip([(22, "1e200"), (24, "1e400")]) {
        assert_eq!(l["id"], json!(id), "{l}");
        let msg = l["error"].as_str().unwrap();
        assert!(msg.contains("qdot[0]") && msg.contains(value), "{msg}");
    }
}

#[test]
fn exit_status_is_zero_iff_no_line_rejected() {
    let tds = touchdowns(5);
    let ok = input_of(&tds);
    assert_eq!(run(&["eval"], &ok).status.code(), Some(0));
    assert_eq!(
        run(&["eval"], "").status.code(),
        Some(0),
        "empty input is fine"
    );
    assert_eq!(run(&["eval"], "\n\n").status.code(), Some(0));
    let one_bad = format!(
        "{ok}{}\n",
        line(9, 2.0, [0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0])
    );
    let out = run(&["eval"], &one_bad);
    assert_ne!(out.status.code(), Some(0));
    assert_eq!(stdout_lines(&out).len(), 6, "all lines still answered");
    // A rejected line first, then good ones: still non-zero.
    let bad_first = format!("{{\n{ok}");
    assert_ne!(run(&["eval"], &bad_first).status.code(), Some(0));
}

#[test]
fn file_argument_works_like_stdin() {
    let tds = touchdowns(50);
    let mut input = input_of(&tds);
    input += "garbage\n";
    let path = temp_file("input.jsonl", &input);
    let from_file = run(
        &["eval", path.to_str().unwrap()],
        "this stdin must be ignored\n",
    );
    let from_stdin = run(&["eval"], &input);
    assert_eq!(from_file.stdout, from_stdin.stdout);
    assert_eq!(from_file.status.code(), Some(1));
    assert_eq!(stdout_lines(&from_file).len(), 51);
    std::fs::remove_file(&path).unwrap();

    let missing = run(&["eval", "/nonexistent/footstrike/input.jsonl"], "");
    assert_eq!(missing.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(
        stderr.contains("/nonexistent/footstrike/input.jsonl"),
        "{stderr}"
    );
    assert!(missing.stdout.is_empty());
}

#[test]
fn params_file_changes_the_body() {
    let tds = touchdowns(20);
    let input = input_of(&tds);
    let toml = "m_b = 80.0\nj_f = 6.26e-3\n";
    let path = temp_file("heavy.toml", toml);
    let out = run(&["eval", "--params", path.to_str().unwrap()], &input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let body = Body::new(BodyParameters::from_toml_str(toml).unwrap()).unwrap();
    let lines = stdout_lines(&out);
    for (l, (id, td)) in lines.iter().zip(&tds) {
        assert_matches_library(l, &body, *id, td);
    }
    // And it really differs from Table 1.
    let default = stdout_lines(&run(&["eval"], &input));
    assert_ne!(default[0]["kinetic_energy"], lines[0]["kinetic_energy"]);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_params_file_gives_a_clear_error() {
    let input = line(1, 0.0, [0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0]);
    for (name, toml, fragments) in [
        ("syntax.toml", "m_b = \n", vec!["syntax.toml", "line 1"]),
        ("type.toml", "m_b = \"heavy\"\n", vec!["type.toml", "m_b"]),
        ("unknown.toml", "m_x = 1.0\n", vec!["unknown.toml", "m_x"]),
        (
            "negative.toml",
            "m_s = -3.0\n",
            vec!["negative.toml", "m_s", "-3"],
        ),
        (
            "com.toml",
            "d_f = 0.3\n",
            vec!["com.toml", "d_f", "0.3", "l_f"],
        ),
    ] {
        let path = temp_file(name, toml);
        let out = run(&["eval", "--params", path.to_str().unwrap()], &input);
        assert_eq!(out.status.code(), Some(2), "{name}");
        assert!(
            out.stdout.is_empty(),
            "{name}: nothing evaluated with a bad body"
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        for f in fragments {
            assert!(stderr.contains(f), "{name}: {stderr:?} lacks {f:?}");
        }
        std::fs::remove_file(&path).unwrap();
    }
    let out = run(&["eval", "--params", "/nonexistent/body.toml"], &input);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/body.toml"));
}

#[test]
fn human_form_prints_a_table_in_degrees() {
    let out = run(
        &[
            "eval",
            "--strike-index",
            "0",
            "--beta",
            "15",
            "--gamma",
            "15",
            "--vy",
            "-1",
        ],
        "",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let b = 15f64.to_radians();
    let r = evaluate(
        &Body::table_1(),
        &Touchdown::new([0.0, 0.0, 0.0, b, b], [0.0, -1.0, 0.0, 0.0, 0.0], 0.0),
    )
    .unwrap();
    let ratio_line = text
        .lines()
        .find(|l| l.contains("T_c / T"))
        .unwrap_or_else(|| panic!("no T_c / T row in\n{text}"));
    assert!(
        ratio_line.contains(&format!("{:.4}", r.cmske_ratio)),
        "{ratio_line}"
    );
    assert!(
        ratio_line.contains(&format!("{:.2} %", 100.0 * r.cmske_ratio)),
        "{ratio_line}"
    );
    let me_line = text.lines().find(|l| l.contains("effective mass")).unwrap();
    assert!(
        me_line.contains(&format!("{:.4}", r.effective_mass)),
        "{me_line}"
    );
    assert!(text.contains("15.00"), "angles shown in degrees:\n{text}");
    assert!(
        text.lines().count() >= 10,
        "a table, not one number:\n{text}"
    );

    // Degrees, not radians: 15 rad would be a different touchdown.
    let rad = run(
        &[
            "eval",
            "--beta",
            "0.2617993877991494",
            "--gamma",
            "0.2617993877991494",
            "--vy",
            "-1",
        ],
        "",
    );
    let rad_text = String::from_utf8(rad.stdout).unwrap();
    assert!(!rad_text.contains(&format!("{:.4}", r.cmske_ratio)));

    // A bad flag value is an error, not a table.
    let bad = run(&["eval", "--strike-index", "1.5", "--vy", "-1"], "");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("strike_index = 1.5"));
    let mixed = run(&["eval", "some.jsonl", "--beta", "3"], "");
    assert_eq!(mixed.status.code(), Some(2));
}

#[test]
fn help_mentions_degrees() {
    let out = run(&["eval", "--help"], "");
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap().to_lowercase();
    assert!(help.contains("degrees"), "{help}");
    for flag in [
        "--strike-index",
        "--alpha",
        "--beta",
        "--gamma",
        "--vx",
        "--vy",
        "--params",
    ] {
        assert!(help.contains(flag), "--help lacks {flag}");
    }
}

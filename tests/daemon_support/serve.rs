//! `footstrike` as a child process of a test: the daemon ([`Serve`]) and one-shot commands
//! with stdin ([`run_binary`]).

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The `footstrike` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_footstrike");

/// A running `footstrike serve` with its stderr collected line by line.
pub struct Serve {
    pub child: Child,
    lines: Receiver<String>,
    all: Arc<Mutex<Vec<String>>>,
}

impl Serve {
    pub fn start(args: &[&str]) -> Serve {
        Serve::start_in(None, args)
    }

    /// Starts it in the working directory `dir` (iceoryx2 reads `./config/iceoryx2.toml`).
    pub fn start_in(dir: Option<&Path>, args: &[&str]) -> Serve {
        let mut command = Command::new(BIN);
        if let Some(dir) = dir {
            command.current_dir(dir);
        }
        let mut child = command
            .arg("serve")
            .args(args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start footstrike serve");
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = channel();
        let all = Arc::new(Mutex::new(Vec::new()));
        let keep = all.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                keep.lock().unwrap().push(line.clone());
                let _ = tx.send(line);
            }
        });
        Serve { child, lines, all }
    }

    /// Starts it and waits for its "ready" line.
    pub fn ready(args: &[&str]) -> Serve {
        let mut s = Serve::start(args);
        assert!(
            s.wait_for("footstrike daemon ready", Duration::from_secs(20)),
            "no ready line; stderr: {:?}",
            s.log()
        );
        s
    }

    pub fn wait_for(&mut self, needle: &str, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.contains(needle) => return true,
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => {
                    return false;
                }
            }
        }
    }

    pub fn log(&self) -> Vec<String> {
        self.all.lock().unwrap().clone()
    }

    pub fn signal(&self, signal: &str) {
        let ok = Command::new("kill")
            .args([&format!("-{signal}"), &self.child.id().to_string()])
            .status()
            .expect("kill")
            .success();
        assert!(ok, "kill -{signal} failed");
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                // Let the reader thread take the last lines.
                std::thread::sleep(Duration::from_millis(50));
                return status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("footstrike serve did not exit; stderr: {:?}", self.log());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Writes `text` to a temporary file unique to this process and `name`.
pub fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!(
        "footstrike-test-{}-{name}.toml",
        std::process::id()
    ));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the `footstrike` binary with `args` in `dir` (default: the test's own), feeding it
/// `stdin`, and returns its output; kills it and fails the test after 60 s.
pub fn run_binary(dir: Option<&Path>, args: &[&str], stdin: &[u8]) -> Output {
    const LIMIT: Duration = Duration::from_secs(60);
    let mut command = Command::new(BIN);
    if let Some(dir) = dir {
        command.current_dir(dir);
    }
    let mut child = command
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("footstrike runs");
    let pid = child.id();
    let mut input = child.stdin.take().unwrap();
    let stdin = stdin.to_vec();
    let writer = std::thread::spawn(move || {
        // A child that exits early closes its stdin: a broken pipe is not this test's failure.
        let _ = input.write_all(&stdin);
    });
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(LIMIT) {
        Ok(out) => {
            writer.join().unwrap();
            out.unwrap()
        }
        Err(_) => {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
            panic!("footstrike {args:?} did not finish within {LIMIT:?}");
        }
    }
}

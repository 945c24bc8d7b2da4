//! `footstrike serve` as a child process of a bench binary (`benches/daemon_roundtrip.rs`,
//! `benches/soak.rs`): started with its log in a temporary file, its CPU time and memory read
//! from `/proc/<pid>`, stopped with SIGTERM.

// Each bench uses only part of this.
#![allow(dead_code)]

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// A running `footstrike serve`; killed when dropped if still running.
pub struct ChildDaemon {
    child: Child,
    log: PathBuf,
}

/// Memory of a process from `/proc/<pid>/status`, in kB.
#[derive(Debug, Clone, Copy)]
pub struct Memory {
    pub rss_kb: u64,
    pub hwm_kb: u64,
    /// Part of VmRSS that is anonymous (heap, stacks).
    pub anon_kb: u64,
    /// Part of VmRSS that is shared memory (the iceoryx2 segments, as their pages get touched).
    pub shmem_kb: u64,
}

impl ChildDaemon {
    /// Starts `footstrike serve --prefix <prefix> <extra>`, pinned to `cpu` with `taskset` if
    /// given; its stdout and stderr go to `<tmp>/<prefix>.log`.
    pub fn start(prefix: &str, extra: &[&str], cpu: Option<usize>) -> Result<Self> {
        let log = std::env::temp_dir().join(format!("{prefix}.log"));
        let file = std::fs::File::create(&log)?;
        let exe = env!("CARGO_BIN_EXE_footstrike");
        let mut command = match cpu {
            Some(cpu) => {
                let mut c = Command::new("taskset");
                c.arg("-c").arg(cpu.to_string()).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        let child = command
            .arg("serve")
            .arg("--prefix")
            .arg(prefix)
            .args(extra)
            .stdin(Stdio::null())
            .stdout(file.try_clone()?)
            .stderr(file)
            .spawn()?;
        Ok(ChildDaemon { child, log })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The daemon's log file.
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// CPU time used so far by all threads in ns (`schedstat`), and voluntary context
    /// switches (wake-ups).
    pub fn cpu(&self) -> Result<(u64, u64)> {
        let mut ns = 0u64;
        let mut switches = 0u64;
        for task in std::fs::read_dir(format!("/proc/{}/task", self.pid()))? {
            let dir = task?.path();
            let sched = std::fs::read_to_string(dir.join("schedstat"))?;
            ns += sched
                .split_whitespace()
                .next()
                .ok_or("empty schedstat")?
                .parse::<u64>()?;
            let status = std::fs::read_to_string(dir.join("status"))?;
            for line in status.lines() {
                if let Some(v) = line.strip_prefix("voluntary_ctxt_switches:") {
                    switches += v.trim().parse::<u64>()?;
                }
            }
        }
        Ok((ns, switches))
    }

    /// VmRSS, VmHWM, RssAnon and RssShmem.
    pub fn memory(&self) -> Result<Memory> {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid()))?;
        let field = |name: &str| -> Result<u64> {
            let line = status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .ok_or_else(|| format!("no {name} in /proc/{}/status", self.pid()))?;
            Ok(line.trim().trim_end_matches("kB").trim().parse()?)
        };
        Ok(Memory {
            rss_kb: field("VmRSS:")?,
            hwm_kb: field("VmHWM:")?,
            anon_kb: field("RssAnon:")?,
            shmem_kb: field("RssShmem:")?,
        })
    }

    /// SIGTERM, then waits for the exit (SIGKILL and an error after 5 s).
    pub fn stop(mut self) -> Result<ExitStatus> {
        Command::new("kill")
            .arg("-TERM")
            .arg(self.pid().to_string())
            .status()?;
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(status) = self.child.try_wait()? {
                return Ok(status);
            }
            if Instant::now() > deadline {
                self.child.kill()?;
                self.child.wait()?;
                return Err(format!(
                    "daemon ignored SIGTERM for 5 s (log: {})",
                    self.log.display()
                )
                .into());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for ChildDaemon {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

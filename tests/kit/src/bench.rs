//! What the criterion benches of the model share: [`ThreadCpuTime`], a measurement of the
//! CPU time of the benchmark thread, and [`varied_touchdowns`], deterministic touchdowns over
//! the model's range.

use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use footstrike_model::Touchdown;

/// CPU time consumed by the calling thread (Linux `CLOCK_THREAD_CPUTIME_ID`): on a machine
/// shared with other work, wall time includes waiting for a core, thread CPU time is the cost
/// on one core. `Criterion::default().with_measurement(ThreadCpuTime)`.
pub struct ThreadCpuTime;

/// Formats the durations, as for wall time.
static WALL: WallTime = WallTime;

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock_id: i32, tp: *mut Timespec) -> i32;
}

const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// The calling thread's CPU time so far.
pub fn thread_cpu_now() -> Duration {
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec (64-bit Linux layout); the clock id is
    // Linux's CLOCK_THREAD_CPUTIME_ID.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Measurement for ThreadCpuTime {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        thread_cpu_now()
    }
    fn end(&self, start: Duration) -> Duration {
        thread_cpu_now() - start
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

/// `n` random, valid touchdowns (the same for every call): all strike indices, foot angles
/// from -0.3 to 0.5 rad, bent and extended knees (`gamma = beta` for every fourth), and
/// velocities alternately vertical only and tilted with joint rates, so neither branch
/// prediction nor constant folding sees a repeated input.
pub fn varied_touchdowns(n: usize) -> Vec<Touchdown> {
    let mut next = crate::random::uniform(0x2545_F491_4F6C_DD1D);
    (0..n)
        .map(|i| {
            let mut u = |lo: f64, hi: f64| lo + (hi - lo) * next();
            let beta = u(-0.3, 0.45);
            let gamma = if i % 4 == 0 { beta } else { u(0.0, 0.45) };
            let qdot = if i % 2 == 0 {
                [0.0, -u(0.5, 1.5), 0.0, 0.0, 0.0]
            } else {
                [
                    u(3.0, 5.0),
                    -u(0.5, 1.5),
                    u(-3.0, 3.0),
                    u(-3.0, 3.0),
                    u(-3.0, 3.0),
                ]
            };
            Touchdown::new([0.0, 0.0, u(-0.3, 0.5), beta, gamma], qdot, u(0.0, 1.0))
        })
        .collect()
}

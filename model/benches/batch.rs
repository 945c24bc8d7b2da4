//! Criterion benchmark of the batched evaluation against the scalar one: nanoseconds per
//! touchdown over N = 100 000 distinct touchdowns, one thread.
//!
//! `cargo bench -p footstrike-model --bench batch` (criterion reports time per iteration and,
//! with `Throughput::Elements(N)`, touchdowns per second: ns per touchdown is the time divided
//! by N). The touchdowns are random and valid over the model's range (all strike indices, bent
//! and extended knees, vertical and tilted velocities), so neither branch prediction nor
//! constant folding sees a repeated input.
//!
//! Benchmarks, each of the N touchdowns evaluated once per iteration:
//! - `scalar/report`, `batch/report`, `batch_avx2/report`, `batch_portable/report`: every
//!   report (or error) goes through `black_box`, so all of it is computed. `batch` is
//!   [`evaluate_each`] (eight AVX-512 lanes where the CPU has AVX-512F, else four AVX2 lanes
//!   where it has AVX2), `batch_avx2` the same in four AVX2 lanes, `batch_portable` in four
//!   lanes without AVX2 (SSE2 on x86-64).
//! - `scalar/slice`, `batch/slice`: the results written to a slice of N results
//!   (`out[i] = evaluate(..)` in a loop, and [`evaluate_many`]): 100 000 reports of about
//!   half a kilobyte each, so this also measures the stores to memory.
//! - `scalar/columns`, `batch/columns`: the fields the Python package returns (`qdot+`, `T`,
//!   `T+`, `T_c`, `T_c / T`, `m_e`, `mu_c`, `Lambda`) written to columns, as a caller that
//!   fills arrays does; the matrices it does not read need not be computed.
//! - `batch_with/arrays`, `fours/arrays`: the same fields and the friction need, each into an
//!   array of its own (one per field, `qdot+` and `Lambda` row-major), as the Python package's
//!   columns are: [`evaluate_each_with`] one touchdown at a time against
//!   [`evaluate_fours_with`], whose chunks of four come field by field (one store of four per
//!   field); `fours_avx2/arrays` the latter in four AVX2 lanes.
//! - `rows/arrays`, `rows_avx2/arrays`: the same as `fours/arrays` from flat arrays
//!   ([`TouchdownRows`], `q` and `qdot` row after row, the layout of numpy's arrays), through
//!   [`evaluate_rows_with`](footstrike_model::evaluate_rows_with), which reads the lanes
//!   straight from the arrays instead of a `Touchdown` per row.
//!
//! Each runs twice, in group `wall` (wall-clock time) and in group `thread_cpu` (CPU time of
//! the benchmark thread, `CLOCK_THREAD_CPUTIME_ID`): on a machine shared with other work,
//! wall time includes waiting for a core, thread CPU time is the cost on one core.

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use footstrike_model::{
    Body, CodePath, FourReports, Handed, ImpactOptions, ImpactReport, TouchdownError,
    TouchdownRows, VariantReport, evaluate, evaluate_each, evaluate_each_via, evaluate_each_with,
    evaluate_fours_with_via, evaluate_many, evaluate_rows_with_via,
};
use footstrike_testkit::bench::{ThreadCpuTime, varied_touchdowns};

/// Number of touchdowns per iteration.
const N: usize = 100_000;

/// The columns a caller fills, those of the Python package's `evaluate`: `qdot+`, `T`, `T+`,
/// `T_c`, `T_c / T`, `m_e`, `mu_c` and `Lambda` (not the matrices `M_e` and `P_c`).
struct Columns {
    qdot_plus: Vec<[f64; 5]>,
    scalars: Vec<[f64; 6]>,
    impulse: Vec<[f64; 2]>,
}

impl Columns {
    fn new() -> Self {
        Columns {
            qdot_plus: vec![[0.0; 5]; N],
            scalars: vec![[0.0; 6]; N],
            impulse: vec![[0.0; 2]; N],
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, r: Result<ImpactReport, TouchdownError>) {
        let r = r.expect("valid touchdowns");
        self.qdot_plus[i] = r.qdot_plus.into();
        self.scalars[i] = [
            r.kinetic_energy,
            r.kinetic_energy_after,
            r.cmske,
            r.cmske_ratio,
            r.effective_mass,
            r.critical_friction,
        ];
        self.impulse[i] = r.impulse.into();
    }
}

/// The fields of [`Columns`] and the friction need, one array each, as `footstrike.evaluate`
/// returns them.
struct Arrays {
    qdot_plus: Vec<f64>,
    scalars: [Vec<f64>; 7],
    impulse: Vec<f64>,
}

impl Arrays {
    fn new() -> Self {
        Arrays {
            qdot_plus: vec![0.0; 5 * N],
            scalars: std::array::from_fn(|_| vec![0.0; N]),
            impulse: vec![0.0; 2 * N],
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, r: Result<VariantReport, TouchdownError>) {
        let v = r.expect("valid touchdowns");
        let r = &v.report;
        self.qdot_plus[5 * i..5 * i + 5].copy_from_slice(r.qdot_plus.as_slice());
        let [t, tp, tc, ratio, me, mu, need] = &mut self.scalars;
        t[i] = r.kinetic_energy;
        tp[i] = r.kinetic_energy_after;
        tc[i] = r.cmske;
        ratio[i] = r.cmske_ratio;
        me[i] = r.effective_mass;
        mu[i] = r.critical_friction;
        need[i] = v.friction_needed.unwrap_or(f64::NAN);
        self.impulse[2 * i..2 * i + 2].copy_from_slice(r.impulse.as_slice());
    }

    #[inline(always)]
    fn set_four(&mut self, i: usize, f: &FourReports) {
        let qp = &mut self.qdot_plus[5 * i..5 * i + 20];
        for l in 0..4 {
            for (j, c) in f.qdot_plus.iter().enumerate() {
                qp[5 * l + j] = c[l];
            }
        }
        let [t, tp, tc, ratio, me, mu, need] = &mut self.scalars;
        t[i..i + 4].copy_from_slice(&f.kinetic_energy);
        tp[i..i + 4].copy_from_slice(&f.kinetic_energy_after);
        tc[i..i + 4].copy_from_slice(&f.cmske);
        ratio[i..i + 4].copy_from_slice(&f.cmske_ratio);
        me[i..i + 4].copy_from_slice(&f.effective_mass);
        mu[i..i + 4].copy_from_slice(&f.critical_friction);
        need[i..i + 4].copy_from_slice(&f.friction_needed);
        let imp = &mut self.impulse[2 * i..2 * i + 8];
        for l in 0..4 {
            imp[2 * l] = f.impulse[0][l];
            imp[2 * l + 1] = f.impulse[1][l];
        }
    }
}

fn bench<M: Measurement>(c: &mut Criterion<M>, group_name: &str) {
    let body = Body::table_1();
    let tds = varied_touchdowns(N);
    assert!(tds.iter().all(|td| evaluate(&body, td).is_ok()));
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(N as u64));
    group.sample_size(20);

    group.bench_function("scalar/report", |b| {
        b.iter(|| {
            let body = black_box(&body);
            for td in black_box(&tds) {
                let _ = black_box(evaluate(body, td));
            }
        })
    });
    group.bench_function("batch/report", |b| {
        b.iter(|| {
            let tds = black_box(&tds);
            evaluate_each(
                black_box(&body),
                N,
                |i| tds[i],
                |_, r| {
                    let _ = black_box(r);
                },
            )
        })
    });
    for (name, path) in [
        ("batch_avx2/report", CodePath::Avx2),
        ("batch_portable/report", CodePath::Portable),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let tds = black_box(&tds);
                evaluate_each_via(
                    path,
                    black_box(&body),
                    N,
                    |i| tds[i],
                    |_, r| {
                        let _ = black_box(r);
                    },
                )
            })
        });
    }

    let mut out: Vec<Result<ImpactReport, TouchdownError>> =
        vec![Err(TouchdownError::ZeroKineticEnergy); N];
    group.bench_function("scalar/slice", |b| {
        b.iter(|| {
            let body = black_box(&body);
            for (o, td) in out.iter_mut().zip(black_box(&tds)) {
                *o = evaluate(body, td);
            }
            black_box(&mut out);
        })
    });
    group.bench_function("batch/slice", |b| {
        b.iter(|| {
            evaluate_many(black_box(&body), black_box(&tds), &mut out);
            black_box(&mut out);
        })
    });

    let mut columns = Columns::new();
    group.bench_function("scalar/columns", |b| {
        b.iter(|| {
            let body = black_box(&body);
            for (i, td) in black_box(&tds).iter().enumerate() {
                columns.set(i, evaluate(body, td));
            }
            black_box(&mut columns);
        })
    });
    group.bench_function("batch/columns", |b| {
        b.iter(|| {
            let tds = black_box(&tds);
            evaluate_each(black_box(&body), N, |i| tds[i], |i, r| columns.set(i, r));
            black_box(&mut columns);
        })
    });
    let mut arrays = Arrays::new();
    let options = ImpactOptions::PAPER;
    group.bench_function("batch_with/arrays", |b| {
        b.iter(|| {
            let tds = black_box(&tds);
            evaluate_each_with(
                black_box(&body),
                black_box(&options),
                N,
                |i| tds[i],
                |i, r| arrays.set(i, r),
            );
            black_box(&mut arrays);
        })
    });
    // `evaluate_fours_with` is `evaluate_fours_with_via(CodePath::Detected, ..)`.
    for (name, path) in [
        ("fours/arrays", CodePath::Detected),
        ("fours_avx2/arrays", CodePath::Avx2),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let tds = black_box(&tds);
                evaluate_fours_with_via(
                    path,
                    black_box(&body),
                    black_box(&options),
                    N,
                    |i| tds[i],
                    |i, handed| match handed {
                        Handed::Four(f) => arrays.set_four(i, f),
                        Handed::One(r) => arrays.set(i, r),
                    },
                );
                black_box(&mut arrays);
            })
        });
    }
    // The same from flat arrays, as numpy holds them: `evaluate_rows_with` reads the lanes
    // straight from `q`, `qdot` and the strike indices.
    let q: Vec<f64> = tds.iter().flat_map(|td| td.q.iter().copied()).collect();
    let qdot: Vec<f64> = tds.iter().flat_map(|td| td.qdot.iter().copied()).collect();
    let s: Vec<f64> = tds.iter().map(|td| td.strike_index).collect();
    let rows = TouchdownRows::new(&q, &qdot, &s, N).expect("N rows");
    for (name, path) in [
        ("rows/arrays", CodePath::Detected),
        ("rows_avx2/arrays", CodePath::Avx2),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                evaluate_rows_with_via(
                    path,
                    black_box(&body),
                    black_box(&options),
                    black_box(&rows),
                    |i, handed| match handed {
                        Handed::Four(f) => arrays.set_four(i, f),
                        Handed::One(r) => arrays.set(i, r),
                    },
                );
                black_box(&mut arrays);
            })
        });
    }
    group.finish();
}

fn wall(c: &mut Criterion) {
    bench(c, "wall");
}

fn thread_cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench(c, "thread_cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = thread_cpu
}
criterion_main!(wall_time, cpu_time);

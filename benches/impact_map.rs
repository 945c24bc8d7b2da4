//! Criterion benchmark of one touchdown evaluation (target <= 200 ns for the paper's model),
//! and of each variant of the model.
//!
//! `cargo bench --bench impact_map`. The inputs cycle through 64 varied touchdowns (all strike
//! patterns, bent and extended knees, vertical and tilted velocities, random bodies are not
//! needed: the cost does not depend on the parameter values), so neither the branch predictor
//! nor constant folding sees one repeated input; every input and the body go through
//! `black_box`.
//!
//! Benchmarks:
//! - `evaluate`: `model::evaluate`, the whole report (validation, M, Phi, two Cholesky
//!   solves, P_c, qdot+, energies, M_e, mu_c, Lambda). The figure the target is about.
//! - `mass_matrix`: eq. (2) alone.
//! - `impact_map_new`: `ImpactMap::new` (M, Phi, Phi^+, P_c), no velocity-dependent part.
//! - `evaluate_batch_1000`: 1000 evaluations in a loop, reported per element.
//! - `variant/<name>`: `model::evaluate_with` with one variant each: `paper` (the paper's
//!   options: the cost of the dispatch over `evaluate`), `locked_ankle`, `rigid_leg`,
//!   `restitution_0.5`, `friction_0.3` (slides where the need exceeds 0.3), `foot_shank`.
//!
//! Each runs twice: in group `wall` (criterion's default wall-clock time) and in group
//! `thread_cpu` (CPU time of the benchmark thread, `CLOCK_THREAD_CPUTIME_ID`). The machine has
//! two cores shared with other work; when it is loaded, wall time includes the time the thread
//! waits for a core, while thread CPU time is the cost of the evaluation on one core, which is
//! what the 200 ns target is about. On an idle machine the two agree.

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use footstrike::model::{
    Body, ImpactMap, ImpactOptions, Joint, LegModel, evaluate, evaluate_with, mass_matrix,
};
use footstrike_testkit::bench::{ThreadCpuTime, varied_touchdowns};

/// The variants benchmarked, by name.
fn variants() -> Vec<(&'static str, ImpactOptions)> {
    let paper = ImpactOptions::PAPER;
    vec![
        ("paper", paper),
        (
            "locked_ankle",
            ImpactOptions {
                ankle: Joint::Locked,
                ..paper
            },
        ),
        ("rigid_leg", ImpactOptions::RIGID_LEG),
        (
            "restitution_0.5",
            ImpactOptions {
                restitution: 0.5,
                ..paper
            },
        ),
        (
            "friction_0.3",
            ImpactOptions {
                friction: Some(0.3),
                ..paper
            },
        ),
        (
            "foot_shank",
            ImpactOptions {
                leg: LegModel::FootShank,
                ..paper
            },
        ),
    ]
}

fn bench<M: Measurement>(c: &mut Criterion<M>, group_name: &str) {
    let body = Body::table_1();
    let tds = varied_touchdowns(64);
    assert!(tds.iter().all(|td| evaluate(&body, td).is_ok()));
    let mut group = c.benchmark_group(group_name);

    group.bench_function("evaluate", |b| {
        let mut i = 0usize;
        b.iter(|| {
            i = (i + 1) & 63;
            evaluate(black_box(&body), black_box(&tds[i]))
        })
    });

    group.bench_function("mass_matrix", |b| {
        let mut i = 0usize;
        b.iter(|| {
            i = (i + 1) & 63;
            mass_matrix(black_box(&body), black_box(&tds[i].q))
        })
    });

    group.bench_function("impact_map_new", |b| {
        let mut i = 0usize;
        b.iter(|| {
            i = (i + 1) & 63;
            let td = black_box(&tds[i]);
            ImpactMap::new(black_box(&body), &td.q, td.strike_index)
        })
    });

    for (name, options) in variants() {
        group.bench_function(format!("variant/{name}"), |b| {
            let mut i = 0usize;
            b.iter(|| {
                i = (i + 1) & 63;
                evaluate_with(black_box(&body), black_box(&tds[i]), black_box(&options))
            })
        });
    }

    group.throughput(Throughput::Elements(1000));
    group.bench_function("evaluate_batch_1000", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for k in 0..1000 {
                let r = evaluate(black_box(&body), black_box(&tds[k & 63])).unwrap();
                sum += r.cmske_ratio;
            }
            sum
        })
    });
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

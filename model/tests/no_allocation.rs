//! No heap allocation per evaluation, checked with a counting global allocator. The counter
//! is thread-local, so allocations of the test harness on other threads do not disturb it.
//!
//! A binary of its own: the counting allocator is the global allocator of the whole process.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use footstrike_model::{
    Body, BodyParameters, Handed, ImpactMap, ImpactOptions, Landmarks, Touchdown, TouchdownError,
    constraint_jacobian, evaluate, evaluate_each_with, evaluate_fours_with, evaluate_many,
    mass_matrix,
};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// const-initialised thread-local `Cell`, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while running `f`.
fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn inputs() -> Vec<Touchdown> {
    let mut v = Vec::new();
    for i in 0..50 {
        let x = i as f64 / 50.0;
        v.push(Touchdown::new(
            [0.0, 0.0, 0.5 * x - 0.2, 0.6 * x - 0.3, 0.4 * x],
            [4.0 * x, -1.0, x, -x, 2.0 * x],
            x,
        ));
    }
    // Error paths too: they must not allocate either.
    v.push(Touchdown::new([0.0; 5], [0.0; 5], 0.5));
    v.push(Touchdown::new([0.0; 5], [0.0, -1.0, 0.0, 0.0, 0.0], 1.5));
    v.push(Touchdown::new(
        [0.0; 5],
        [0.0, f64::NAN, 0.0, 0.0, 0.0],
        0.5,
    ));
    v.push(Touchdown::new([0.0; 5], [1e200, 0.0, 0.0, 0.0, 0.0], 0.5));
    v
}

#[test]
fn evaluation_does_not_allocate() {
    let bodies = [
        Body::table_1(),
        Body::new(BodyParameters {
            j_f: 6.26e-3,
            m_b: 80.0,
            ..BodyParameters::TABLE_1
        })
        .unwrap(),
    ];
    let tds = inputs();
    let mut ok = 0;
    let mut errors = 0;
    let n = allocations_during(|| {
        for body in &bodies {
            for td in &tds {
                match evaluate(black_box(body), black_box(td)) {
                    Ok(r) => {
                        black_box(r);
                        ok += 1;
                    }
                    Err(e) => {
                        black_box(e);
                        errors += 1;
                    }
                }
                black_box(mass_matrix(body, &td.q));
                black_box(constraint_jacobian(body, &td.q, td.strike_index));
                black_box(ImpactMap::new(body, &td.q, 0.5).unwrap());
                black_box(Landmarks::new(body, &td.q));
            }
        }
    });
    assert_eq!((ok, errors), (100, 8), "the inputs exercise both paths");
    assert_eq!(n, 0, "{n} heap allocations in {} evaluations", ok + errors);
}

#[test]
fn batched_evaluation_does_not_allocate() {
    let body = Body::table_1();
    let tds = inputs();
    let mut out = vec![Err(TouchdownError::ZeroKineticEnergy); tds.len()];
    // A floor friction under which some touchdowns slide: the general map's part too.
    let options = ImpactOptions {
        friction: Some(0.05),
        ..ImpactOptions::PAPER
    };
    let (mut ok, mut slid, mut handed) = (0, 0, 0);
    let n = allocations_during(|| {
        evaluate_many(black_box(&body), black_box(&tds), &mut out);
        evaluate_each_with(
            black_box(&body),
            black_box(&options),
            tds.len(),
            |i| tds[i],
            |_, r| {
                if let Ok(v) = &r {
                    ok += 1;
                    slid += usize::from(v.slid);
                }
                let _ = black_box(r);
            },
        );
        for options in [ImpactOptions::PAPER, options] {
            evaluate_fours_with(
                black_box(&body),
                black_box(&options),
                tds.len(),
                |i| tds[i],
                |_, h| {
                    handed += match &h {
                        Handed::Four(_) => 4,
                        Handed::One(_) => 1,
                    };
                    let _ = black_box(h);
                },
            );
        }
    });
    assert_eq!(out.iter().filter(|r| r.is_ok()).count(), 50);
    assert_eq!(ok, 50);
    assert_eq!(handed, 2 * tds.len());
    assert!(slid > 0, "no touchdown slid");
    assert_eq!(
        n,
        0,
        "{n} heap allocations in {} batched evaluations",
        4 * tds.len()
    );
}

/// The counter does count: the tests above could fail.
#[test]
fn the_counter_sees_allocations() {
    let n = allocations_during(|| {
        black_box(vec![1u8; 16]);
    });
    assert!(n >= 1);
    // Formatting an error message does allocate (and is not part of an evaluation).
    let err = evaluate(&Body::table_1(), &Touchdown::new([0.0; 5], [0.0; 5], 0.5)).unwrap_err();
    assert!(
        allocations_during(|| {
            black_box(err.to_string());
        }) >= 1
    );
}

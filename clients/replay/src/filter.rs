//! A zero-lag (forward-backward) Butterworth low-pass filter, the usual smoothing of marker
//! data in biomechanics (Winter 2009, ch. 3). It is used here only for comparison: run across
//! a touchdown it pulls the impact into the frames before contact, which is why the touchdown
//! state is estimated one-sided (see [`crate::state`]).

use std::f64::consts::{PI, SQRT_2};

/// Coefficients `(b0, b1, b2, a1, a2)` of a 2nd-order Butterworth low-pass at `cutoff_hz` for
/// sampling rate `rate_hz` (bilinear transform with pre-warping).
pub fn butterworth2(cutoff_hz: f64, rate_hz: f64) -> [f64; 5] {
    let k = (PI * cutoff_hz / rate_hz).tan();
    let norm = 1.0 / (1.0 + SQRT_2 * k + k * k);
    let b0 = k * k * norm;
    [
        b0,
        2.0 * b0,
        b0,
        2.0 * (k * k - 1.0) * norm,
        (1.0 - SQRT_2 * k + k * k) * norm,
    ]
}

fn run(c: &[f64; 5], x: &mut [f64]) {
    let [b0, b1, b2, a1, a2] = *c;
    let Some(&x0) = x.first() else { return };
    // Start in the steady state of the first sample (no start-up transient for a constant).
    let (mut z1, mut z2) = ((1.0 - b0) * x0, (b2 - a2) * x0);
    for v in x.iter_mut() {
        let y = b0 * *v + z1;
        z1 = b1 * *v - a1 * y + z2;
        z2 = b2 * *v - a2 * y;
        *v = y;
    }
}

/// Forward-backward 2nd-order Butterworth (4th order, zero phase; the -3 dB point of the
/// combined filter lies below `cutoff_hz`, at about 0.8 of it). The ends are padded by odd
/// reflection over `3 rate / cutoff` samples to limit edge transients.
pub fn filtfilt(x: &[f64], cutoff_hz: f64, rate_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return x.to_vec();
    }
    let pad = ((3.0 * rate_hz / cutoff_hz).ceil() as usize).min(n - 1);
    let mut y = Vec::with_capacity(n + 2 * pad);
    y.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    y.extend_from_slice(x);
    y.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    let c = butterworth2(cutoff_hz, rate_hz);
    run(&c, &mut y);
    y.reverse();
    run(&c, &mut y);
    y.reverse();
    y[pad..pad + n].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_slow_and_stops_fast_sines_without_lag() {
        let rate = 100.0;
        let sine = |f: f64| -> Vec<f64> {
            (0..400)
                .map(|i| (2.0 * PI * f * i as f64 / rate).sin())
                .collect()
        };
        let amp = |x: &[f64]| x[100..300].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let slow = sine(1.0);
        let fs = filtfilt(&slow, 10.0, rate);
        assert!((amp(&fs) - 1.0).abs() < 0.01);
        // Zero phase: the peak stays where it was.
        let peak = |x: &[f64]| (100..300).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
        assert_eq!(peak(&fs), peak(&slow));
        assert!(amp(&filtfilt(&sine(30.0), 10.0, rate)) < 0.05);
        // At the cut-off each pass gives 1/sqrt(2): 1/2 in total.
        assert!((amp(&filtfilt(&sine(10.0), 10.0, rate)) - 0.5).abs() < 0.03);
        let c: Vec<f64> = filtfilt(&[3.0; 50], 5.0, rate);
        assert!(c.iter().all(|v| (v - 3.0).abs() < 1e-12));
    }
}

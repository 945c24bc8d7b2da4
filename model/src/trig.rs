//! Sine and cosine of one angle together: the only trigonometry of the mass matrix (eq. 2) and
//! the contact Jacobian (eq. 4).
//!
//! On Linux with glibc, [`sin_cos`] is one call of the C library's `sincos`, which computes
//! both from one argument reduction; elsewhere it is [`f64::sin_cos`]. Either way its values
//! are those of [`f64::sin`] and [`f64::cos`] bit for bit: glibc builds `sin`, `cos` and
//! `sincos` from the same routines, and `model/tests/model/trig.rs` checks the identity over
//! millions of angles (the model's range, up to `|x| = 1e6`, near multiples of `pi/2`,
//! subnormals, `-0.0`, NaN and the infinities). An optimised build already turns a pair
//! `x.sin()`, `x.cos()` into `sincos`; calling it explicitly makes every build (unoptimised
//! ones too) and every caller, the scalar [`crate::evaluate`] and the batched
//! [`crate::evaluate_each`], take the same path.

/// `(sin x, cos x)`, bit-identical to `(x.sin(), x.cos())`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    imp::sin_cos(x)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod imp {
    unsafe extern "C" {
        /// glibc's `void sincos(double x, double *sin, double *cos)` (libm, which the Rust
        /// standard library links on this target).
        fn sincos(x: f64, sin: *mut f64, cos: *mut f64);
    }

    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        let (mut s, mut c) = (0.0, 0.0);
        // SAFETY: `sincos` writes one f64 through each pointer, both valid and distinct; it
        // has no other effect (it may set errno for an infinite argument, as `sin` does).
        unsafe { sincos(x, &mut s, &mut c) };
        (s, c)
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
mod imp {
    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
}

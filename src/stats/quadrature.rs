//! Simpson's rule and the standard normal density, shared by the integrals of the
//! group-sequential boundaries and of Dunnett's critical value.

/// The standard normal density.
pub fn density(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Simpson's coefficient (1, 4, 2, 4, …, 4, 1) of point `i` of `points` (an odd number).
pub fn simpson_coefficient(i: usize, points: usize) -> f64 {
    if i == 0 || i + 1 == points {
        1.0
    } else if i % 2 == 1 {
        4.0
    } else {
        2.0
    }
}

/// ∫ f from `lo` to `hi` by Simpson's rule on `steps` (even) equal intervals.
pub fn simpson(lo: f64, hi: f64, steps: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (hi - lo) / steps as f64;
    (0..=steps)
        .map(|i| simpson_coefficient(i, steps + 1) * f(lo + i as f64 * h))
        .sum::<f64>()
        * h
        / 3.0
}

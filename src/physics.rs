//! The physics leaf: the laws a PCMOS switch obeys and the normal distribution they need
//! (docs/design.md §3). Pure functions of numbers, used by the hardware format's validation and by the
//! chip alike.
//!
//! A switch is an inverter-like gate whose output node carries Gaussian thermal noise of RMS
//! σ (volts), read against the threshold Vdd/2. It is correct with probability
//! p = Φ(Vdd / (2σ)); its switched capacitance C draws C·Vdd² per charging event.
//!
//! Φ, Φ⁻¹ and erfc are our own rather than statrs': statrs' `erfc_inv` is good to about
//! 1e-11 relative, these to about 1e-15 against 20-digit mpmath references (the test
//! `erfc_and_phi_inv_are_accurate`), which the Vdd ↔ p round trips of the format need.

use statrs::function::erf::erfc_inv;

/// Boltzmann constant, J/K (CODATA 2018, exact by SI definition).
pub const BOLTZMANN_J_PER_K: f64 = 1.380_649e-23;

/// Standard normal CDF Φ(x) = ½·erfc(−x/√2), to about 1e-15 relative, in the tails too.
pub fn phi(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Inverse standard normal CDF Φ⁻¹(p) for p in (0, 1), to about 1e-15 relative: an initial
/// guess from statrs' `erfc_inv` (good to ~1e-11 only) refined by Newton steps on the
/// smaller tail (so p close to 1 keeps its precision through 1 − p, which is exact).
pub fn phi_inv(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return if p == 0.0 {
            f64::NEG_INFINITY
        } else if p == 1.0 {
            f64::INFINITY
        } else {
            f64::NAN
        };
    }
    if p > 0.5 {
        return -phi_inv(1.0 - p);
    }
    let mut x = -std::f64::consts::SQRT_2 * erfc_inv(2.0 * p);
    for _ in 0..3 {
        let density = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
        if density == 0.0 {
            break;
        }
        let step = (phi(x) - p) / density;
        x -= step;
        if step.abs() <= 1e-17 * x.abs() {
            break;
        }
    }
    x
}

/// Complementary error function erfc(x) = 1 − erf(x) to about 1e-15 relative.
///
/// |x| < 0.75: erf by the series erf(x) = (2/√π)·e^{−x²}·Σ_n 2ⁿx^{2n+1}/(1·3···(2n+1)) (all
/// terms positive, so no cancellation); x ≥ 0.75: the continued fraction
/// erfc(x) = (e^{−x²}/√π)·1/(x + ½/(x + 1/(x + (3/2)/(x + …)))), evaluated backward from
/// a fixed depth; x < 0: erfc(x) = 2 − erfc(−x).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    let inv_sqrt_pi = 0.564_189_583_547_756_3;
    if x < 0.75 {
        let x2 = x * x;
        let (mut term, mut sum) = (x, x);
        let mut n = 0.0;
        loop {
            n += 1.0;
            term *= 2.0 * x2 / (2.0 * n + 1.0);
            sum += term;
            if term <= 1e-17 * sum {
                break;
            }
        }
        1.0 - 2.0 * inv_sqrt_pi * (-x2).exp() * sum
    } else if x > 27.3 {
        0.0 // below the smallest subnormal
    } else {
        // Depth for full precision: 120 from x = 1.5 on, 400 down to x = 0.75.
        let depth = if x >= 1.5 { 120 } else { 400 };
        let mut f = x;
        for k in (1..=depth).rev() {
            f = x + (k as f64 * 0.5) / f;
        }
        inv_sqrt_pi * (-x * x).exp() / f
    }
}

/// Probability of correctness of a switch at supply `vdd_v` with noise RMS `sigma_v`:
/// p = Φ(Vdd / (2σ)).
pub fn p_for_vdd(vdd_v: f64, sigma_v: f64) -> f64 {
    phi(vdd_v / (2.0 * sigma_v))
}

/// Supply voltage giving probability of correctness `p` at noise RMS `sigma_v`:
/// Vdd = 2σ·Φ⁻¹(p).
pub fn vdd_for_p(p: f64, sigma_v: f64) -> f64 {
    2.0 * sigma_v * phi_inv(p)
}

/// RMS voltage of amplified thermal (Johnson–Nyquist) noise: σ = G·√(4·k·T·R·Δf), V.
pub fn thermal_sigma_v(gain: f64, resistance_ohm: f64, bandwidth_hz: f64, temperature_k: f64) -> f64 {
    gain * (4.0 * BOLTZMANN_J_PER_K * temperature_k * resistance_ohm * bandwidth_hz).sqrt()
}

/// Lag-one correlation of band-limited noise of bandwidth `bandwidth_hz` sampled at
/// `clock_hz`, modelled as AR(1): ρ = exp(−2π·Δf/f_clk).
pub fn ar1_rho(bandwidth_hz: f64, clock_hz: f64) -> f64 {
    (-2.0 * std::f64::consts::PI * bandwidth_hz / clock_hz).exp()
}

/// Energy of one charging of the switched capacitance, J: C·Vdd².
pub fn switching_energy_j(capacitance_f: f64, vdd_v: f64) -> f64 {
    capacitance_f * vdd_v * vdd_v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// erfc(x) and Φ⁻¹(p) to 20 digits (mpmath, 400 digits of working precision).
    #[allow(clippy::excessive_precision)]
    const ERFC_REF: [(f64, f64); 16] = [
        (-8.0, 2.0),
        (-5.0, 1.9999999999984625402),
        (-3.0, 1.9999779095030014146),
        (-1.5, 1.9661051464753107271),
        (-0.5, 1.5204998778130465377),
        (0.0, 1.0),
        (0.3, 0.67137324054087258381),
        (1.0, 0.15729920705028513066),
        (1.9999, 0.0046798020929706083079),
        (2.0, 0.0046777349810472658379),
        (2.5, 0.00040695201744495893956),
        (3.0, 0.000022090496998585441373),
        (5.0, 1.5374597944280348502e-12),
        (10.0, 2.088487583762544757e-45),
        (20.0, 5.3958656116079009289e-176),
        (26.0, 5.6631924088561428465e-296),
    ];
    #[allow(clippy::excessive_precision)]
    const PHI_INV_REF: [(f64, f64); 10] = [
        (1e-100, -21.273453560965324295),
        (1e-20, -9.2623400897984075737),
        (1e-05, -4.2648907939228246102),
        (0.01, -2.3263478740408410931),
        (0.2, -0.84162123357291416552),
        (0.5, 0.0),
        (0.8, 0.8416212335729143638),
        (0.8413447460685429, 0.99999999999999990574),
        (0.99, 2.3263478740408407676),
        (0.999999, 4.7534243088170877657),
    ];

    #[test]
    fn erfc_and_phi_inv_are_accurate() {
        for (x, want) in ERFC_REF {
            let got = erfc(x);
            assert!(
                (got - want).abs() <= 2e-15 * want,
                "erfc({x}) = {got:e}, want {want:e}"
            );
        }
        for (p, want) in PHI_INV_REF {
            let got = phi_inv(p);
            assert!(
                (got - want).abs() <= 2e-15 * want.abs().max(1e-300),
                "Φ⁻¹({p}) = {got}, want {want}"
            );
        }
        assert_eq!(phi(0.0), 0.5);
        assert!(phi_inv(0.0) == f64::NEG_INFINITY && phi_inv(1.0) == f64::INFINITY);
        assert!(phi_inv(1.5).is_nan() && erfc(f64::NAN).is_nan());
    }
}

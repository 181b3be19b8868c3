//! Gain design and stability analysis of the virtual couplings (thesis §III.6).
//!
//! Gains come from the sampling pulsation `ωe = 2π/Te` by the rule `ωe ∈ [10 ω0, 20 ω0]`,
//! `k = m ω0²`, `b = 2 m ω0 ξ` (Eq. III-89 – III-91, Table III.4). The stability of
//! `m r² + b r + k = 0` is decided by Routh–Hurwitz (all coefficients positive: stable), and
//! `b ≥ 2√(km)` is the condition for *no overshoot*, not for stability (the thesis calls it the
//! Hurwitz criterion; it is not). What decides in practice is the spectral radius of the
//! integrator actually used, which the discrete analysis (Jury) gives for each scheme.

use std::fmt;

/// One row of Table III.4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRow {
    /// Natural pulsation ω0 = ωe / n, rad/s.
    pub omega0: f64,
    /// Stiffness `m ω0²`, N/m.
    pub stiffness: f64,
    /// Damping `2 m ω0 ξ`, N·s/m.
    pub damping: f64,
    /// Critical damping `2 √(k m)`, N·s/m (the thesis's "Hurwitz" column).
    pub critical_damping: f64,
}

/// Gains over the admissible range `ω0 = ωe/20 … ωe/10` (Table III.4), `n = 20, 19, …, 10`.
pub fn gain_table(sampling_pulsation: f64, mass: f64, xi: f64) -> Vec<GainRow> {
    (10..=20)
        .rev()
        .map(|n| {
            let omega0 = sampling_pulsation / n as f64;
            let stiffness = mass * omega0 * omega0;
            GainRow { omega0, stiffness, damping: 2.0 * mass * omega0 * xi, critical_damping: 2.0 * (stiffness * mass).sqrt() }
        })
        .collect()
}

/// The thesis's choice: the most conservative pulsation, `ω0 = ωe / 20` (Eq. III-90, III-91).
pub fn design_gains(period: f64, mass: f64, xi: f64) -> (f64, f64) {
    let omega0 = 2.0 * std::f64::consts::PI / period / 20.0;
    (mass * omega0 * omega0, 2.0 * mass * omega0 * xi)
}

/// A time-stepping scheme for `m ẍ + b ẋ + k x = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// Forward Euler on (x, v): `x⁺ = x + h v`, `v⁺ = v + h a(x, v)`.
    Explicit,
    /// The thesis's finite-difference scheme (Eq. III-94):
    /// `(2m + bh + 2kh²) x⁺ − 4m x + (2m − bh) x⁻ = 0`.
    Central,
    /// Prehensa's step: `v⁺ = v + h a(x + h v⁺, v⁺)`, `x⁺ = x + h v⁺` (linearly implicit Euler).
    Implicit,
}

impl Scheme {
    /// Parses `explicit`, `central` or `implicit`.
    pub fn parse(s: &str) -> Option<Scheme> {
        match s {
            "explicit" => Some(Scheme::Explicit),
            "central" => Some(Scheme::Central),
            "implicit" => Some(Scheme::Implicit),
            _ => None,
        }
    }
}

/// A complex number `re + i im` (a discrete pole).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pole {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Pole {
    /// Modulus.
    pub fn abs(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

impl fmt::Display for Pole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.im == 0.0 {
            write!(f, "{:.9}", self.re)
        } else {
            write!(f, "{:.9} {} {:.9}i", self.re, if self.im < 0.0 { '−' } else { '+' }, self.im.abs())
        }
    }
}

/// Everything the stability tool reports for one coupling and scheme.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityReport {
    /// Mass, kg; stiffness, N/m; damping, N·s/m; step, s.
    pub mass: f64,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N·s/m.
    pub damping: f64,
    /// Step, s.
    pub period: f64,
    /// The scheme analysed.
    pub scheme: Scheme,
    /// Continuous system stable (Routh–Hurwitz on `m r² + b r + k`: all coefficients > 0).
    pub continuous_stable: bool,
    /// No overshoot in continuous time (`b ≥ 2√(km)`, real roots).
    pub overshoot_free: bool,
    /// Damping ratio ξ = b / (2√(km)).
    pub damping_ratio: f64,
    /// Characteristic polynomial of the scheme `a2 z² + a1 z + a0` (normalised to a2 = 1).
    pub characteristic: [f64; 3],
    /// Jury's verdict on it: all poles strictly inside the unit circle.
    pub discrete_stable: bool,
    /// The two discrete poles.
    pub poles: [Pole; 2],
    /// Largest pole modulus: the factor by which the error shrinks per step.
    pub spectral_radius: f64,
}

fn quadratic_roots(a2: f64, a1: f64, a0: f64) -> [Pole; 2] {
    let disc = a1 * a1 - 4.0 * a2 * a0;
    if disc >= 0.0 {
        // Stable form of the real roots.
        let sign = if a1 >= 0.0 { 1.0 } else { -1.0 };
        let q = -0.5 * (a1 + sign * disc.sqrt());
        let (r1, r2) = if q != 0.0 { (q / a2, a0 / q) } else { (0.0, 0.0) };
        [Pole { re: r1.max(r2), im: 0.0 }, Pole { re: r1.min(r2), im: 0.0 }]
    } else {
        let re = -a1 / (2.0 * a2);
        let im = (-disc).sqrt() / (2.0 * a2);
        [Pole { re, im }, Pole { re, im: -im }]
    }
}

/// Stability of the coupling `m ẍ + b ẋ + k x = 0` discretised by `scheme` with step `h`.
pub fn analyse(mass: f64, stiffness: f64, damping: f64, period: f64, scheme: Scheme) -> StabilityReport {
    let (m, k, b, h) = (mass, stiffness, damping, period);
    // Characteristic polynomial z² − tr(A) z + det(A) of the one-step map, or of the recurrence.
    let (a2, a1, a0) = match scheme {
        Scheme::Explicit => (1.0, -(2.0 - h * b / m), 1.0 - h * b / m + h * h * k / m),
        Scheme::Central => (2.0 * m + b * h + 2.0 * k * h * h, -4.0 * m, 2.0 * m - b * h),
        Scheme::Implicit => {
            let d = m + h * b + h * h * k;
            (1.0, -(2.0 * m + h * b) / d, m / d)
        }
    };
    let (a1, a0) = (a1 / a2, a0 / a2);
    let poles = quadratic_roots(1.0, a1, a0);
    // Jury for a monic quadratic: P(1) > 0, P(−1) > 0, |a0| < 1.
    let discrete_stable = 1.0 + a1 + a0 > 0.0 && 1.0 - a1 + a0 > 0.0 && a0.abs() < 1.0;
    StabilityReport {
        mass,
        stiffness,
        damping,
        period,
        scheme,
        continuous_stable: m > 0.0 && b > 0.0 && k > 0.0,
        overshoot_free: b * b >= 4.0 * k * m,
        damping_ratio: b / (2.0 * (k * m).sqrt()),
        characteristic: [1.0, a1, a0],
        discrete_stable,
        poles,
        spectral_radius: poles[0].abs().max(poles[1].abs()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poles_are_roots_of_the_characteristic_polynomial() {
        for scheme in [Scheme::Explicit, Scheme::Central, Scheme::Implicit] {
            for (m, k, b, h) in [(1.0, 10966.0, 209.44, 3e-3), (0.01, 1e6, 1.0, 1e-3), (1.0, 1.0, 100.0, 1e-2)] {
                let r = analyse(m, k, b, h, scheme);
                for p in r.poles {
                    // |z² + a1 z + a0| at the pole.
                    let (re2, im2) = (p.re * p.re - p.im * p.im, 2.0 * p.re * p.im);
                    let val_re = re2 + r.characteristic[1] * p.re + r.characteristic[2];
                    let val_im = im2 + r.characteristic[1] * p.im;
                    assert!(val_re.hypot(val_im) < 1e-9, "{scheme:?} {m} {k} {b} {h}");
                }
            }
        }
    }

    #[test]
    fn implicit_scheme_is_stable_for_every_positive_gain_and_explicit_is_not() {
        for k in [1.0, 1e3, 1e6, 1e9, 1e12] {
            for b in [1e-3, 1.0, 1e3, 1e6] {
                for h in [1e-4, 1e-3, 1e-2] {
                    let r = analyse(1.0, k, b, h, Scheme::Implicit);
                    assert!(r.discrete_stable && r.spectral_radius < 1.0, "k {k} b {b} h {h}");
                }
            }
        }
        assert!(!analyse(1.0, 1e9, 1.0, 1e-3, Scheme::Explicit).discrete_stable);
    }
}

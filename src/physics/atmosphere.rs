//! Air density: constant, or the U.S. Standard Atmosphere 1976 (ISA) up to 86 km.
//!
//! The ISA is a piecewise model in geopotential altitude: in each layer the temperature is
//! linear, and the pressure follows from hydrostatics with the ideal-gas law. Altitudes below
//! -5 km are clamped to -5 km (the standard's lower bound); above 86 km geometric the
//! atmosphere continues isothermal at 186.946 K, which keeps the density positive and monotone
//! but is outside the standard.

/// Sea-level gravitational acceleration used by the standard, m/s^2.
const G0: f64 = 9.80665;
/// Specific gas constant of air, J/(kg K): R* / M0 = 8.31432 / 0.0289644.
const R_AIR: f64 = 8.314_32 / 0.028_964_4;
/// Effective Earth radius for geometric to geopotential conversion, m.
const EARTH_RADIUS: f64 = 6_356_766.0;

/// One ISA layer: base geopotential altitude (m), lapse rate (K/m), base temperature (K),
/// base pressure (Pa).
struct Layer {
    h_base: f64,
    lapse: f64,
    t_base: f64,
    p_base: f64,
}

/// The seven layers of ISA-1976 below 84.852 km geopotential (86 km geometric), and above
/// them an isothermal continuation at the standard's 86 km temperature (outside the standard:
/// it keeps the density positive and falling, where extrapolating the last lapse rate would
/// reach 0 K at 178 km).
const LAYERS: [Layer; 8] = [
    Layer {
        h_base: 0.0,
        lapse: -0.0065,
        t_base: 288.15,
        p_base: 101_325.0,
    },
    Layer {
        h_base: 11_000.0,
        lapse: 0.0,
        t_base: 216.65,
        p_base: 22_632.06,
    },
    Layer {
        h_base: 20_000.0,
        lapse: 0.001,
        t_base: 216.65,
        p_base: 5_474.889,
    },
    Layer {
        h_base: 32_000.0,
        lapse: 0.0028,
        t_base: 228.65,
        p_base: 868.018_7,
    },
    Layer {
        h_base: 47_000.0,
        lapse: 0.0,
        t_base: 270.65,
        p_base: 110.906_3,
    },
    Layer {
        h_base: 51_000.0,
        lapse: -0.0028,
        t_base: 270.65,
        p_base: 66.938_87,
    },
    Layer {
        h_base: 71_000.0,
        lapse: -0.002,
        t_base: 214.65,
        p_base: 3.956_420,
    },
    Layer {
        h_base: 84_852.0,
        lapse: 0.0,
        t_base: 186.946,
        p_base: 0.373_383_549_580_26,
    },
];

/// How the air density is obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Atmosphere {
    /// The same density everywhere, kg/m^3.
    Constant(f64),
    /// ISA-1976 density at each node's geometric altitude above mean sea level.
    Isa,
}

impl Atmosphere {
    /// Air density at geometric altitude `z` (m above mean sea level), kg/m^3.
    #[inline]
    pub fn density(&self, z: f64) -> f64 {
        match *self {
            Atmosphere::Constant(rho) => rho,
            Atmosphere::Isa => isa_density(z),
        }
    }

    /// True when the density does not depend on altitude (callers may skip per-node work).
    pub fn is_uniform(&self) -> bool {
        matches!(self, Atmosphere::Constant(_))
    }
}

/// Geopotential altitude (m) of geometric altitude `z` (m), clamped at the standard's -5 km.
#[inline]
fn geopotential(z: f64) -> f64 {
    let z = z.max(-5_000.0);
    EARTH_RADIUS * z / (EARTH_RADIUS + z)
}

/// Index of the layer that holds geopotential altitude `h` (m); below 0 the first.
#[inline]
fn layer_of(h: f64) -> usize {
    let mut i = 0;
    while i + 1 < LAYERS.len() && h >= LAYERS[i + 1].h_base {
        i += 1;
    }
    i
}

/// ISA-1976 temperature (K) and pressure (Pa) at geometric altitude `z` (m).
pub fn isa_temperature_pressure(z: f64) -> (f64, f64) {
    let h = geopotential(z);
    let layer = &LAYERS[layer_of(h)];
    let dh = h - layer.h_base;
    let t = layer.t_base + layer.lapse * dh;
    let p = if layer.lapse == 0.0 {
        layer.p_base * (-G0 * dh / (R_AIR * layer.t_base)).exp()
    } else {
        layer.p_base * (t / layer.t_base).powf(-G0 / (R_AIR * layer.lapse))
    };
    (t, p)
}

/// ISA-1976 air density at geometric altitude `z` (m above mean sea level), kg/m^3.
pub fn isa_density(z: f64) -> f64 {
    let (t, p) = isa_temperature_pressure(z);
    p / (R_AIR * t)
}

/// ISA-1976 densities along a chain: `rho[0]` at `z0` (m) and `rho[i]` at the altitude of node
/// i, the last component of each `stride`-long entry of `pos` (m), kg/m^3.
///
/// The same values as [`isa_density`] at every node to a few ulp: nodes in the series' layer
/// within its reach (the usual case: every node of a tether up to a kilometre or more) take
/// the density's Taylor series (15 multiply-adds, no division); anything else goes node to
/// node through [`isa_density_near`]. The series is centred on the attachment's altitude
/// rounded to [`SERIES_GRID`] and kept in `series` while that centre holds, so the values
/// depend only on the altitudes, never on what was evaluated before.
pub fn isa_densities(
    rho: &mut [f64],
    z0: f64,
    pos: &[f64],
    stride: usize,
    series: &mut DensitySeries,
) {
    let n = rho.len() - 1;
    let centre = (z0 / SERIES_GRID).round() * SERIES_GRID;
    if series.z0.to_bits() != centre.to_bits() {
        *series = DensitySeries::about(centre);
    }
    rho[0] = series.at(z0).unwrap_or_else(|| isa_density(z0));
    let z_of = |i: usize| if i == 0 { z0 } else { pos[stride * i - 1] };
    // Node by node from the density above: the series where it holds, else the step form.
    let one = |rho: &mut [f64], i: usize| {
        let z = z_of(i);
        rho[i] = match series.at(z) {
            Some(r) => r,
            None => isa_density_near(z, z_of(i - 1), rho[i - 1]),
        };
    };
    // Blocks of SERIES_LANES nodes evaluate their series side by side: the same operations
    // per node (so the same values), but independent chains that the processor overlaps,
    // where one node's 14 dependent multiply-adds would leave it waiting.
    let mut i = 1;
    while i + SERIES_LANES <= n + 1 {
        let z: [f64; SERIES_LANES] = std::array::from_fn(|j| z_of(i + j));
        match series.at_lanes(&z) {
            Some(r) => rho[i..i + SERIES_LANES].copy_from_slice(&r),
            None => (i..i + SERIES_LANES).for_each(|j| one(rho, j)),
        }
        i += SERIES_LANES;
    }
    (i..=n).for_each(|j| one(rho, j));
}

/// Nodes per block in [`isa_densities`]' series evaluation.
const SERIES_LANES: usize = 4;

/// Spacing of the altitudes (m) a [`DensitySeries`] is centred on in [`isa_densities`]: far
/// inside its reach (above a kilometre), so the attachment moving by metres keeps one series.
pub const SERIES_GRID: f64 = 64.0;

/// Degree of [`DensitySeries`].
const SERIES_DEGREE: usize = 14;

/// The ISA density as a power series in the geometric altitude difference from a centre,
/// rho(z0 + d) = rho(z0) sum_k c_k d^k, valid inside the centre's layer within `reach`.
///
/// Composed once per chain evaluation from the layer's closed form: the geopotential
/// difference a d / (1 + b d) (a = R^2 / (R + z0)^2, b = 1 / (R + z0)), then ln(rho / rho0) =
/// p ln(1 + L dh / T0) (lapse L, p = -g0 / (R_air L) - 1) or -g0 dh / (R_air T) (isothermal),
/// then its exponential, each by the usual recurrences for series with no constant term.
/// The reach keeps the first omitted term below 1e-20 relative: where the temperature is
/// linear, (1 + s)^p with s = L dh / T0 has the terms binom(p, k) s^k, so |s| <=
/// (1e-20 / |binom(p, 15)|)^(1/15), at most 0.05 (from 0.007 for the 20-32 km layer's
/// p = -35 to 0.05 for the troposphere's p = 4.26: 1.5 to 2 km); where it is constant,
/// |g0 dh / (R_air T)| <= 0.2 (0.2^15 / 15! ~ 2.5e-23; 1.3 km).
#[derive(Clone, Copy, Debug)]
pub struct DensitySeries {
    /// Density at the centre, kg/m^3.
    pub rho0: f64,
    /// Centre altitude, m (geometric).
    z0: f64,
    /// Series coefficients c_1..c_K of rho / rho0 (c_0 = 1), m^-k.
    c: [f64; SERIES_DEGREE + 1],
    /// Geometric altitudes (m) the series holds between.
    lo: f64,
    hi: f64,
}

impl Default for DensitySeries {
    /// No series yet (its centre is NaN, so the first use builds one).
    fn default() -> Self {
        DensitySeries {
            rho0: f64::NAN,
            z0: f64::NAN,
            c: [0.0; SERIES_DEGREE + 1],
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl DensitySeries {
    /// The series about geometric altitude `z0` (m).
    pub fn about(z0: f64) -> Self {
        let rho0 = isa_density(z0);
        let mut series = DensitySeries {
            rho0,
            z0,
            c: [0.0; SERIES_DEGREE + 1],
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        };
        if z0 < -5_000.0 || rho0.is_nan() || rho0 <= 0.0 {
            return series;
        }
        let h0 = geopotential(z0);
        let i = layer_of(h0);
        let layer = &LAYERS[i];
        let (r, k) = (EARTH_RADIUS + z0, SERIES_DEGREE);
        let (a, b) = (EARTH_RADIUS * EARTH_RADIUS / (r * r), 1.0 / r);
        // dh(d) = a d / (1 + b d) = sum_k a (-b)^(k-1) d^k.
        let mut dh = [0.0; SERIES_DEGREE + 1];
        dh[1] = a;
        for j in 2..=k {
            dh[j] = -b * dh[j - 1];
        }
        // x(d) = ln(rho / rho0), and the geopotential reach (m) of the series.
        let mut x = [0.0; SERIES_DEGREE + 1];
        let reach_h = if layer.lapse == 0.0 {
            let scale = -G0 / (R_AIR * layer.t_base);
            for j in 1..=k {
                x[j] = scale * dh[j];
            }
            0.2 / scale.abs()
        } else {
            let t0 = layer.t_base + layer.lapse * (h0 - layer.h_base);
            let p = -G0 / (R_AIR * layer.lapse) - 1.0;
            let s = dh.map(|d| layer.lapse * d / t0);
            // y = ln(1 + s): (1 + s) y' = s', so j y_j = j s_j - sum_{m<j} m y_m s_(j-m).
            let mut y = [0.0; SERIES_DEGREE + 1];
            for j in 1..=k {
                let mut acc = j as f64 * s[j];
                for m in 1..j {
                    acc -= m as f64 * y[m] * s[j - m];
                }
                y[j] = acc / j as f64;
            }
            for j in 1..=k {
                x[j] = p * y[j];
            }
            let mut binom: f64 = 1.0;
            for j in 0..=k {
                binom *= (p - j as f64) / (j + 1) as f64;
            }
            let s_max = (1e-20 / binom.abs()).powf(1.0 / (k + 1) as f64).min(0.05);
            s_max * t0 / layer.lapse.abs()
        };
        // E = exp(x): E' = x' E, so j E_j = sum_{m=1..j} m x_m E_(j-m); E_0 = 1.
        series.c[0] = 1.0;
        for j in 1..=k {
            let acc: f64 = (1..=j).map(|m| m as f64 * x[m] * series.c[j - m]).sum();
            series.c[j] = acc / j as f64;
        }
        // The reach in geometric altitude, inside the layer (its bases converted back,
        // z = R h / (R - h)) and above the standard's -5 km.
        let geometric = |h: f64| EARTH_RADIUS * h / (EARTH_RADIUS - h);
        // The lowest altitude the direct formula puts in this layer (the standard's base
        // pressures are continuous to 1e-7 only, so the two sides of a base differ by that).
        let lowest_in = |h: f64| {
            let mut z = geometric(h);
            while geopotential(z) < h {
                z = z.next_up();
            }
            while geopotential(z.next_down()) >= h {
                z = z.next_down();
            }
            z
        };
        let layer_lo = if i == 0 {
            -5_000.0
        } else {
            lowest_in(layer.h_base)
        };
        let layer_hi = if i + 1 < LAYERS.len() {
            lowest_in(LAYERS[i + 1].h_base)
        } else {
            f64::INFINITY
        };
        // dh = a d / (1 + b d) >= a d / 2 for |b d| < 1, so |d| <= reach_h / a keeps |dh| in
        // reach up to 1 + b d (b reach ~ 3e-4): shrink by 1 % to stay inside.
        let reach = 0.99 * reach_h / a;
        series.lo = (z0 - reach).max(layer_lo);
        series.hi = (z0 + reach).min(layer_hi);
        series
    }

    /// The density at geometric altitude `z` (m), kg/m^3, if the series holds there.
    #[inline]
    pub fn at(&self, z: f64) -> Option<f64> {
        self.at_lanes(&[z]).map(|[r]| r)
    }

    /// The densities at the geometric altitudes `z` (m), kg/m^3, if the series holds at all
    /// of them: each by the same Horner sum as [`DensitySeries::at`], the lanes side by side.
    #[inline]
    pub fn at_lanes<const L: usize>(&self, z: &[f64; L]) -> Option<[f64; L]> {
        if !z.iter().all(|&z| z >= self.lo && z < self.hi) {
            return None;
        }
        let d = z.map(|z| z - self.z0);
        let mut sum = [self.c[SERIES_DEGREE]; L];
        for c in self.c[..SERIES_DEGREE].iter().rev() {
            for (s, d) in sum.iter_mut().zip(&d) {
                *s = *s * d + c;
            }
        }
        Some(sum.map(|s| self.rho0 * s))
    }
}

/// ln(1 + u) for |u| <= 1e-3 by its series to u^6 (remainder below u^7 / 7).
#[inline]
fn ln1p_series(u: f64) -> f64 {
    u * (1.0 + u * (-0.5 + u * (1.0 / 3.0 + u * (-0.25 + u * (0.2 + u * (-1.0 / 6.0))))))
}

/// exp(x) for |x| <= 0.04 by its series: to x^6 when |x| <= 2e-3 (remainder below
/// 2e-3^7 / 7! ~ 3e-23), else to x^10 (remainder below 0.04^11 / 11! ~ 1e-23).
#[inline]
fn exp_series(x: f64) -> f64 {
    let terms = if x.abs() <= 2e-3 { 6 } else { 10 };
    let mut sum = INV_FACTORIAL[terms];
    for c in INV_FACTORIAL[..terms].iter().rev() {
        sum = sum * x + c;
    }
    sum
}

/// 1/k! for k = 0..=10, the exponential series' coefficients.
const INV_FACTORIAL: [f64; 11] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
];

/// ISA-1976 density at `z` (m) from the density `rho_near` (kg/m^3) at `z_near` (m).
///
/// Within one layer the density ratio is exact in closed form: (T / T_near)^p with
/// p = -g0 / (R L) - 1 where the temperature is linear (lapse L), exp(-g0 dh / (R T)) where it
/// is constant. For the small steps between neighbouring nodes (|L dh / T| <= 1e-3 and an
/// exponent <= 0.04) both are summed as series truncated below 1e-18 relative, which avoids a
/// power function per node; anything else (a layer boundary between the two, a long step)
/// takes the direct formula. Chained along n nodes the round-off adds up to about n ulp.
#[inline]
pub fn isa_density_near(z: f64, z_near: f64, rho_near: f64) -> f64 {
    let h_near = geopotential(z_near);
    let i = layer_of(h_near);
    let layer = &LAYERS[i];
    // dh = h(z) - h(z_near) without cancellation: R^2 (z - z_near) / ((R + z)(R + z_near)).
    let (zc, znc) = (z.max(-5_000.0), z_near.max(-5_000.0));
    let dh =
        EARTH_RADIUS * EARTH_RADIUS * (zc - znc) / ((EARTH_RADIUS + zc) * (EARTH_RADIUS + znc));
    let h = h_near + dh;
    let inside = h >= layer.h_base && (i + 1 == LAYERS.len() || h < LAYERS[i + 1].h_base);
    if !inside || rho_near.is_nan() || rho_near <= 0.0 {
        return isa_density(z);
    }
    let x = if layer.lapse == 0.0 {
        -G0 * dh / (R_AIR * layer.t_base)
    } else {
        let t_near = layer.t_base + layer.lapse * (h_near - layer.h_base);
        let u = layer.lapse * dh / t_near;
        if u.abs() > 1e-3 {
            return isa_density(z);
        }
        (-G0 / (R_AIR * layer.lapse) - 1.0) * ln1p_series(u)
    };
    if x.abs() > 0.04 {
        return isa_density(z);
    }
    rho_near * exp_series(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values from the printed U.S. Standard Atmosphere 1976 tables (geometric altitude, m;
    /// density, kg/m^3; five significant digits as printed).
    #[test]
    fn isa_matches_printed_table() {
        let table = [
            (0.0, 1.2250),
            (1_000.0, 1.1117),
            (3_000.0, 0.90925),
            (5_000.0, 0.73643),
            (11_000.0, 0.36480),
            (20_000.0, 0.088_910),
            (32_000.0, 0.013_555),
            (50_000.0, 0.001_027_0),
            (80_000.0, 1.845_8e-5),
        ];
        for (z, rho) in table {
            let got = isa_density(z);
            assert!(((got - rho) / rho).abs() < 2e-4, "z = {z}: {got} vs {rho}");
        }
    }

    /// Chained node to node, the cheap form stays within a few 1e-14 of the direct formula
    /// over 2000 nodes from 0 to 25 km (crossing two layer bases) and for single long steps.
    #[test]
    fn density_near_matches_direct_formula() {
        let mut worst: f64 = 0.0;
        let (mut z_prev, mut rho) = (0.0, isa_density(0.0));
        for k in 1..=2000 {
            let z = 12.5 * k as f64 + 0.3 * (k as f64).sin();
            rho = isa_density_near(z, z_prev, rho);
            worst = worst.max((rho / isa_density(z) - 1.0).abs());
            z_prev = z;
        }
        for (z, z_near) in [(3000.0, 2450.0), (10_990.0, 11_020.0), (86_000.0, 85_990.0)] {
            let got = isa_density_near(z, z_near, isa_density(z_near));
            worst = worst.max((got / isa_density(z) - 1.0).abs());
        }
        assert!(worst < 5e-14, "{worst:e}");
        // The chain form over the same nodes, and over a chain hanging across the tropopause.
        // The last one zig-zags across the tropopause (11 km geopotential, about 11 019 m
        // geometric) from just below it: nodes leave the attachment's layer and come back.
        for (z0, dz, wiggle) in [
            (0.0, 12.5, 0.3),
            (12_000.0, -2.0, 0.3),
            (3000.0, -5.5, 0.3),
            (11_015.0, 0.0, 9.0),
        ] {
            let n = 2000;
            let pos: Vec<f64> = (1..=n)
                .flat_map(|k| {
                    let z = z0 + dz * k as f64 + wiggle * (k as f64).sin();
                    [0.0, z]
                })
                .collect();
            let mut rho = vec![0.0; n + 1];
            isa_densities(&mut rho, z0, &pos, 2, &mut DensitySeries::default());
            assert!((rho[0] / isa_density(z0) - 1.0).abs() < 2e-15);
            for k in 1..=n {
                let err = (rho[k] / isa_density(pos[2 * k - 1]) - 1.0).abs();
                assert!(err < 5e-14, "z0 {z0}, node {k}: {err:e}");
            }
        }
    }

    /// The series about a centre matches the direct formula to a few ulp over its whole
    /// reach, in every layer (centres near bases, mid-layer and at the edges of the reach),
    /// and declines outside its layer.
    #[test]
    fn density_series_matches_direct_formula_over_its_reach() {
        let mut worst: f64 = 0.0;
        let mut shortest = f64::INFINITY;
        for z0 in [
            -4_900.0, 0.0, 3000.0, 10_990.0, 11_030.0, 15_000.0, 20_100.0, 31_000.0, 40_000.0,
            47_500.0, 50_000.0, 60_000.0, 75_000.0, 86_500.0, 120_000.0,
        ] {
            let series = DensitySeries::about(z0);
            assert_eq!(series.rho0, isa_density(z0));
            let (lo, hi) = (series.lo, series.hi);
            assert!(lo <= z0 && z0 < hi, "{z0}: [{lo}, {hi})");
            shortest = shortest.min((z0 - lo).max(hi - z0));
            for j in 0..=1000 {
                let z = lo + (hi - lo) * j as f64 / 1000.0;
                if let Some(r) = series.at(z) {
                    worst = worst.max((r / isa_density(z) - 1.0).abs());
                }
            }
            // Just outside: no answer (the caller falls back to the node-to-node form).
            assert!(series.at(lo - 1e-3).is_none() && series.at(hi + 1e-9).is_none());
        }
        // The direct formula raises a rounded temperature ratio to p (up to -35 in the 20-32
        // km layer), so it carries itself about |p| ulp: 1.1e-14 is seen there, 2e-15 elsewhere.
        assert!(worst < 3e-14, "{worst:e}");
        // Every centre reaches at least a kilometre on one side.
        assert!(shortest > 1000.0, "{shortest}");
    }

    #[test]
    fn isa_is_continuous_at_layer_bases() {
        for l in &LAYERS[1..] {
            let z = EARTH_RADIUS * l.h_base / (EARTH_RADIUS - l.h_base);
            let below = isa_density(z - 1e-6);
            let above = isa_density(z + 1e-6);
            assert!(
                ((below - above) / above).abs() < 1e-6,
                "jump at {}",
                l.h_base
            );
        }
    }
}

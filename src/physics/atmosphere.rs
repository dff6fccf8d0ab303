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
/// The same values as [`isa_density`] at every node to a few ulp times the node count: where
/// the whole chain lies in one layer (the usual case), node i follows from node i-1 by the
/// layer's exact density ratio summed as a series (see [`isa_density_near`]), with one
/// division per node for the geopotential altitude; anything else goes node by node through
/// [`isa_density_near`].
pub fn isa_densities(rho: &mut [f64], z0: f64, pos: &[f64], stride: usize) {
    let n = rho.len() - 1;
    let h0 = geopotential(z0);
    let i0 = layer_of(h0);
    let layer = &LAYERS[i0];
    let top = if i0 + 1 < LAYERS.len() {
        LAYERS[i0 + 1].h_base
    } else {
        f64::INFINITY
    };
    rho[0] = isa_density(z0);
    let (mut h_prev, mut z_prev) = (h0, z0);
    // Whether node i-1 lies in the layer too (node 0 does by construction): the layer's ratio
    // needs both ends in it.
    let mut prev_inside = true;
    let lapse = layer.lapse;
    let p = if lapse == 0.0 {
        0.0
    } else {
        -G0 / (R_AIR * lapse) - 1.0
    };
    let iso = -G0 / (R_AIR * layer.t_base);
    for i in 1..=n {
        let z = pos[stride * i - 1];
        let h = geopotential(z);
        let inside = h >= layer.h_base && h < top;
        let x = if !(inside && prev_inside) {
            None
        } else if lapse == 0.0 {
            Some(iso * (h - h_prev))
        } else {
            let u = lapse * (h - h_prev) / (layer.t_base + lapse * (h_prev - layer.h_base));
            (u.abs() <= 1e-3).then(|| p * ln1p_series(u))
        };
        rho[i] = match x {
            Some(x) if x.abs() <= 0.04 && rho[i - 1] > 0.0 => rho[i - 1] * exp_series(x),
            _ => isa_density_near(z, z_prev, rho[i - 1]),
        };
        h_prev = h;
        z_prev = z;
        prev_inside = inside;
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
            isa_densities(&mut rho, z0, &pos, 2);
            assert_eq!(rho[0], isa_density(z0));
            for k in 1..=n {
                let err = (rho[k] / isa_density(pos[2 * k - 1]) - 1.0).abs();
                assert!(err < 5e-14, "z0 {z0}, node {k}: {err:e}");
            }
        }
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

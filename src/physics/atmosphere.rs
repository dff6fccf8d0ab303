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

/// ISA-1976 temperature (K) and pressure (Pa) at geometric altitude `z` (m).
pub fn isa_temperature_pressure(z: f64) -> (f64, f64) {
    let z = z.max(-5_000.0);
    let h = EARTH_RADIUS * z / (EARTH_RADIUS + z);
    let layer = LAYERS
        .iter()
        .rev()
        .find(|l| h >= l.h_base)
        .unwrap_or(&LAYERS[0]);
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

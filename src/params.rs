//! The one table of parameters: name, dimension, default, allowed range and meaning.
//!
//! Problem-file keys, `--set NAME=VALUE`, sweep columns (`<name>_<si unit>`), JSON keys and
//! report labels all come from [`PARAMS`]. Defaults are the paper's Table 1 with the values
//! SPEC §1 fixes where the paper is silent (no dead volumes, mid-stroke start, no throttles).

use crate::units::{format_quantity, Dim};

/// Gauge pressure at which mineral oil cavitates (vapour and dissolved air come out of
/// solution), Pa: the default cavitation floor, the realistic preset's, and the level below
/// which a run with the paper's ideal liquid is outside its validity.
pub const VAPOUR_PRESSURE_PA: f64 = -0.1e6;

/// Every numeric parameter of a problem, SI. Optional ones are `None` when absent.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub pump_pressure: f64,
    pub tank_pressure: f64,
    pub spool_diameter: f64,
    pub piston_diameter: f64,
    pub rod_diameter: f64,
    pub area_a: Option<f64>,
    pub area_b: Option<f64>,
    pub stroke: f64,
    pub flow_coefficient: f64,
    pub bulk_modulus: f64,
    pub density: f64,
    pub coulomb_friction: f64,
    pub stiction_friction: f64,
    pub stribeck_velocity: f64,
    pub stribeck_exponent: f64,
    pub bristle_stiffness: f64,
    pub bristle_damping: f64,
    pub viscous_friction: f64,
    pub dead_volume_a: f64,
    pub dead_volume_b: f64,
    pub initial_position: Option<f64>,
    pub mass: f64,
    pub load_force: f64,
    pub opening: f64,
    pub response_time: f64,
    pub throttle_a: Option<f64>,
    pub throttle_b: Option<f64>,
    pub transition_pressure: f64,
    pub stop_speed: f64,
    pub pulse_on: f64,
    pub pulse_off: f64,
    pub switch_off_position: Option<f64>,
    pub end_time: Option<f64>,
    pub permissible_pressure: Option<f64>,
    pub rtol: f64,
    pub vapour_pressure: f64,
    pub air_fraction: f64,
    pub polytropic_index: f64,
    pub end_stop_stiffness: Option<f64>,
    pub end_stop_damping: f64,
    pub cushion_length: Option<f64>,
    pub cushion_area: f64,
    pub piston_leakage: f64,
    pub valve_leakage: f64,
    pub relief_pressure: Option<f64>,
    pub relief_gain: f64,
}

/// Allowed interval of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: f64,
    pub max: f64,
    pub min_inclusive: bool,
    pub max_inclusive: bool,
}

impl Bounds {
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (v > self.min || (self.min_inclusive && v == self.min))
            && (v < self.max || (self.max_inclusive && v == self.max))
    }

    /// `(0 kg, 1e+06 kg]` style text in the parameter's unit.
    pub fn describe(&self, dim: Dim) -> String {
        format!(
            "{}{}, {}{}",
            if self.min_inclusive { "[" } else { "(" },
            format_quantity(self.min, dim),
            format_quantity(self.max, dim),
            if self.max_inclusive { "]" } else { ")" }
        )
    }
}

/// One parameter's definition.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Problem-file key and `--set` name.
    pub name: &'static str,
    pub dim: Dim,
    /// Default, SI (`None`: absent by default).
    pub default: Option<f64>,
    pub bounds: Bounds,
    /// May be absent (`none`).
    pub optional: bool,
    /// Meaning, for help texts and reports.
    pub doc: &'static str,
    get: fn(&Params) -> Option<f64>,
    set: fn(&mut Params, Option<f64>),
}

impl ParamSpec {
    pub fn get(&self, p: &Params) -> Option<f64> {
        (self.get)(p)
    }

    /// Store a value without range checks (see `Problem::set_value` for the checked path).
    pub fn set_unchecked(&self, p: &mut Params, v: Option<f64>) {
        (self.set)(p, v)
    }

    /// Column / JSON key carrying the SI unit, e.g. `mass_kg`, `opening_m`.
    pub fn column(&self) -> String {
        let unit = self.dim.si_unit();
        if unit.is_empty() {
            self.name.to_string()
        } else {
            format!("{}_{}", self.name, unit_suffix(unit))
        }
    }
}

/// `m/s` → `m_s`, `m3` → `m3`, `N*s/m` → `n_s_m`: a unit as an identifier suffix.
pub fn unit_suffix(unit: &str) -> String {
    let mut out = String::new();
    for ch in unit.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

const fn b(min: f64, max: f64, min_inclusive: bool, max_inclusive: bool) -> Bounds {
    Bounds {
        min,
        max,
        min_inclusive,
        max_inclusive,
    }
}
/// `(min, max]`
const fn oc(min: f64, max: f64) -> Bounds {
    b(min, max, false, true)
}
/// `[min, max]`
const fn cc(min: f64, max: f64) -> Bounds {
    b(min, max, true, true)
}

macro_rules! num {
    ($f:ident, $dim:ident, $def:expr, $bounds:expr, $doc:expr) => {
        ParamSpec {
            name: stringify!($f),
            dim: Dim::$dim,
            default: Some($def),
            bounds: $bounds,
            optional: false,
            doc: $doc,
            get: |p| Some(p.$f),
            set: |p, v| {
                if let Some(v) = v {
                    p.$f = v
                }
            },
        }
    };
}

macro_rules! opt {
    ($f:ident, $dim:ident, $bounds:expr, $doc:expr) => {
        ParamSpec {
            name: stringify!($f),
            dim: Dim::$dim,
            default: None,
            bounds: $bounds,
            optional: true,
            doc: $doc,
            get: |p| p.$f,
            set: |p, v| p.$f = v,
        }
    };
}

/// All numeric parameters.
pub static PARAMS: &[ParamSpec] = &[
    num!(
        pump_pressure,
        Pressure,
        6.3e6,
        oc(0.0, 1e8),
        "supply pressure ps (gauge)"
    ),
    num!(
        tank_pressure,
        Pressure,
        0.0,
        cc(0.0, 1e7),
        "tank (return) pressure pr (gauge)"
    ),
    num!(
        spool_diameter,
        Length,
        0.016,
        oc(0.0, 0.2),
        "spool diameter d: port area is pi*d*|xv|"
    ),
    num!(
        piston_diameter,
        Length,
        0.040,
        oc(0.0, 2.0),
        "piston diameter D"
    ),
    num!(
        rod_diameter,
        Length,
        0.025,
        b(0.0, 2.0, true, false),
        "rod diameter dr (< D)"
    ),
    opt!(
        area_a,
        Area,
        oc(0.0, 10.0),
        "cap-end area S1, overrides pi*D^2/4"
    ),
    opt!(
        area_b,
        Area,
        oc(0.0, 10.0),
        "rod-end area S2, overrides pi*(D^2-dr^2)/4"
    ),
    num!(stroke, Length, 0.8, oc(0.0, 50.0), "stroke L"),
    num!(
        flow_coefficient,
        Dimensionless,
        0.62,
        oc(0.0, 1.0),
        "orifice flow coefficient Cd"
    ),
    num!(
        bulk_modulus,
        BulkModulus,
        1.74e9,
        oc(1e6, 1e11),
        "bulk modulus of the liquid E"
    ),
    num!(
        density,
        Density,
        880.0,
        oc(100.0, 3000.0),
        "density of the liquid rho"
    ),
    num!(
        coulomb_friction,
        Force,
        60.0,
        oc(0.0, 1e7),
        "Coulomb friction Fc (> 0)"
    ),
    num!(
        stiction_friction,
        Force,
        500.0,
        oc(0.0, 1e7),
        "stiction friction Fs (>= Fc)"
    ),
    num!(
        stribeck_velocity,
        Velocity,
        0.025,
        oc(0.0, 10.0),
        "Stribeck velocity vs"
    ),
    num!(
        stribeck_exponent,
        Dimensionless,
        1.0,
        cc(1.0, 10.0),
        "Stribeck exponent n (>= 1 keeps g smooth at v = 0)"
    ),
    num!(
        bristle_stiffness,
        Stiffness,
        1e8,
        oc(0.0, 1e12),
        "LuGre bristle stiffness sigma0"
    ),
    num!(
        bristle_damping,
        Damping,
        1000.0,
        cc(0.0, 1e8),
        "LuGre bristle damping sigma1"
    ),
    num!(
        viscous_friction,
        Damping,
        1395.0,
        cc(0.0, 1e8),
        "viscous friction sigma2"
    ),
    num!(
        dead_volume_a,
        Volume,
        0.0,
        cc(0.0, 1.0),
        "chamber 1 volume at x = 0"
    ),
    num!(
        dead_volume_b,
        Volume,
        0.0,
        cc(0.0, 1.0),
        "chamber 2 volume at x = L"
    ),
    opt!(
        initial_position,
        Length,
        oc(0.0, 50.0),
        "rod position at t = 0 (default: mid-stroke L/2)"
    ),
    num!(
        mass,
        Mass,
        37.0,
        oc(0.0, 1e6),
        "moving mass m (piston, rod and load)"
    ),
    num!(
        load_force,
        Force,
        0.0,
        cc(-1e8, 1e8),
        "external force F opposing extension"
    ),
    num!(
        opening,
        Length,
        0.32e-3,
        oc(0.0, 0.05),
        "spool opening xv (displacement when switched)"
    ),
    num!(
        response_time,
        Time,
        0.0,
        cc(0.0, 10.0),
        "spool response time t_sp (0: instantaneous)"
    ),
    opt!(
        throttle_a,
        Area,
        oc(0.0, 1.0),
        "throttle area in line A (valve - chamber 1); absent = none"
    ),
    opt!(
        throttle_b,
        Area,
        oc(0.0, 1.0),
        "throttle area in line B (valve - chamber 2); absent = none"
    ),
    num!(
        transition_pressure,
        Pressure,
        1e3,
        oc(0.0, 1e6),
        "orifice-law transition pressure dp_t"
    ),
    num!(
        stop_speed,
        Velocity,
        1e-3,
        oc(0.0, 10.0),
        "speed below which the rod counts as stopped v_stop"
    ),
    num!(
        pulse_on,
        Time,
        0.010,
        cc(0.0, 1000.0),
        "rising edge of the pulse command t_on"
    ),
    num!(
        pulse_off,
        Time,
        0.210,
        oc(0.0, 1000.0),
        "falling edge of the pulse command t_off"
    ),
    opt!(
        switch_off_position,
        Length,
        oc(0.0, 50.0),
        "rod position (from the cap end, like initial_position) at which the command is switched off; replaces pulse_off"
    ),
    opt!(
        end_time,
        Time,
        oc(0.0, 2000.0),
        "end of the run (default t_off + 0.4 s, extended until the rod stops)"
    ),
    opt!(
        permissible_pressure,
        Pressure,
        oc(0.0, 1e9),
        "permissible pressure for time_over_limit_s"
    ),
    num!(
        rtol,
        Dimensionless,
        1e-6,
        cc(1e-12, 1e-2),
        "relative tolerance of the integrator"
    ),
    num!(
        vapour_pressure,
        Pressure,
        VAPOUR_PRESSURE_PA,
        cc(-0.101325e6, 1e6),
        "cavitation floor (gauge) for cavitation = clamp | vapour"
    ),
    num!(
        air_fraction,
        Dimensionless,
        0.0,
        cc(0.0, 0.5),
        "entrained-air volume fraction at atmospheric pressure (0: constant E)"
    ),
    num!(
        polytropic_index,
        Dimensionless,
        1.4,
        cc(1.0, 2.0),
        "polytropic index of the entrained air"
    ),
    opt!(
        end_stop_stiffness,
        Stiffness,
        oc(0.0, 1e13),
        "end-stop contact stiffness at x = 0 and x = L (absent: reaching an end is an error)"
    ),
    num!(
        end_stop_damping,
        Damping,
        0.0,
        cc(0.0, 1e9),
        "end-stop contact damping"
    ),
    opt!(
        cushion_length,
        Length,
        oc(0.0, 1.0),
        "end cushion: the outlet throttles over this last part of the stroke"
    ),
    num!(
        cushion_area,
        Area,
        1e-6,
        oc(0.0, 1e-2),
        "cushion throttle area when fully engaged"
    ),
    num!(
        piston_leakage,
        Leakage,
        0.0,
        cc(0.0, 1e-6),
        "laminar internal leakage across the piston, q = k*(p1 - p2)"
    ),
    num!(
        valve_leakage,
        Leakage,
        0.0,
        cc(0.0, 1e-6),
        "laminar valve leakage P->A, A->T, P->B, B->T"
    ),
    opt!(
        relief_pressure,
        Pressure,
        oc(0.0, 1e9),
        "cracking pressure of the cross-port relief valves A->B and B->A (absent: none)"
    ),
    num!(
        relief_gain,
        FlowGain,
        3e-10,
        oc(0.0, 1e-6),
        "flow gain of the relief valves above cracking, m3/(s*Pa)"
    ),
];

/// The definition of `name`, if it is a parameter.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|s| s.name == name)
}

/// The parameter name closest to `name` (for "did you mean" hints), if any is close.
pub fn closest(name: &str, extra: &[&'static str]) -> Option<&'static str> {
    let mut best: Option<(&'static str, usize)> = None;
    for cand in PARAMS.iter().map(|s| s.name).chain(extra.iter().copied()) {
        let d = edit_distance(name, cand);
        if d <= 3.max(name.len() / 4) && best.is_none_or(|(_, bd)| d < bd) {
            best = Some((cand, d));
        }
    }
    best.map(|(n, _)| n)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

impl Default for Params {
    fn default() -> Self {
        let mut p = Params {
            pump_pressure: 0.0,
            tank_pressure: 0.0,
            spool_diameter: 0.0,
            piston_diameter: 0.0,
            rod_diameter: 0.0,
            area_a: None,
            area_b: None,
            stroke: 0.0,
            flow_coefficient: 0.0,
            bulk_modulus: 0.0,
            density: 0.0,
            coulomb_friction: 0.0,
            stiction_friction: 0.0,
            stribeck_velocity: 0.0,
            stribeck_exponent: 0.0,
            bristle_stiffness: 0.0,
            bristle_damping: 0.0,
            viscous_friction: 0.0,
            dead_volume_a: 0.0,
            dead_volume_b: 0.0,
            initial_position: None,
            mass: 0.0,
            load_force: 0.0,
            opening: 0.0,
            response_time: 0.0,
            throttle_a: None,
            throttle_b: None,
            transition_pressure: 0.0,
            stop_speed: 0.0,
            pulse_on: 0.0,
            pulse_off: 0.0,
            switch_off_position: None,
            end_time: None,
            permissible_pressure: None,
            rtol: 0.0,
            vapour_pressure: 0.0,
            air_fraction: 0.0,
            polytropic_index: 0.0,
            end_stop_stiffness: None,
            end_stop_damping: 0.0,
            cushion_length: None,
            cushion_area: 0.0,
            piston_leakage: 0.0,
            valve_leakage: 0.0,
            relief_pressure: None,
            relief_gain: 0.0,
        };
        // The table is the single source of defaults.
        for s in PARAMS {
            s.set_unchecked(&mut p, s.default);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_come_from_the_table_and_lie_in_range() {
        let p = Params::default();
        assert_eq!(p.mass, 37.0);
        assert_eq!(p.bulk_modulus, 1.74e9);
        for s in PARAMS {
            if let Some(v) = s.get(&p) {
                assert!(
                    s.bounds.contains(v),
                    "{} default {v} outside its range",
                    s.name
                );
            } else {
                assert!(s.optional, "{} has no default", s.name);
            }
        }
    }

    #[test]
    fn names_are_unique_and_setters_hit_their_own_field() {
        for (i, s) in PARAMS.iter().enumerate() {
            assert!(
                PARAMS[i + 1..].iter().all(|o| o.name != s.name),
                "duplicate {}",
                s.name
            );
            let mut p = Params::default();
            let before: Vec<_> = PARAMS.iter().map(|o| o.get(&p)).collect();
            s.set_unchecked(&mut p, Some(0.123456));
            for (o, old) in PARAMS.iter().zip(before) {
                if o.name == s.name {
                    assert_eq!(o.get(&p), Some(0.123456));
                } else {
                    assert_eq!(o.get(&p), old, "setting {} changed {}", s.name, o.name);
                }
            }
        }
    }

    #[test]
    fn hints_and_columns() {
        assert_eq!(closest("mas", &[]), Some("mass"));
        assert_eq!(closest("pump_presure", &[]), Some("pump_pressure"));
        assert_eq!(closest("zzzzzzzzzz", &[]), None);
        assert_eq!(unit_suffix("m/s"), "m_s");
    }
}

//! The one table of parameters: name, dimension, default, allowed range and meaning.
//!
//! Problem-file keys, `--set NAME=VALUE`, sweep columns (`<name>_<si unit>`), JSON keys and
//! report labels all come from [`PARAMS`]. Defaults are the paper's Table 1 with the values
//! SPEC §1 fixes where the paper is silent (no dead volumes, mid-stroke start, no throttles).
//!
//! # Messages about values
//!
//! * **Out of range** (exit 2): the value and the allowed range in one unit, the unit the larger
//!   end reads best in, the value with as many digits as it takes to differ from the end it
//!   violates: `pump_pressure: 100.0000001 MPa is out of range, allowed (0, 100 MPa]`.
//! * **Unit hints** for a bare number (a number without unit is SI): when it is out of range,
//!   or a bare pressure below 1000 (SPEC §4), or far outside the paper's range, the hint is the
//!   same number with another common unit of the dimension (`crate::units::hint_units`) that
//!   lands inside the allowed range and within `FAR_FACTOR` of the paper's range, the one
//!   nearest the parameter's reference magnitude (its default, else [`ParamSpec::typical`]) in
//!   decades: `--opening 0.32` → `did you mean 0.32mm?`, `--response-time 20` → `20ms`,
//!   `--throttle-b 20` → `20mm2`, `transition_pressure=500` → `500Pa` (not `500MPa`, out of
//!   range), `pump_pressure=63` → `63bar`. No unit fits → no hint. A list of bare numbers gets
//!   one unit for the whole list (`0.12,0.22,0.32mm`).
//! * **Notes** (stderr, exit status unchanged): a value more than `FAR_FACTOR` outside the
//!   range the paper studies ([`ParamSpec::paper_range`]: mass 17–57 kg, opening 0.12–0.52 mm,
//!   response time 0–50 ms, pump pressure 2.5–12.5 MPa, pulse edges 0–10 ms and 210–310 ms)
//!   earns a [`ParamNote`], with a unit hint
//!   when it came bare: `--mass 47g`, `--opening 0.032` (32 mm: `did you mean 0.032mm?`).

use crate::units::{
    display_unit, format_distinct, format_exact_in, format_quantity, hint_number, hint_units, Dim,
    DisplayUnit,
};

/// Gauge pressure at which mineral oil cavitates (vapour and dissolved air come out of
/// solution), Pa: the default cavitation floor, the realistic preset's, and the level below
/// which a run with the paper's ideal liquid is outside its validity.
pub const VAPOUR_PRESSURE_PA: f64 = -0.1e6;

/// Every numeric parameter of a problem, SI. Optional ones are `None` when absent.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Supply pressure ps (gauge), Pa.
    pub pump_pressure: f64,
    /// Tank (return) pressure pr (gauge), Pa.
    pub tank_pressure: f64,
    /// Spool diameter d (the port area is `pi·d·|xv|`), m.
    pub spool_diameter: f64,
    /// Piston diameter D, m.
    pub piston_diameter: f64,
    /// Rod diameter dr (< D), m.
    pub rod_diameter: f64,
    /// Cap-end area S1, overrides `pi·D²/4`, m².
    pub area_a: Option<f64>,
    /// Rod-end area S2, overrides `pi·(D² − dr²)/4`, m².
    pub area_b: Option<f64>,
    /// Stroke L, m.
    pub stroke: f64,
    /// Orifice flow coefficient Cd.
    pub flow_coefficient: f64,
    /// Bulk modulus of the liquid E, Pa.
    pub bulk_modulus: f64,
    /// Density of the liquid rho, kg/m³.
    pub density: f64,
    /// Coulomb friction Fc (> 0), N.
    pub coulomb_friction: f64,
    /// Stiction friction Fs (>= Fc), N.
    pub stiction_friction: f64,
    /// Stribeck velocity vs, m/s.
    pub stribeck_velocity: f64,
    /// Stribeck exponent n (>= 1 keeps g smooth at v = 0).
    pub stribeck_exponent: f64,
    /// LuGre bristle stiffness sigma0, N/m.
    pub bristle_stiffness: f64,
    /// LuGre bristle damping sigma1, N·s/m.
    pub bristle_damping: f64,
    /// Viscous friction sigma2, N·s/m.
    pub viscous_friction: f64,
    /// Chamber 1 volume at x = 0, m³.
    pub dead_volume_a: f64,
    /// Chamber 2 volume at x = L, m³.
    pub dead_volume_b: f64,
    /// Rod position at t = 0 from the cap end (default: mid-stroke L/2), m.
    pub initial_position: Option<f64>,
    /// Moving mass m (piston, rod and load), kg.
    pub mass: f64,
    /// External force F opposing extension, N.
    pub load_force: f64,
    /// Spool opening xv (displacement when switched), m.
    pub opening: f64,
    /// Spool response time t_sp (0: instantaneous), s.
    pub response_time: f64,
    /// Throttle area in line A (valve - chamber 1); absent = none, m².
    pub throttle_a: Option<f64>,
    /// Throttle area in line B (valve - chamber 2); absent = none, m².
    pub throttle_b: Option<f64>,
    /// Orifice-law transition pressure dp_t, Pa.
    pub transition_pressure: f64,
    /// Speed below which the rod counts as stopped v_stop, m/s.
    pub stop_speed: f64,
    /// Rising edge of the pulse command t_on, s.
    pub pulse_on: f64,
    /// Falling edge of the pulse command t_off, s.
    pub pulse_off: f64,
    /// Rod position (from the cap end, like initial_position) at which the command is switched off, the braking position; replaces pulse_off; without initial_position the run starts a quarter of the stroke before it, m.
    pub switch_off_position: Option<f64>,
    /// End of the run (default t_off + 0.4 s, extended until the rod stops), s.
    pub end_time: Option<f64>,
    /// Permissible pressure for time_over_limit_s, Pa.
    pub permissible_pressure: Option<f64>,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Cavitation floor (gauge) for cavitation = clamp or vapour, Pa.
    pub vapour_pressure: f64,
    /// Entrained-air volume fraction at atmospheric pressure (0: constant E).
    pub air_fraction: f64,
    /// Polytropic index of the entrained air.
    pub polytropic_index: f64,
    /// End-stop contact stiffness at x = 0 and x = L (absent: reaching an end is an error), N/m.
    pub end_stop_stiffness: Option<f64>,
    /// End-stop contact damping, N·s/m.
    pub end_stop_damping: f64,
    /// End cushion: the outlet throttles over this last part of the stroke, m.
    pub cushion_length: Option<f64>,
    /// Cushion throttle area when fully engaged, m².
    pub cushion_area: f64,
    /// Laminar internal leakage across the piston, `q = k·(p1 − p2)`, m³/(s·Pa).
    pub piston_leakage: f64,
    /// Laminar valve leakage P→A, A→T, P→B, B→T, m³/(s·Pa).
    pub valve_leakage: f64,
    /// Cracking pressure of the cross-port relief valves A→B and B→A (absent: none), Pa.
    pub relief_pressure: Option<f64>,
    /// Flow gain of the relief valves above cracking, m³/(s·Pa).
    pub relief_gain: f64,
    /// The pump's flow (absent: as much as the valve draws); above it the supply pressure sags and the pump sets the speed, m³/s.
    pub pump_flow: Option<f64>,
    /// Half-width of the band around the rest position that settling_time_s waits for (absent: a tenth of the positioning tolerance, 0.05 mm at 0.5 mm), m.
    pub settle_band: Option<f64>,
    /// Length of the hose or pipe from the valve to chamber 1 (port A); its oil is a dead volume of the chamber (0: none, the paper's scenario), m.
    pub line_a_length: f64,
    /// Inner diameter of line A (needed with line_a_length), m.
    pub line_a_diameter: Option<f64>,
    /// Effective bulk modulus of the oil in line A, the wall's compliance included (absent: the oil's, a rigid pipe; hoses 0.3-0.8 GPa, steel pipe about 0.9 E), Pa.
    pub line_a_modulus: Option<f64>,
    /// Length of the hose or pipe from the valve to chamber 2 (port B) (0: none), m.
    pub line_b_length: f64,
    /// Inner diameter of line B (needed with line_b_length), m.
    pub line_b_diameter: Option<f64>,
    /// Effective bulk modulus of the oil in line B, the wall's compliance included (absent: the oil's), Pa.
    pub line_b_modulus: Option<f64>,
    /// Delay from a command edge to the spool's first motion (solenoid current and force build-up; 0: the paper's valve), s.
    pub valve_dead_time: f64,
    /// Positive overlap: spool travel from the centre before a port opens; response_time is then the whole travel, overlap + opening (0: the paper's zero-overlap valve), m.
    pub valve_overlap: f64,
}

/// Allowed interval of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower bound, SI.
    pub min: f64,
    /// Upper bound, SI.
    pub max: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Whether `max` itself is allowed.
    pub max_inclusive: bool,
}

impl Bounds {
    /// Whether `v` lies within the bounds.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (v > self.min || (self.min_inclusive && v == self.min))
            && (v < self.max || (self.max_inclusive && v == self.max))
    }

    /// `(0, 100 MPa]`: the interval in the unit [`format_quantity`] picks for its larger end.
    pub fn describe(&self, dim: Dim) -> String {
        self.describe_in(self.unit(dim))
    }

    /// The unit of the larger end, in which [`Bounds::describe`] writes the interval.
    pub(crate) fn unit(&self, dim: Dim) -> DisplayUnit {
        display_unit(self.min.abs().max(self.max.abs()), dim)
    }

    /// `(0, 100 MPa]`: both ends exact in one unit, written once at the end; a zero end is a
    /// plain `0`.
    pub(crate) fn describe_in(&self, unit: DisplayUnit) -> String {
        let end = |v: f64| {
            let t = format_exact_in(v, unit);
            match t.split_once(' ') {
                Some((num, _)) => num.to_string(),
                None => t,
            }
        };
        let sym = if unit.0.is_empty() {
            String::new()
        } else {
            format!(" {}", unit.0)
        };
        format!(
            "{}{}, {}{sym}{}",
            if self.min_inclusive { "[" } else { "(" },
            end(self.min),
            end(self.max),
            if self.max_inclusive { "]" } else { ")" }
        )
    }

    /// The end of the interval that `v` (outside it) violates: the nearer one.
    fn violated_end(&self, v: f64) -> f64 {
        if v <= self.min || (v - self.min).abs() <= (v - self.max).abs() {
            self.min
        } else {
            self.max
        }
    }
}

/// How far outside the paper's range a value must lie to earn a note: one decade beyond either
/// end. Within it a value is a design variation the paper's trends still describe; beyond it
/// the value is more likely a slip of unit (a factor 1000) than a design.
pub(crate) const FAR_FACTOR: f64 = 10.0;

/// A remark about an accepted value that the user should see (stderr), not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamNote {
    /// The value is more than `FAR_FACTOR` outside the range the paper studies: its figures
    /// and the trends fitted to them do not describe it. `hint` is set when the value came as a
    /// bare number (SI) and another unit would land in the range (`0.032mm`).
    FarOutsidePaperRange {
        /// The parameter's name.
        name: &'static str,
        /// SI
        value: f64,
        /// SI, `lo ≤ hi`
        range: (f64, f64),
        /// The parameter's dimension.
        dim: Dim,
        /// The value with a unit that would lie in the paper's range, if one does.
        hint: Option<String>,
    },
}

impl ParamNote {
    /// The parameter the note is about.
    pub fn name(&self) -> &'static str {
        match self {
            Self::FarOutsidePaperRange { name, .. } => name,
        }
    }
}

impl std::fmt::Display for ParamNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::FarOutsidePaperRange {
                name,
                value,
                range: (lo, hi),
                dim,
                hint,
            } => {
                let unit = display_unit(lo.abs().max(hi.abs()), *dim);
                let num = |v: f64| {
                    let t = format_exact_in(v, unit);
                    t.split(' ').next().unwrap_or("").to_string()
                };
                write!(
                    f,
                    "{name} = {} is far outside the range the paper studies ({}–{} {}): its figures do not cover it",
                    format_quantity(*value, *dim),
                    num(*lo),
                    num(*hi),
                    unit.0
                )?;
                match hint {
                    Some(h) => write!(f, "; a bare number is SI: did you mean {h}?"),
                    None => Ok(()),
                }
            }
        }
    }
}

/// One parameter's definition.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Problem-file key and `--set` name.
    pub name: &'static str,
    /// The parameter's dimension (its unit).
    pub dim: Dim,
    /// Default, SI (`None`: absent by default).
    pub default: Option<f64>,
    /// The allowed range, SI.
    pub bounds: Bounds,
    /// May be absent (`none`).
    pub optional: bool,
    /// Meaning, for help texts and reports.
    pub doc: &'static str,
    /// The range the paper studies (SI, `lo ≤ hi`), where it has one: values far outside it get
    /// a [`ParamNote`], and unit hints must land inside its `FAR_FACTOR` band.
    pub paper_range: Option<(f64, f64)>,
    /// A typical magnitude (SI) for a parameter whose default is absent or zero: the reference
    /// unit hints aim at and range messages take their unit from.
    pub typical: Option<f64>,
    get: fn(&Params) -> Option<f64>,
    set: fn(&mut Params, Option<f64>),
}

impl ParamSpec {
    /// This parameter's value in `p` (`None` when unset).
    pub fn get(&self, p: &Params) -> Option<f64> {
        (self.get)(p)
    }

    /// Store a value without range checks (see `Problem::set_value` for the checked path).
    pub(crate) fn set_unchecked(&self, p: &mut Params, v: Option<f64>) {
        (self.set)(p, v)
    }

    /// The magnitude unit hints aim at and messages take their unit from: the default when it
    /// is set and not zero, else [`ParamSpec::typical`].
    pub fn reference(&self) -> Option<f64> {
        self.default
            .filter(|d| *d != 0.0)
            .or(self.typical)
            .map(f64::abs)
    }

    /// The unit range messages use: the one the larger end of the allowed range reads best in
    /// (MPa for the pump pressure, mm for the opening, s for the response time).
    pub(crate) fn unit(&self) -> DisplayUnit {
        self.bounds.unit(self.dim)
    }

    /// The allowed range in one unit: `(0, 100 MPa]`.
    pub fn range_text(&self) -> String {
        self.bounds.describe_in(self.unit())
    }

    /// `v` (outside the allowed range) in the parameter's unit with enough digits to differ
    /// from the end it violates: `100.0000001 MPa` against `(0, 100 MPa]`.
    pub fn violation_text(&self, v: f64) -> String {
        format_distinct(v, self.bounds.violated_end(v), self.unit())
    }

    /// Whether `v` lies within [`FAR_FACTOR`] of the paper's range (always, without one).
    pub(crate) fn plausible(&self, v: f64) -> bool {
        match self.paper_range {
            Some((lo, hi)) => v >= lo / FAR_FACTOR && v <= hi * FAR_FACTOR,
            None => true,
        }
    }

    /// The hint for a bare number `number` (SI, typed as `typed`) that is out of range or
    /// implausible: the same number with the common unit of this dimension that lands inside the
    /// allowed range and the paper's band ([`ParamSpec::plausible`]), nearest the reference
    /// magnitude (in decades). `0.32` for the opening gives `0.32mm`, `500` for the transition
    /// pressure `500Pa` (not `500MPa`, out of range). `None` when no unit does.
    pub(crate) fn unit_hint(&self, number: f64, typed: &str) -> Option<String> {
        self.hint_unit(&[number])
            .map(|sym| format!("{}{sym}", hint_number(typed, number)))
    }

    /// The unit that, written after a list of bare numbers, puts every one inside the allowed
    /// range and the paper's band, nearest the reference on average (see
    /// [`ParamSpec::unit_hint`]); `0.12,0.22,0.32` for the opening gives `mm`.
    pub(crate) fn hint_unit(&self, numbers: &[f64]) -> Option<&'static str> {
        let reference = self.reference()?;
        if numbers.is_empty() || numbers.iter().any(|x| *x == 0.0 || !x.is_finite()) {
            return None;
        }
        let decades = |factor: f64| {
            numbers
                .iter()
                .map(|x| (x.abs() * factor / reference).log10().abs())
                .sum::<f64>()
        };
        hint_units(self.dim)
            .filter(|&(_, factor)| {
                numbers.iter().all(|x| {
                    let v = crate::units::round15(x * factor);
                    self.bounds.contains(v) && self.plausible(v)
                })
            })
            .min_by(|a, b| decades(a.1).total_cmp(&decades(b.1)))
            .map(|(sym, _)| sym)
    }

    /// The note `v` earns, if any: far outside the paper's range. `bare` is the number as typed
    /// when it came without a unit (for the hint).
    pub fn note(&self, v: f64, bare: Option<(f64, &str)>) -> Option<ParamNote> {
        let range = self.paper_range?;
        if self.plausible(v) {
            return None;
        }
        Some(ParamNote::FarOutsidePaperRange {
            name: self.name,
            value: v,
            range,
            dim: self.dim,
            hint: bare.and_then(|(x, typed)| self.unit_hint(x, typed)),
        })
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
pub(crate) fn unit_suffix(unit: &str) -> String {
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

/// `Some(x)` for a given optional macro argument, `None` without.
macro_rules! none_or {
    () => {
        None
    };
    ($x:expr) => {
        Some($x)
    };
}

macro_rules! num {
    ($f:ident, $dim:ident, $def:expr, $bounds:expr, $doc:expr
     $(, paper = $paper:expr)? $(, typical = $typical:expr)?) => {
        ParamSpec {
            name: stringify!($f),
            dim: Dim::$dim,
            default: Some($def),
            bounds: $bounds,
            optional: false,
            doc: $doc,
            paper_range: none_or!($($paper)?),
            typical: none_or!($($typical)?),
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
    ($f:ident, $dim:ident, $bounds:expr, $doc:expr, typical = $typical:expr) => {
        ParamSpec {
            name: stringify!($f),
            dim: Dim::$dim,
            default: None,
            bounds: $bounds,
            optional: true,
            doc: $doc,
            paper_range: None,
            typical: Some($typical),
            get: |p| p.$f,
            set: |p, v| p.$f = v,
        }
    };
}

/// The smallest moving mass, kg (1 g): below any piston and rod (a rod with next to no inertia
/// under the stiff bristle model is no actuator, and the integrator cannot follow it).
pub(crate) const MIN_MASS_KG: f64 = 1e-3;
/// The smallest spool diameter, m (1 mm, a miniature valve's).
pub(crate) const MIN_DIAMETER_M: f64 = 1e-3;
/// The smallest spool opening, m (1 um, the clearance of a spool in its bore): a valve opened
/// less than that leaks more than it passes.
pub(crate) const MIN_OPENING_M: f64 = 1e-6;
/// The smallest flow coefficient of an orifice (laminar, viscous flow through a long passage;
/// a sharp edge has 0.6).
pub(crate) const MIN_FLOW_COEFFICIENT: f64 = 0.1;
/// The smallest throttle or cushion area, m2 (1e-4 mm2, a hole of 11 um): smaller is closed.
pub(crate) const MIN_ORIFICE_AREA_M2: f64 = 1e-10;
/// The smallest transition pressure of the orifice law, Pa: below the integrator's pressure
/// tolerance the law is the pure square root with its infinite slope, which the smoothing is
/// there to avoid (1e-300 Pa gave a non-finite Jacobian).
pub(crate) const MIN_TRANSITION_PRESSURE_PA: f64 = 1.0;

/// All numeric parameters.
pub static PARAMS: &[ParamSpec] = &[
    num!(
        pump_pressure,
        Pressure,
        6.3e6,
        oc(0.0, 1e8),
        "supply pressure ps (gauge)",
        paper = (2.5e6, 12.5e6)
    ),
    num!(
        tank_pressure,
        Pressure,
        0.0,
        cc(0.0, 1e7),
        "tank (return) pressure pr (gauge)",
        typical = 0.3e6
    ),
    num!(
        spool_diameter,
        Length,
        0.016,
        cc(MIN_DIAMETER_M, 0.2),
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
        "cap-end area S1, overrides pi*D^2/4",
        typical = 1.257e-3
    ),
    opt!(
        area_b,
        Area,
        oc(0.0, 10.0),
        "rod-end area S2, overrides pi*(D^2-dr^2)/4",
        typical = 7.65e-4
    ),
    num!(stroke, Length, 0.8, oc(0.0, 50.0), "stroke L"),
    num!(
        flow_coefficient,
        Dimensionless,
        0.62,
        cc(MIN_FLOW_COEFFICIENT, 1.0),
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
        "chamber 1 volume at x = 0",
        typical = 5e-5
    ),
    num!(
        dead_volume_b,
        Volume,
        0.0,
        cc(0.0, 1.0),
        "chamber 2 volume at x = L",
        typical = 5e-5
    ),
    opt!(
        initial_position,
        Length,
        oc(0.0, 50.0),
        "rod position at t = 0 (default: mid-stroke L/2)",
        typical = 0.4
    ),
    num!(
        mass,
        Mass,
        37.0,
        cc(MIN_MASS_KG, 1e6),
        "moving mass m (piston, rod and load)",
        paper = (17.0, 57.0)
    ),
    num!(
        load_force,
        Force,
        0.0,
        cc(-1e8, 1e8),
        "external force F opposing extension",
        typical = 1e3
    ),
    num!(
        opening,
        Length,
        0.32e-3,
        cc(MIN_OPENING_M, 0.05),
        "spool opening xv (displacement when switched)",
        paper = (0.12e-3, 0.52e-3)
    ),
    num!(
        response_time,
        Time,
        0.0,
        cc(0.0, 10.0),
        "spool response time t_sp (0: instantaneous)",
        paper = (0.0, 0.05),
        typical = 0.02
    ),
    opt!(
        throttle_a,
        Area,
        cc(MIN_ORIFICE_AREA_M2, 1.0),
        "throttle area in line A (valve - chamber 1); absent = none",
        typical = 16e-6
    ),
    opt!(
        throttle_b,
        Area,
        cc(MIN_ORIFICE_AREA_M2, 1.0),
        "throttle area in line B (valve - chamber 2); absent = none",
        typical = 16e-6
    ),
    num!(
        transition_pressure,
        Pressure,
        1e3,
        cc(MIN_TRANSITION_PRESSURE_PA, 1e6),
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
        "rising edge of the pulse command t_on",
        paper = (0.0, 0.01)
    ),
    num!(
        pulse_off,
        Time,
        0.210,
        oc(0.0, 1000.0),
        "falling edge of the pulse command t_off",
        paper = (0.21, 0.31)
    ),
    opt!(
        switch_off_position,
        Length,
        oc(0.0, 50.0),
        "rod position (from the cap end, like initial_position) at which the command is switched off, the braking position; replaces pulse_off; without initial_position the run starts a quarter of the stroke before it",
        typical = 0.6
    ),
    opt!(
        end_time,
        Time,
        oc(0.0, 2000.0),
        "end of the run (default t_off + 0.4 s, extended until the rod stops)",
        typical = 1.0
    ),
    opt!(
        permissible_pressure,
        Pressure,
        oc(0.0, 1e9),
        "permissible pressure for time_over_limit_s",
        typical = 20.63e6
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
        "entrained-air volume fraction at atmospheric pressure (0: constant E)",
        typical = 0.005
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
        "end-stop contact stiffness at x = 0 and x = L (absent: reaching an end is an error)",
        typical = 1e9
    ),
    num!(
        end_stop_damping,
        Damping,
        0.0,
        cc(0.0, 1e9),
        "end-stop contact damping",
        typical = 1e5
    ),
    opt!(
        cushion_length,
        Length,
        oc(0.0, 1.0),
        "end cushion: the outlet throttles over this last part of the stroke",
        typical = 0.02
    ),
    num!(
        cushion_area,
        Area,
        1e-6,
        cc(MIN_ORIFICE_AREA_M2, 1e-2),
        "cushion throttle area when fully engaged"
    ),
    num!(
        piston_leakage,
        Leakage,
        0.0,
        cc(0.0, 1e-6),
        "laminar internal leakage across the piston, q = k*(p1 - p2)",
        typical = 1e-12
    ),
    num!(
        valve_leakage,
        Leakage,
        0.0,
        cc(0.0, 1e-6),
        "laminar valve leakage P->A, A->T, P->B, B->T",
        typical = 1e-12
    ),
    opt!(
        relief_pressure,
        Pressure,
        oc(0.0, 1e9),
        "cracking pressure of the cross-port relief valves A->B and B->A (absent: none)",
        typical = 20e6
    ),
    num!(
        relief_gain,
        FlowGain,
        3e-10,
        oc(0.0, 1e-6),
        "flow gain of the relief valves above cracking, m3/(s*Pa)"
    ),
    opt!(
        pump_flow,
        Flow,
        oc(0.0, 1.0),
        "the pump's flow (absent: as much as the valve draws); above it the supply pressure sags and the pump sets the speed",
        typical = 1e-3
    ),
    opt!(
        settle_band,
        Length,
        oc(0.0, 1.0),
        "half-width of the band around the rest position that settling_time_s waits for (absent: a tenth of the positioning tolerance, 0.05 mm at 0.5 mm)",
        typical = 5e-5
    ),
    num!(
        line_a_length,
        Length,
        0.0,
        cc(0.0, 100.0),
        "length of the hose or pipe from the valve to chamber 1 (port A); its oil is a dead volume of the chamber (0: none, the paper's scenario)",
        typical = 2.0
    ),
    opt!(
        line_a_diameter,
        Length,
        oc(0.0, 0.5),
        "inner diameter of line A (needed with line_a_length)",
        typical = 0.0127
    ),
    opt!(
        line_a_modulus,
        BulkModulus,
        oc(1e6, 1e11),
        "effective bulk modulus of the oil in line A, the wall's compliance included (absent: the oil's, a rigid pipe; hoses 0.3-0.8 GPa, steel pipe about 0.9 E)",
        typical = 4e8
    ),
    num!(
        line_b_length,
        Length,
        0.0,
        cc(0.0, 100.0),
        "length of the hose or pipe from the valve to chamber 2 (port B) (0: none)",
        typical = 2.0
    ),
    opt!(
        line_b_diameter,
        Length,
        oc(0.0, 0.5),
        "inner diameter of line B (needed with line_b_length)",
        typical = 0.0127
    ),
    opt!(
        line_b_modulus,
        BulkModulus,
        oc(1e6, 1e11),
        "effective bulk modulus of the oil in line B, the wall's compliance included (absent: the oil's)",
        typical = 4e8
    ),
    num!(
        valve_dead_time,
        Time,
        0.0,
        cc(0.0, 1.0),
        "delay from a command edge to the spool's first motion (solenoid current and force build-up; 0: the paper's valve)",
        typical = 0.01
    ),
    num!(
        valve_overlap,
        Length,
        0.0,
        cc(0.0, 0.05),
        "positive overlap: spool travel from the centre before a port opens; response_time is then the whole travel, overlap + opening (0: the paper's zero-overlap valve)",
        typical = 1e-3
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
            pump_flow: None,
            settle_band: None,
            line_a_length: 0.0,
            line_a_diameter: None,
            line_a_modulus: None,
            line_b_length: 0.0,
            line_b_diameter: None,
            line_b_modulus: None,
            valve_dead_time: 0.0,
            valve_overlap: 0.0,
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
    fn every_parameter_has_a_reference_for_hints() {
        for s in PARAMS {
            let r = s.reference();
            assert!(r.is_some_and(|r| r > 0.0), "{} has no reference", s.name);
            assert!(
                s.bounds.contains(r.unwrap_or(0.0)) || s.name == "vapour_pressure",
                "{}",
                s.name
            );
        }
    }

    #[test]
    fn unit_hints_land_in_range_near_the_reference() {
        let hint = |name: &str, x: f64, typed: &str| spec(name).and_then(|s| s.unit_hint(x, typed));
        assert_eq!(hint("opening", 0.32, "0.32").as_deref(), Some("0.32mm"));
        assert_eq!(hint("opening", 0.032, "0.032").as_deref(), Some("0.032mm"));
        assert_eq!(hint("response_time", 20.0, "20").as_deref(), Some("20ms"));
        assert_eq!(hint("throttle_b", 20.0, "20").as_deref(), Some("20mm2"));
        assert_eq!(
            hint("transition_pressure", 500.0, "500").as_deref(),
            Some("500Pa")
        );
        assert_eq!(hint("pump_pressure", 6.3, "6.3").as_deref(), Some("6.3MPa"));
        assert_eq!(hint("pump_pressure", 63.0, "63").as_deref(), Some("63bar"));
        assert_eq!(hint("mass", 47000.0, "47000").as_deref(), Some("47000g"));
        // Nothing lands in range (or in the paper's band): no hint.
        assert_eq!(hint("load_force", 1e12, "1e12"), None);
        assert_eq!(hint("mass", 0.0, "0"), None);
        assert_eq!(hint("pump_pressure", 1e-9, "1e-9"), None);
        // An overlong number is shortened in the hint.
        let long = format!("0.32{}1", "0".repeat(40));
        let h = hint("opening", long.parse().unwrap(), &long).unwrap();
        assert!(h.len() < 20, "{h}");
        // The list form: one unit for all.
        let opening = spec("opening").unwrap();
        assert_eq!(opening.hint_unit(&[0.12, 0.22, 0.32]), Some("mm"));
        assert_eq!(opening.hint_unit(&[0.12, 120.0]), None);
    }

    #[test]
    fn out_of_range_text_differs_from_the_bound() {
        let pump = spec("pump_pressure").unwrap();
        assert_eq!(pump.range_text(), "(0, 100 MPa]");
        assert_eq!(pump.violation_text(100.0000001e6), "100.0000001 MPa");
        assert_eq!(pump.violation_text(2e8), "200 MPa");
        let mass = spec("mass").unwrap();
        assert_eq!(mass.range_text(), "[0.001, 1e6 kg]");
        assert_eq!(mass.violation_text(0.0), "0 kg");
        assert_eq!(mass.violation_text(-1e-9), "-1e-9 kg");
        assert_eq!(
            spec("vapour_pressure").unwrap().range_text(),
            "[-0.101325, 1 MPa]"
        );
        assert_eq!(spec("response_time").unwrap().range_text(), "[0, 10 s]");
        assert_eq!(spec("flow_coefficient").unwrap().range_text(), "[0.1, 1]");
        // Any value just outside any bound reads differently from that bound.
        for s in PARAMS {
            for end in [s.bounds.min, s.bounds.max] {
                for v in [end * (1.0 + 1e-12) + 1e-300, end * (1.0 - 1e-12) - 1e-300] {
                    if !s.bounds.contains(v) && v != end {
                        let bound = crate::units::format_exact_in(end, s.unit());
                        assert_ne!(s.violation_text(v), bound, "{} at {v}", s.name);
                    }
                }
            }
        }
    }

    #[test]
    fn notes_only_far_outside_the_paper() {
        let mass = spec("mass").unwrap();
        assert_eq!(mass.note(37.0, None), None);
        assert_eq!(mass.note(170.0, None), None);
        assert_eq!(mass.note(1.8, None), None);
        let n = mass.note(0.047, None).expect("47 g is far below 17 kg");
        assert_eq!(
            n.to_string(),
            "mass = 47 g is far outside the range the paper studies (17–57 kg): its figures do not cover it"
        );
        let opening = spec("opening").unwrap();
        let n = opening.note(0.032, Some((0.032, "0.032"))).unwrap();
        assert!(n.to_string().ends_with("did you mean 0.032mm?"), "{n}");
        // Without a paper range: never.
        assert_eq!(spec("stroke").unwrap().note(40.0, None), None);
    }

    #[test]
    fn hints_and_columns() {
        assert_eq!(closest("mas", &[]), Some("mass"));
        assert_eq!(closest("pump_presure", &[]), Some("pump_pressure"));
        assert_eq!(closest("zzzzzzzzzz", &[]), None);
        assert_eq!(unit_suffix("m/s"), "m_s");
    }
}

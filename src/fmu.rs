//! The actuator as an FMI 3.0 Co-Simulation FMU: its variables, `modelDescription.xml` and the
//! packed archive. The `advisor-fmu` cdylib (workspace member `fmu/`) implements the FMI C API on
//! top of [`crate::cosim::Stepper`] and reads the same table, so that value references, names
//! and the start values can never disagree between the description and the binary.
//!
//! Variables (value references fixed here, once):
//!
//! | vr | name | causality | |
//! |---|---|---|---|
//! | 0 | `time` | independent | s |
//! | 1 | `spool_command` | input, −1 … 1 | × opening, sign = direction |
//! | 2 | `external_force_n` | input | N, added to `load_force` |
//! | 10–15 | `spool_position_m`, `position_m`, `velocity_m_s`, `p1_pa`, `p2_pa`, `friction_n` | output | the trace columns |
//! | 100 + i | every numeric parameter `PARAMS[i]` | parameter | SI unit, start from the problem |
//! | 200 + j | `response_model`, `direction`, `cavitation` | parameter (enumeration) | |
//!
//! An optional parameter (`throttle_a`, `end_stop_stiffness`, …) is a Float64 whose value 0
//! means "none": every optional parameter's range excludes 0, so the encoding is unambiguous.
//! The parameters a controller may retune between steps (`TUNABLE`) are `tunable`, the others
//! `fixed`. `direction` is kept for completeness: in co-simulation the sign of `spool_command`
//! sets the direction. `pulse_on`, `pulse_off`, `end_time`, `stop_speed` and
//! `permissible_pressure` describe `advisor simulate`'s scenario and metrics; the FMU keeps them
//! (they are validated with the rest) but the importer's command and stop time replace them.
//!
//! The archive (FMI 3.0 §2.5): `modelDescription.xml`, `binaries/<platform>/advisor_fmu.<ext>`,
//! `resources/problem.toml` (the problem the instance starts from, written by
//! [`Problem::to_toml`]), `resources/problem.json` (the problem's identity: its origin,
//! fingerprint and the parameters that differ from the paper's,
//! [`crate::problem::identity`]) and `resources/pulse-command.csv` (the problem's pulse as a
//! time table of `spool_command`, the default experiment's input). The description names the
//! problem too: its `description` ends with [`ProblemIdentity::summary`]. The instantiation token is a hash of the
//! crate version and the problem file, so an instance refuses resources that do not belong to
//! its description.

use crate::numerics::foreign::ForeignError;
use crate::params::{ParamSpec, PARAMS};
use crate::problem::ResponseModel;
use crate::problem::{CavitationModel, Direction, Field, InputError, Problem, ProblemIdentity};
use crate::simulate::{TraceRow, TRACE_COLUMNS};
use std::fmt::Write as _;
use std::io::Write as _;

/// The model identifier: the shared library's stem inside the archive.
pub(crate) const MODEL_IDENTIFIER: &str = "advisor_fmu";
/// Value reference of the independent variable `time`.
pub(crate) const VR_TIME: u32 = 0;
/// Value reference of the input `spool_command`.
pub const VR_SPOOL_COMMAND: u32 = 1;
/// Value reference of the input `external_force_n`.
pub(crate) const VR_EXTERNAL_FORCE: u32 = 2;
/// Value reference of the first output; the outputs follow in trace-column order.
pub const VR_OUTPUTS: u32 = 10;
/// Value reference of `PARAMS[0]`.
pub const VR_PARAMS: u32 = 100;
/// Value reference of the first choice parameter.
pub(crate) const VR_CHOICES: u32 = 200;
/// Communication step of the default experiment, s: the braking peak is 3–4 ms wide, so a
/// coarser output sampling alone misses it by ~1 %.
pub(crate) const DEFAULT_STEP_S: f64 = 2e-5;
/// Parameters the importer may change in step mode (the next step takes them).
pub(crate) const TUNABLE: [&str; 8] = [
    "pump_pressure",
    "tank_pressure",
    "load_force",
    "opening",
    "response_time",
    "throttle_a",
    "throttle_b",
    "relief_pressure",
];
/// The output names: the trace columns without `time_s`.
pub(crate) fn output_names() -> &'static [&'static str] {
    &TRACE_COLUMNS[1..]
}

/// The value of output `k` (in `output_names` order) of a trace row.
pub fn output_value(row: &TraceRow, k: usize) -> Option<f64> {
    Some(match k {
        0 => row.spool_position_m,
        1 => row.position_m,
        2 => row.velocity_m_s,
        3 => row.p1_pa,
        4 => row.p2_pa,
        5 => row.friction_n,
        _ => return None,
    })
}

/// Unit and description of output `k`.
fn output_doc(k: usize) -> (&'static str, &'static str) {
    [
        ("m", "signed spool position x_v (> 0: supply to chamber 1)"),
        ("m", "rod position x from the retracted end"),
        ("m/s", "rod velocity v (> 0: extending)"),
        ("Pa", "cap-end chamber pressure p1 (gauge)"),
        ("Pa", "rod-end chamber pressure p2 (gauge)"),
        ("N", "LuGre friction force Fr"),
    ][k]
}

/// The enumeration parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// The spool law (`response_model`).
    ResponseModel,
    /// The stroke direction (`direction`).
    Direction,
    /// The cavitation model (`cavitation`).
    Cavitation,
}

impl Choice {
    pub(crate) const ALL: [Choice; 3] =
        [Choice::ResponseModel, Choice::Direction, Choice::Cavitation];

    /// Parameter name (problem-file key).
    pub fn name(self) -> &'static str {
        match self {
            Self::ResponseModel => "response_model",
            Self::Direction => "direction",
            Self::Cavitation => "cavitation",
        }
    }

    /// Enumeration type name in the description.
    fn type_name(self) -> &'static str {
        match self {
            Self::ResponseModel => "ResponseModel",
            Self::Direction => "Direction",
            Self::Cavitation => "Cavitation",
        }
    }

    /// Item names; item `i` has the enumeration value `i + 1`.
    pub(crate) fn items(self) -> &'static [&'static str] {
        match self {
            Self::ResponseModel => &ResponseModel::NAMES,
            Self::Direction => &Direction::NAMES,
            Self::Cavitation => &CavitationModel::NAMES,
        }
    }

    fn doc(self) -> &'static str {
        match self {
            Self::ResponseModel => "spool response law: ramp at opening/t_sp, first-order with t_sp/3, or instant",
            Self::Direction => "direction of advisor simulate's pulse; in co-simulation the sign of spool_command sets it",
            Self::Cavitation => "cavitation model: none (the paper's ideal liquid), clamp, or vapour (mass-conserving, at vapour_pressure)",
        }
    }

    /// The enumeration value of the problem's choice.
    pub fn value(self, p: &Problem) -> i64 {
        let name = match self {
            Self::ResponseModel => p.response_model.name(),
            Self::Direction => p.direction.name(),
            Self::Cavitation => p.cavitation.name(),
        };
        self.items()
            .iter()
            .position(|n| *n == name)
            .map_or(0, |i| i as i64 + 1)
    }

    /// Set the problem's choice from an enumeration value.
    pub fn set(self, p: &mut Problem, value: i64) -> Result<(), InputError> {
        let items = self.items();
        let item = usize::try_from(value - 1)
            .ok()
            .and_then(|i| items.get(i))
            .ok_or_else(|| {
                InputError::out_of_range(
                    Field::param(self.name()),
                    value.to_string(),
                    format!("1..={} ({})", items.len(), items.join(", ")),
                )
            })?;
        p.set_text(self.name(), item)
    }
}

/// What a value reference names.
#[derive(Debug, Clone, Copy)]
pub enum Variable {
    /// The independent variable `time`, s.
    Time,
    /// The input `spool_command`, −1 … 1: times the opening, its sign the direction.
    SpoolCommand,
    /// The input `external_force_n`, added to `load_force`, N.
    ExternalForce,
    /// Output `k` in `output_names` order.
    Output(usize),
    /// A numeric parameter.
    Param(&'static ParamSpec),
    /// An enumeration parameter.
    Choice(Choice),
}

impl Variable {
    /// The variable of a value reference, if any.
    pub fn of(vr: u32) -> Option<Self> {
        let k = |base: u32| (vr - base) as usize;
        match vr {
            VR_TIME => Some(Self::Time),
            VR_SPOOL_COMMAND => Some(Self::SpoolCommand),
            VR_EXTERNAL_FORCE => Some(Self::ExternalForce),
            v if (VR_OUTPUTS..VR_OUTPUTS + output_names().len() as u32).contains(&v) => {
                Some(Self::Output(k(VR_OUTPUTS)))
            }
            v if (VR_PARAMS..VR_PARAMS + PARAMS.len() as u32).contains(&v) => {
                Some(Self::Param(&PARAMS[k(VR_PARAMS)]))
            }
            v if (VR_CHOICES..VR_CHOICES + Choice::ALL.len() as u32).contains(&v) => {
                Some(Self::Choice(Choice::ALL[k(VR_CHOICES)]))
            }
            _ => None,
        }
    }

    /// A parameter's value as the FMU exposes it: SI, 0 for an absent optional one.
    pub fn param_value(spec: &ParamSpec, p: &Problem) -> f64 {
        spec.get(&p.params).unwrap_or(0.0)
    }

    /// Set a parameter from its FMU value (0 clears an optional one), checked against its range.
    pub fn set_param(spec: &ParamSpec, p: &mut Problem, value: f64) -> Result<(), InputError> {
        let v = (!(spec.optional && value == 0.0)).then_some(value);
        p.set_value(spec.name, v)
    }

    /// May the importer change it in step mode?
    pub fn tunable(spec: &ParamSpec) -> bool {
        TUNABLE.contains(&spec.name)
    }
}

/// 64-bit FNV-1a: a stable hash for the instantiation token (not for security).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The instantiation token for a problem file: a GUID-shaped hash of the crate version and the
/// file's text.
pub fn instantiation_token(problem_toml: &str) -> String {
    let a = fnv1a(format!("advisor {} ", env!("CARGO_PKG_VERSION")).as_bytes());
    let h = fnv1a(problem_toml.as_bytes()) ^ a.rotate_left(17);
    let g = fnv1a(&h.to_le_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h >> 32,
        (h >> 16) & 0xffff,
        h & 0xffff,
        g >> 48,
        g & 0xffff_ffff_ffff
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// SI unit → FMI base-unit exponents (kg, m, s).
fn base_unit(unit: &str) -> (i32, i32, i32) {
    match unit {
        "kg" => (1, 0, 0),
        "m" => (0, 1, 0),
        "m2" => (0, 2, 0),
        "m3" => (0, 3, 0),
        "s" => (0, 0, 1),
        "Pa" => (1, -1, -2),
        "N" => (1, 1, -2),
        "m/s" => (0, 1, -1),
        "kg/m3" => (1, -3, 0),
        "N/m" => (1, 0, -2),
        "N*s/m" => (1, 0, -1),
        "m3/(s*Pa)" => (-1, 4, 1),
        _ => (0, 0, 0),
    }
}

/// Display units offered next to an SI unit: (name, factor from SI).
fn display_units(unit: &str) -> &'static [(&'static str, f64)] {
    match unit {
        "Pa" => &[("MPa", 1e-6), ("bar", 1e-5)],
        "m" => &[("mm", 1e3)],
        "m2" => &[("mm2", 1e6)],
        "m3" => &[("l", 1e3)],
        "s" => &[("ms", 1e3)],
        "m/s" => &[("mm/s", 1e3)],
        _ => &[],
    }
}

/// Shortest text that reads back to the same f64.
fn num(x: f64) -> String {
    format!("{x:e}")
}

/// Every SI unit a variable of the FMU carries.
fn units_used() -> Vec<&'static str> {
    let mut units: Vec<&'static str> = vec!["s", "N"];
    units.extend((0..output_names().len()).map(|k| output_doc(k).0));
    units.extend(PARAMS.iter().map(|s| s.dim.si_unit()));
    let mut seen = Vec::new();
    for u in units {
        if !u.is_empty() && !seen.contains(&u) {
            seen.push(u);
        }
    }
    seen
}

/// `modelDescription.xml` for a problem read from `origin`: every variable with its unit,
/// description and (for parameters and inputs) start value; the default experiment is the
/// problem's pulse run at a [`DEFAULT_STEP_S`] communication step; the description names the
/// problem.
pub(crate) fn model_description(problem: &Problem, origin: &str) -> String {
    let token = instantiation_token(&problem.to_toml());
    let identity = problem.identity(origin);
    let p = &problem.params;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="advisor actuator" instantiationToken="{token}" description="{}" generationTool="advisor {}" version="{}" variableNamingConvention="flat">"#,
        escape(&format!("Hydraulic actuator with discrete control: a 4/3 zero-overlap spool valve (the command spool_command, -1..1 of the opening, drives the spool through its response law) and an asymmetric cylinder with LuGre friction; the model of SPEC.md / Zhang et al. Co-Simulation: advisor's stiff integrator inside, inputs held over each communication step. {}.", identity.summary())),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="false" canBeInstantiatedOnlyOncePerProcess="false" hasEventMode="false" providesIntermediateUpdate="false"/>"#
    );
    unit_definitions(&mut x);
    type_definitions(&mut x);
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" tolerance="{}" stepSize="{}"/>"#,
        num(problem.end_time()),
        num(p.rtol),
        num(DEFAULT_STEP_S)
    );
    model_variables(&mut x, problem);
    model_structure(&mut x);
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `<UnitDefinitions>`: every unit the variables use, with its SI base exponents and the
/// display units an importer may offer.
fn unit_definitions(x: &mut String) {
    let _ = writeln!(x, "  <UnitDefinitions>");
    for u in units_used() {
        let (kg, m, s) = base_unit(u);
        let mut base = String::new();
        for (name, e) in [("kg", kg), ("m", m), ("s", s)] {
            if e != 0 {
                let _ = write!(base, r#" {name}="{e}""#);
            }
        }
        let _ = write!(x, r#"    <Unit name="{}"><BaseUnit{base}/>"#, escape(u));
        for (name, factor) in display_units(u) {
            let _ = write!(
                x,
                r#"<DisplayUnit name="{name}" factor="{}"/>"#,
                num(*factor)
            );
        }
        let _ = writeln!(x, "</Unit>");
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
}

/// `<TypeDefinitions>`: one enumeration type per choice parameter.
fn type_definitions(x: &mut String) {
    let _ = writeln!(x, "  <TypeDefinitions>");
    for c in Choice::ALL {
        let _ = write!(x, r#"    <EnumerationType name="{}">"#, c.type_name());
        for (i, item) in c.items().iter().enumerate() {
            let _ = write!(x, r#"<Item name="{item}" value="{}"/>"#, i + 1);
        }
        let _ = writeln!(x, "</EnumerationType>");
    }
    let _ = writeln!(x, "  </TypeDefinitions>");
}

/// `<ModelVariables>`: time, the two inputs, the outputs, every numeric parameter (tunable or
/// fixed, with its allowed range) and the choices.
fn model_variables(x: &mut String, problem: &Problem) {
    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(
        x,
        r#"    <Float64 name="time" valueReference="{VR_TIME}" causality="independent" variability="continuous" unit="s" description="simulation time"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Float64 name="spool_command" valueReference="{VR_SPOOL_COMMAND}" causality="input" variability="continuous" start="0" min="-1" max="1" description="{}"/>"#,
        escape("normalised valve command: the spool's target is spool_command x opening (> 0 extends, < 0 retracts, 0 closes); held over each communication step")
    );
    let _ = writeln!(
        x,
        r#"    <Float64 name="external_force_n" valueReference="{VR_EXTERNAL_FORCE}" causality="input" variability="continuous" start="0" unit="N" description="external force on the rod, added to load_force (positive opposes extension)"/>"#
    );
    for (k, name) in output_names().iter().enumerate() {
        let (unit, doc) = output_doc(k);
        let _ = writeln!(
            x,
            r#"    <Float64 name="{name}" valueReference="{}" causality="output" variability="continuous" initial="calculated" unit="{}" description="{}"/>"#,
            VR_OUTPUTS + k as u32,
            escape(unit),
            escape(doc)
        );
    }
    for (i, s) in PARAMS.iter().enumerate() {
        let unit = s.dim.si_unit();
        let unit_attr = if unit.is_empty() {
            String::new()
        } else {
            format!(r#" unit="{}""#, escape(unit))
        };
        let mut doc = s.doc.to_string();
        if s.optional {
            doc.push_str("; 0 = none");
        }
        let variability = if Variable::tunable(s) {
            "tunable"
        } else {
            "fixed"
        };
        let min = if s.optional { 0.0 } else { s.bounds.min };
        let _ = writeln!(
            x,
            r#"    <Float64 name="{}" valueReference="{}" causality="parameter" variability="{variability}" start="{}" min="{}" max="{}"{unit_attr} description="{}"/>"#,
            s.name,
            VR_PARAMS + i as u32,
            num(Variable::param_value(s, problem)),
            num(min),
            num(s.bounds.max),
            escape(&doc)
        );
    }
    for (j, c) in Choice::ALL.iter().enumerate() {
        let _ = writeln!(
            x,
            r#"    <Enumeration name="{}" valueReference="{}" declaredType="{}" causality="parameter" variability="fixed" start="{}" description="{}"/>"#,
            c.name(),
            VR_CHOICES + j as u32,
            c.type_name(),
            c.value(problem),
            escape(c.doc())
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
}

/// `<ModelStructure>`: the outputs, all initial unknowns.
fn model_structure(x: &mut String) {
    let _ = writeln!(x, "  <ModelStructure>");
    for k in 0..output_names().len() {
        let _ = writeln!(
            x,
            r#"    <Output valueReference="{}"/>"#,
            VR_OUTPUTS + k as u32
        );
    }
    for k in 0..output_names().len() {
        let _ = writeln!(
            x,
            r#"    <InitialUnknown valueReference="{}"/>"#,
            VR_OUTPUTS + k as u32
        );
    }
    let _ = writeln!(x, "  </ModelStructure>");
}

/// The problem's pulse as a time table of `spool_command` (CSV `time,spool_command`, a step
/// written as two rows at the same time), for importers that read input tables.
pub(crate) fn pulse_command_csv(problem: &Problem) -> String {
    let p = &problem.params;
    let u = problem.spool_amplitude().signum();
    let rows = [
        (0.0, 0.0),
        (p.pulse_on, 0.0),
        (p.pulse_on, u),
        (p.pulse_off, u),
        (p.pulse_off, 0.0),
        (problem.end_time(), 0.0),
    ];
    #[derive(serde::Serialize)]
    struct Row {
        time: String,
        spool_command: String,
    }
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    for (t, v) in rows {
        // Writing to memory cannot fail.
        let _ = w.serialize(Row {
            time: num(t),
            spool_command: format!("{v}"),
        });
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// FMI 3.0 platform tuple of the machine this library was built for (`x86_64-linux`, …) and the
/// shared-library extension there.
pub fn host_platform() -> (String, &'static str) {
    let (os, ext) = match std::env::consts::OS {
        "macos" => ("darwin", "dylib"),
        "windows" => ("windows", "dll"),
        other => (other, "so"),
    };
    (format!("{}-{os}", std::env::consts::ARCH), ext)
}

/// File name of the FMU's shared library as cargo builds it on this platform
/// (`libadvisor_fmu.so`, `advisor_fmu.dll`, `libadvisor_fmu.dylib`).
pub fn built_library_name() -> String {
    let (_, ext) = host_platform();
    let prefix = if ext == "dll" { "" } else { "lib" };
    format!("{prefix}{MODEL_IDENTIFIER}.{ext}")
}

/// Why an archive could not be written.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FmuError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// The zip writer failed; its error is kept as the source.
    #[error("writing the FMU archive: {0}")]
    Zip(#[source] ForeignError),
}

/// Why an FMU instance could not load its resources.
#[derive(Debug, thiserror::Error)]
pub enum ResourceError {
    /// The importer gave no resource path: this FMU needs its resources.
    #[error("no resource path: this FMU needs its resources (resources/problem.toml)")]
    NoResources,
    /// `resources/problem.toml` could not be read (or is too large, or not text).
    #[error(transparent)]
    Read(#[from] crate::limits::ReadError),
    /// The description's token and the resource file do not belong together.
    #[error("instantiation token {given} does not match resources/problem.toml ({expected}): the FMU's files do not belong together")]
    Token {
        /// The token in the model description.
        given: String,
        /// The token of the resource file.
        expected: String,
    },
    /// The resource file is not a valid problem.
    #[error(transparent)]
    Problem(#[from] InputError),
}

/// The identity file of the archive's resources (`resources/problem.json`).
pub(crate) fn identity_json(identity: &ProblemIdentity) -> String {
    format!("{:#}\n", serde_json::to_value(identity).unwrap_or_default())
}

/// The FMU archive for `problem` (read from `origin`) with `library` (the `advisor-fmu` shared
/// library built for `platform`, e.g. `x86_64-linux` with extension `so`).
pub(crate) fn package(
    problem: &Problem,
    origin: &str,
    library: &[u8],
    platform: &str,
    extension: &str,
) -> Result<Vec<u8>, FmuError> {
    problem.validate()?;
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let (xml, toml, csv) = (
        model_description(problem, origin),
        problem.to_toml(),
        pulse_command_csv(problem),
    );
    let identity = identity_json(&problem.identity(origin));
    let files: [(String, &[u8]); 5] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (
            format!("binaries/{platform}/{MODEL_IDENTIFIER}.{extension}"),
            library,
        ),
        ("resources/problem.toml".into(), toml.as_bytes()),
        ("resources/problem.json".into(), identity.as_bytes()),
        ("resources/pulse-command.csv".into(), csv.as_bytes()),
    ];
    for (name, bytes) in files {
        w.start_file(name, opts).map_err(zip_err)?;
        w.write_all(bytes).map_err(zip_err)?;
    }
    Ok(w.finish().map_err(zip_err)?.into_inner())
}

/// A failure of the zip writer (its own error or the buffer's), kept as the source.
fn zip_err(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> FmuError {
    FmuError::Zip(ForeignError::new("zip", e))
}

/// The resource file an instance starts from, checked against the token of its description.
pub fn load_resources(problem_toml: &str, token: &str) -> Result<Problem, ResourceError> {
    let expected = instantiation_token(problem_toml);
    if expected != token {
        return Err(ResourceError::Token {
            given: token.to_string(),
            expected,
        });
    }
    Ok(Problem::from_toml(problem_toml, "resources/problem.toml")?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn value_references_name_every_variable_once() {
        let mut names = Vec::new();
        for vr in 0..300 {
            let Some(v) = Variable::of(vr) else { continue };
            let name = match v {
                Variable::Time => "time".to_string(),
                Variable::SpoolCommand => "spool_command".into(),
                Variable::ExternalForce => "external_force_n".into(),
                Variable::Output(k) => output_names()[k].into(),
                Variable::Param(s) => s.name.into(),
                Variable::Choice(c) => c.name().into(),
            };
            assert!(!names.contains(&name), "{name} twice");
            let xml = model_description(&Problem::default(), "paper.toml");
            assert!(
                xml.contains(&format!(r#"name="{name}" valueReference="{vr}""#)),
                "{name} = {vr} not in the description"
            );
            names.push(name);
        }
        assert_eq!(names.len(), 3 + 6 + PARAMS.len() + 3);
        for out in [
            "position_m",
            "velocity_m_s",
            "p1_pa",
            "p2_pa",
            "spool_position_m",
            "friction_n",
        ] {
            assert!(names.iter().any(|n| n == out), "{out}");
        }
    }

    #[test]
    fn start_values_and_choices_come_from_the_problem() {
        let mut p = Problem::default();
        p.set_text("mass", "47kg").unwrap();
        p.set_text("throttle_a", "10mm2").unwrap();
        p.set_text("response_model", "first-order").unwrap();
        let xml = model_description(&p, "test.toml");
        assert!(xml.contains(r#"name="mass" valueReference="121" causality="parameter" variability="fixed" start="4.7e1""#), "{xml}");
        assert!(xml.contains(r#"name="throttle_a" valueReference="125" causality="parameter" variability="tunable" start="1e-5""#));
        assert!(xml.contains(r#"name="throttle_b" valueReference="126" causality="parameter" variability="tunable" start="0e0""#));
        assert!(xml.contains(r#"name="response_model" valueReference="200" declaredType="ResponseModel" causality="parameter" variability="fixed" start="2""#));
        assert!(xml.contains(r#"<Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/>"#));
        assert!(xml.contains(r#"stopTime="6.1e-1""#) && xml.contains(r#"stepSize="2e-5""#));
        // Enumeration values read back.
        let mut q = Problem::default();
        Choice::ResponseModel.set(&mut q, 2).unwrap();
        assert_eq!(q.response_model, ResponseModel::FirstOrder);
        let e = Choice::Cavitation.set(&mut q, 4).unwrap_err().to_string();
        assert!(
            e.contains("cavitation") && e.contains("none, clamp, vapour"),
            "{e}"
        );
        // 0 clears an optional parameter, and is refused for a required one.
        let s = crate::params::spec("throttle_a").unwrap();
        Variable::set_param(s, &mut q, 0.0).unwrap();
        assert_eq!(q.params.throttle_a, None);
        let m = crate::params::spec("mass").unwrap();
        assert!(Variable::set_param(m, &mut q, 0.0)
            .unwrap_err()
            .to_string()
            .contains("mass"));
    }

    #[test]
    fn the_archive_holds_description_binary_and_resources_that_belong_together() {
        let mut p = Problem::default();
        p.set_text("mass", "57kg").unwrap();
        let bytes = package(&p, "test.toml", b"\x7fELF not really", "x86_64-linux", "so").unwrap();
        let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        let mut read = |name: &str| {
            let mut s = Vec::new();
            z.by_name(name).unwrap().read_to_end(&mut s).unwrap();
            s
        };
        assert_eq!(
            read("binaries/x86_64-linux/advisor_fmu.so"),
            b"\x7fELF not really"
        );
        let xml = String::from_utf8(read("modelDescription.xml")).unwrap();
        let toml = String::from_utf8(read("resources/problem.toml")).unwrap();
        let token = xml
            .split("instantiationToken=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(load_resources(&toml, token).unwrap(), p);
        let other = instantiation_token(&Problem::default().to_toml());
        let e = load_resources(&toml, &other).unwrap_err();
        assert!(matches!(e, ResourceError::Token { .. }), "{e:?}");
        assert!(e.to_string().contains("do not belong"), "{e}");
        let csv = String::from_utf8(read("resources/pulse-command.csv")).unwrap();
        assert_eq!(csv.lines().nth(4), Some("2.1e-1,1"));
    }
}

//! modelDescription.xml, generated from the variable table.
//!
//! The GUID is a hash of the generated text (with a placeholder where the GUID goes), so any
//! change to the interface changes the GUID, and the binary, which computes the same hash at
//! fmi2Instantiate, refuses a description that does not belong to it. The packaged copy also
//! carries `generationDateAndTime` (the commit time, so the build is reproducible); that one
//! attribute is left out of the hashed text and of the checked-in copy, so the GUID changes with
//! the interface, not with every commit, and serialized FMU states stay valid across commits
//! that do not change the interface.

use quick_xml::Writer;
use std::io;

use crate::variables::{
    Causality, DISPLAY_UNITS, Initial, Type, VARIABLES, Variability, Variable, display_unit,
    start_value,
};

/// `modelIdentifier`: the shared library's base name.
pub const MODEL_IDENTIFIER: &str = "tether";
/// `modelName`.
pub const MODEL_NAME: &str = "Tether";
/// `author`.
pub const AUTHOR: &str = "The Tether developers";
/// `copyright`.
pub const COPYRIGHT: &str = "Copyright (c) 2026 The Tether developers";
/// `license`: the crate's SPDX expression (the text is in the FMU's documentation/licenses).
pub const LICENSE: &str = env!("CARGO_PKG_LICENSE");
/// `version`: the crate's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// `generationTool`.
pub const GENERATION_TOOL: &str = concat!(
    "tether ",
    env!("CARGO_PKG_VERSION"),
    " (src/model_description.rs)"
);

/// Co-simulation capability flags, as declared in the XML and honoured by the binary.
pub mod capabilities {
    /// Any positive communication step is accepted.
    pub const VARIABLE_STEP_SIZE: bool = true;
    /// fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate work.
    pub const GET_SET_STATE: bool = true;
    /// FMU states can be serialized (versioned, checksummed, bound to the GUID).
    pub const SERIALIZE_STATE: bool = true;
    /// fmi2SetRealInputDerivatives is used: jerk and snap of the attachment, wind rate.
    pub const INTERPOLATE_INPUTS: bool = true;
    /// Highest order for fmi2GetRealOutputDerivatives.
    pub const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 1;
    /// fmi2GetDirectionalDerivative works (outputs with respect to inputs).
    pub const DIRECTIONAL_DERIVATIVE: bool = true;
}

/// The log categories the FMU understands, with descriptions.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "life cycle and solver events"),
    ("logStatusWarning", "messages with status fmi2Warning"),
    ("logStatusDiscard", "messages with status fmi2Discard"),
    ("logStatusError", "messages with status fmi2Error"),
    ("logStatusFatal", "messages with status fmi2Fatal"),
    ("logAll", "all messages"),
];

/// Default experiment: the paper's hover scene.
pub const DEFAULT_STOP_TIME: f64 = 600.0;
/// Default communication step, s: small enough that the piecewise-quadratic attachment
/// motion of the hover scene excites the chain's fast modes by less than 1e-4 of the tension.
pub const DEFAULT_STEP_SIZE: f64 = 0.02;

/// Units used by the table, with their SI base-unit exponents (kg, m, s).
const UNITS: &[(&str, i32, i32, i32)] = &[
    ("kg", 1, 0, 0),
    ("kg/m", 1, -1, 0),
    ("kg/m3", 1, -3, 0),
    ("m", 0, 1, 0),
    ("m/s", 0, 1, -1),
    ("m/s2", 0, 1, -2),
    ("m2", 0, 2, 0),
    ("N", 1, 1, -2),
    ("N.s", 1, 1, -1),
];

const GUID_PLACEHOLDER: &str = "{00000000-0000-0000-0000-000000000000}";

/// A variable's description, with the meaning of each code of a choice parameter appended.
fn described(v: &Variable) -> String {
    if v.choices.is_empty() {
        return v.description.to_string();
    }
    let codes: Vec<String> = v
        .choices
        .iter()
        .map(|(name, code, meaning)| format!("{code} = {name}: {meaning}"))
        .collect();
    format!("{}; {}", v.description, codes.join("; "))
}

fn b(x: bool) -> &'static str {
    if x { "true" } else { "false" }
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn write_variable(w: &mut Writer<Vec<u8>>, v: &Variable) -> io::Result<()> {
    let vr = (v.vr as u32).to_string();
    let mut el = w
        .create_element("ScalarVariable")
        .with_attribute(("name", v.name))
        .with_attribute(("valueReference", vr.as_str()))
        .with_attribute(("description", described(v).as_str()))
        .with_attribute(("causality", causality(v.causality)))
        .with_attribute(("variability", variability(v.variability)));
    if let Some(i) = v.initial {
        el = el.with_attribute((
            "initial",
            if i == Initial::Exact {
                "exact"
            } else {
                "calculated"
            },
        ));
    }
    el.write_inner_content(|w| {
        let tag = match v.ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
        };
        let mut t = w.create_element(tag);
        if let Some(u) = v.unit {
            t = t.with_attribute(("unit", u));
        }
        if let Some(d) = display_unit(v.vr) {
            t = t.with_attribute(("displayUnit", d));
        }
        let (min, max) = (
            v.min.map(|x| fmt_number(v.ty, x)),
            v.max.map(|x| fmt_number(v.ty, x)),
        );
        if let Some(m) = &min {
            t = t.with_attribute(("min", m.as_str()));
        }
        if let Some(m) = &max {
            t = t.with_attribute(("max", m.as_str()));
        }
        let start = start_value(v.vr);
        if let Some(s) = &start {
            t = t.with_attribute(("start", s.as_str()));
        }
        t.write_empty()?;
        Ok(())
    })?;
    Ok(())
}

fn fmt_number(ty: Type, x: f64) -> String {
    match ty {
        Type::Real => crate::variables::format_real(x),
        _ => format!("{}", x as i64),
    }
}

fn write_unknowns(w: &mut Writer<Vec<u8>>, list: &[&Variable], with_deps: bool) -> io::Result<()> {
    for v in list {
        let index = (v.vr as usize + 1).to_string();
        let mut el = w
            .create_element("Unknown")
            .with_attribute(("index", index.as_str()));
        // Ascending indices, as importers list them.
        let mut indices: Vec<usize> = v.depends_on.iter().map(|d| *d as usize + 1).collect();
        indices.sort_unstable();
        let deps: Vec<String> = indices.iter().map(|i| i.to_string()).collect();
        let kinds: Vec<&str> = v.depends_on.iter().map(|_| "dependent").collect();
        let (deps, kinds) = (deps.join(" "), kinds.join(" "));
        if with_deps {
            el = el.with_attribute(("dependencies", deps.as_str()));
            if !v.depends_on.is_empty() {
                el = el.with_attribute(("dependenciesKind", kinds.as_str()));
            }
        }
        el.write_empty()?;
    }
    Ok(())
}

/// The XML with `guid`, and `generationDateAndTime` where `generated` gives one.
fn generate(guid: &str, generated: Option<&str>) -> io::Result<String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(quick_xml::events::Event::Decl(
        quick_xml::events::BytesDecl::new("1.0", Some("UTF-8"), None),
    ))?;
    let description = "Finite-segment tether with an end body (rigid links, elastic tension-only segments or the quasi-static continuous shape; lumped masses, gravity and air drag), \
                       attached to a moving airship";
    let mut root = w
        .create_element("fmiModelDescription")
        .with_attribute(("fmiVersion", "2.0"))
        .with_attribute(("modelName", MODEL_NAME))
        .with_attribute(("guid", guid))
        .with_attribute(("description", description))
        .with_attribute(("author", AUTHOR))
        .with_attribute(("version", VERSION))
        .with_attribute(("copyright", COPYRIGHT))
        .with_attribute(("license", LICENSE))
        .with_attribute(("generationTool", GENERATION_TOOL));
    if let Some(date) = generated {
        root = root.with_attribute(("generationDateAndTime", date));
    }
    root.with_attribute(("variableNamingConvention", "structured"))
        .with_attribute(("numberOfEventIndicators", "0"))
        .write_inner_content(|w| {
            let order = capabilities::MAX_OUTPUT_DERIVATIVE_ORDER.to_string();
            w.create_element("CoSimulation")
                .with_attribute(("modelIdentifier", MODEL_IDENTIFIER))
                .with_attribute(("needsExecutionTool", "false"))
                .with_attribute((
                    "canHandleVariableCommunicationStepSize",
                    b(capabilities::VARIABLE_STEP_SIZE),
                ))
                .with_attribute(("canInterpolateInputs", b(capabilities::INTERPOLATE_INPUTS)))
                .with_attribute(("maxOutputDerivativeOrder", order.as_str()))
                .with_attribute(("canRunAsynchronuously", "false"))
                .with_attribute(("canBeInstantiatedOnlyOncePerProcess", "false"))
                .with_attribute(("canNotUseMemoryManagementFunctions", "true"))
                .with_attribute(("canGetAndSetFMUstate", b(capabilities::GET_SET_STATE)))
                .with_attribute(("canSerializeFMUstate", b(capabilities::SERIALIZE_STATE)))
                .with_attribute((
                    "providesDirectionalDerivative",
                    b(capabilities::DIRECTIONAL_DERIVATIVE),
                ))
                .write_empty()?;
            w.create_element("UnitDefinitions")
                .write_inner_content(|w| {
                    for (name, kg, m, s) in UNITS {
                        let exps = [
                            ("kg", kg.to_string()),
                            ("m", m.to_string()),
                            ("s", s.to_string()),
                        ];
                        w.create_element("Unit")
                            .with_attribute(("name", *name))
                            .write_inner_content(|w| {
                                let mut base = w.create_element("BaseUnit");
                                for (attr, val) in &exps {
                                    if val != "0" {
                                        base = base.with_attribute((*attr, val.as_str()));
                                    }
                                }
                                base.write_empty()?;
                                for (_, display, factor) in
                                    DISPLAY_UNITS.iter().filter(|d| d.0 == *name)
                                {
                                    let factor = crate::variables::format_real(*factor);
                                    w.create_element("DisplayUnit")
                                        .with_attribute(("name", *display))
                                        .with_attribute(("factor", factor.as_str()))
                                        .write_empty()?;
                                }
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            w.create_element("LogCategories").write_inner_content(|w| {
                for (name, description) in LOG_CATEGORIES {
                    w.create_element("Category")
                        .with_attribute(("name", *name))
                        .with_attribute(("description", *description))
                        .write_empty()?;
                }
                Ok(())
            })?;
            let (stop, step) = (DEFAULT_STOP_TIME.to_string(), DEFAULT_STEP_SIZE.to_string());
            let tol = crate::variables::format_real(crate::params::Parameters::default().tolerance);
            w.create_element("DefaultExperiment")
                .with_attribute(("startTime", "0"))
                .with_attribute(("stopTime", stop.as_str()))
                .with_attribute(("tolerance", tol.as_str()))
                .with_attribute(("stepSize", step.as_str()))
                .write_empty()?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    for v in VARIABLES {
                        write_variable(w, v)?;
                    }
                    Ok(())
                })?;
            w.create_element("ModelStructure")
                .write_inner_content(|w| {
                    let outputs: Vec<&Variable> = VARIABLES
                        .iter()
                        .filter(|v| v.causality == Causality::Output)
                        .collect();
                    w.create_element("Outputs")
                        .write_inner_content(|w| write_unknowns(w, &outputs, true))?;
                    let initial: Vec<&Variable> = outputs
                        .iter()
                        .copied()
                        .filter(|v| v.initial == Some(Initial::Calculated))
                        .collect();
                    w.create_element("InitialUnknowns")
                        .write_inner_content(|w| write_unknowns(w, &initial, false))?;
                    Ok(())
                })?;
            Ok(())
        })?;
    let mut text = String::from_utf8(w.into_inner()).expect("the writer only writes UTF-8");
    text.push('\n');
    Ok(text)
}

/// FNV-1a, 64 bit, with a seed, so two runs give the 128 bits of the GUID.
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64 ^ seed;
    for &byte in bytes {
        h ^= byte as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The GUID of this build's interface.
pub fn guid() -> String {
    let text = generate(GUID_PLACEHOLDER, None).expect("writing to memory cannot fail");
    let (a, b) = (
        fnv1a(0, text.as_bytes()),
        fnv1a(0x9e37_79b9_7f4a_7c15, text.as_bytes()),
    );
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// modelDescription.xml without `generationDateAndTime`: the checked-in copy.
pub fn model_description() -> String {
    generate(&guid(), None).expect("writing to memory cannot fail")
}

/// modelDescription.xml as packaged: [`model_description`] with `generationDateAndTime`
/// (an xs:dateTime in UTC, `YYYY-MM-DDThh:mm:ssZ`), where the packager knows one.
pub fn packaged_model_description(generated: Option<&str>) -> String {
    generate(&guid(), generated).expect("writing to memory cannot fail")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checked-in copy is what the code generates (run `build/package` to refresh it).
    #[test]
    fn checked_in_model_description_is_current() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/modelDescription/modelDescription.xml"
        );
        let on_disk = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            on_disk == model_description(),
            "modelDescription/modelDescription.xml is stale: run `cargo run --bin package` (build/package)"
        );
    }

    #[test]
    fn guid_is_stable_and_embedded() {
        assert_eq!(guid(), guid());
        assert!(model_description().contains(&guid()));
    }

    /// The packaged copy differs from the checked-in one by the date attribute alone, and the
    /// date does not move the GUID.
    #[test]
    fn generation_date_is_outside_the_guid() {
        let date = "2026-12-15T09:35:46Z";
        let packaged = packaged_model_description(Some(date));
        assert!(packaged.contains(&format!("generationDateAndTime=\"{date}\"")));
        assert!(packaged.contains(&guid()));
        let attribute = format!(" generationDateAndTime=\"{date}\"");
        assert_eq!(packaged.replacen(&attribute, "", 1), model_description());
        assert_eq!(packaged_model_description(None), model_description());
    }
}

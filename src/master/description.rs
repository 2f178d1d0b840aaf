//! Reading `modelDescription.xml` of an FMI 3.0 unit, strictly.
//!
//! Two passes over the text: an event pass with quick-xml checks that the document is well formed and
//! that every variable element carries what FMI 3.0 requires, and records the line of each element so that
//! every error names it; a serde pass then builds the typed description. Only what a Co-Simulation master
//! needs is kept: the unit's identity and capabilities, its variables and its outputs.
//!
//! These are the import side's types, named `Imported*` so that they are never confused with the export
//! side's [`crate::fmi::ModelDescription`], [`crate::fmi::Variable`], [`crate::fmi::Causality`] and
//! [`crate::fmi::VarType`], from which our own units' descriptions are written: a master reads a
//! description (of any unit, ours or not) as text, the export layer generates one.
//!
//! Refused here, each with the file, the line and the value: a missing or empty
//! `instantiationToken` (the master passes it to `fmi3InstantiateCoSimulation`, so a unit must declare
//! the token it answers to), and a `start` value that is not of its variable's type (`start="zero"` on a
//! Float64, `start="300"` on a UInt8, `start="yes"` on a Boolean).

use quick_xml::events::Event;
use quick_xml::Reader;
use serde::Deserialize;
use std::collections::HashMap;

/// Errors found in a model description; each names the file and, where it applies, the line.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// The XML itself is broken.
    #[error("{file}:{line}: malformed XML: {message}")]
    Malformed {
        /// File the text came from.
        file: String,
        /// 1-based line.
        line: usize,
        /// What quick-xml reported.
        message: String,
    },
    /// The XML is well formed but does not meet FMI 3.0 or what this master needs.
    #[error("{file}:{line}: {message}")]
    Invalid {
        /// File the text came from.
        file: String,
        /// 1-based line (0 when the problem concerns the whole document).
        line: usize,
        /// Expected versus found.
        message: String,
    },
}

/// Type of a variable of an imported unit, as its model description declares it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportedVarType {
    /// `Float64`.
    Float64,
    /// `Float32`.
    Float32,
    /// `Int32`.
    Int32,
    /// `Int64`.
    Int64,
    /// `UInt32`.
    UInt32,
    /// `UInt64`.
    UInt64,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
    /// Any other FMI 3.0 type (Int8, UInt8, Int16, UInt16, Binary, Clock, Enumeration): listed, not coupled.
    Other,
}

/// Causality of a variable of an imported unit (FMI 3.0 §2.4.7.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportedCausality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `structuralParameter`.
    StructuralParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
    /// `independent`.
    Independent,
}

impl ImportedCausality {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Self::Parameter,
            "calculatedParameter" => Self::CalculatedParameter,
            "structuralParameter" => Self::StructuralParameter,
            "input" => Self::Input,
            "output" => Self::Output,
            "local" => Self::Local,
            "independent" => Self::Independent,
            _ => return None,
        })
    }
}

/// One variable of an imported unit, as its model description declares it.
#[derive(Debug, Clone)]
pub struct ImportedVariable {
    /// Structured name, e.g. `wheelset[1].left.Fy`.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Type.
    pub ty: ImportedVarType,
    /// Causality (default `local`).
    pub causality: ImportedCausality,
    /// Variability as written (default `continuous` for floats, `discrete` otherwise).
    pub variability: String,
    /// Start value as written, if any.
    pub start: Option<String>,
    /// Unit name, if any.
    pub unit: Option<String>,
    /// Line of the element in the file.
    pub line: usize,
}

/// What a master needs to know of an imported Co-Simulation unit, read from its `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ImportedDescription {
    /// `fmiVersion`, "3.0" or a 3.x version.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`: required and non-empty.
    pub instantiation_token: String,
    /// `CoSimulation/@modelIdentifier`: the binary's base name.
    pub model_identifier: String,
    /// `canGetAndSetFMUState`.
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUState`.
    pub can_serialize_state: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: bool,
    /// `DefaultExperiment/@stepSize`, if given (s).
    pub default_step: Option<f64>,
    /// `DefaultExperiment/@stopTime`, if given (s).
    pub default_stop: Option<f64>,
    /// Variables in document order.
    pub variables: Vec<ImportedVariable>,
    by_name: HashMap<String, usize>,
}

impl ImportedDescription {
    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ImportedVariable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// Parse a model description; `file` only labels the errors.
    pub fn parse(xml: &str, file: &str) -> Result<Self, DescriptionError> {
        let (root_line, lines) = scan(xml, file)?;
        let raw: RawDescription = quick_xml::de::from_str(xml).map_err(|e| DescriptionError::Invalid {
            file: file.into(),
            line: 0,
            message: format!("not an FMI 3.0 model description: {e}"),
        })?;
        let invalid = |line: usize, message: String| DescriptionError::Invalid { file: file.into(), line, message };
        if !raw.fmi_version.starts_with("3.") {
            return Err(invalid(1, format!("expected fmiVersion=\"3.0\" but found \"{}\"", raw.fmi_version)));
        }
        let instantiation_token = match raw.instantiation_token {
            None => {
                return Err(invalid(root_line, "<fmiModelDescription> lacks the required attribute instantiationToken \
                    (the master passes it to fmi3InstantiateCoSimulation; FMI 3.0 requires it)".into()))
            }
            Some(t) if t.trim().is_empty() => {
                return Err(invalid(root_line, "<fmiModelDescription>: expected a non-empty instantiationToken but found \"\"".into()))
            }
            Some(t) => t,
        };
        let cs = raw.co_simulation.ok_or_else(|| {
            invalid(1, "expected a <CoSimulation> element: the unit does not support Co-Simulation".into())
        })?;
        let mut variables = Vec::new();
        let mut by_name = HashMap::new();
        let mut by_vr: HashMap<u32, usize> = HashMap::new();
        let elems = raw.model_variables.map(|m| m.items).unwrap_or_default();
        if elems.len() != lines.len() {
            return Err(invalid(0, format!(
                "internal inconsistency reading ModelVariables: {} elements by events, {} by serde",
                lines.len(),
                elems.len()
            )));
        }
        for (item, line) in elems.into_iter().zip(lines) {
            let (tag, ty, v) = item.split();
            let causality = match v.causality.as_deref() {
                None => ImportedCausality::Local,
                Some(c) => ImportedCausality::parse(c).ok_or_else(|| {
                    invalid(line, format!("variable \"{}\": unknown causality \"{c}\"", v.name))
                })?,
            };
            let vr = v.value_reference;
            if let Some(&j) = by_vr.get(&vr) {
                let other: &ImportedVariable = &variables[j];
                return Err(invalid(line, format!(
                    "variable \"{}\": valueReference {vr} already used by \"{}\" (line {})",
                    v.name, other.name, other.line
                )));
            }
            if by_name.contains_key(&v.name) {
                return Err(invalid(line, format!("variable name \"{}\" declared twice", v.name)));
            }
            let default_var = if matches!(ty, ImportedVarType::Float64 | ImportedVarType::Float32) { "continuous" } else { "discrete" };
            if let Some(value) = &v.start {
                check_start(tag, value).map_err(|expected| {
                    invalid(line, format!(
                        "variable \"{}\": attribute start=\"{value}\" is not a valid {tag} (expected {expected})",
                        v.name
                    ))
                })?;
            }
            let start = v.start.or_else(|| v.start_elem.map(|s| s.value));
            by_vr.insert(vr, variables.len());
            by_name.insert(v.name.clone(), variables.len());
            variables.push(ImportedVariable {
                name: v.name,
                vr,
                ty,
                causality,
                variability: v.variability.unwrap_or_else(|| default_var.into()),
                start,
                unit: v.unit,
                line,
            });
        }
        Ok(Self {
            fmi_version: raw.fmi_version,
            model_name: raw.model_name,
            instantiation_token,
            model_identifier: cs.model_identifier,
            can_get_and_set_state: cs.can_get_and_set_state.unwrap_or(false),
            can_serialize_state: cs.can_serialize_state.unwrap_or(false),
            can_handle_variable_step: cs.can_handle_variable_step.unwrap_or(false),
            provides_directional_derivatives: cs.provides_directional_derivatives.unwrap_or(false),
            default_step: raw.default_experiment.as_ref().and_then(|d| d.step_size),
            default_stop: raw.default_experiment.as_ref().and_then(|d| d.stop_time),
            variables,
            by_name,
        })
    }
}

const VARIABLE_TAGS: [&str; 15] = [
    "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Boolean",
    "String", "Binary", "Clock", "Enumeration",
];

/// Whether `value` is a valid `start` attribute of a `<tag>` variable; `Err` says what was expected.
/// Arrays give their start values as a whitespace-separated list: each one is checked.
fn check_start(tag: &str, value: &str) -> Result<(), &'static str> {
    fn all<T: std::str::FromStr>(value: &str) -> bool {
        let mut items = value.split_ascii_whitespace().peekable();
        items.peek().is_some() && items.all(|s| s.parse::<T>().is_ok())
    }
    let (ok, expected) = match tag {
        "Float64" | "Float32" => (all::<f64>(value), "a number, e.g. 0, -2.5 or 1e-3"),
        "Int8" => (all::<i8>(value), "an integer from -128 to 127"),
        "UInt8" => (all::<u8>(value), "an integer from 0 to 255"),
        "Int16" => (all::<i16>(value), "an integer from -32768 to 32767"),
        "UInt16" => (all::<u16>(value), "an integer from 0 to 65535"),
        "Int32" => (all::<i32>(value), "a 32-bit signed integer"),
        "UInt32" => (all::<u32>(value), "a 32-bit unsigned integer"),
        "Int64" | "Enumeration" => (all::<i64>(value), "a 64-bit signed integer"),
        "UInt64" => (all::<u64>(value), "a 64-bit unsigned integer"),
        "Boolean" => (
            value.split_ascii_whitespace().next().is_some()
                && value.split_ascii_whitespace().all(|s| matches!(s, "true" | "false" | "1" | "0")),
            "true, false, 1 or 0",
        ),
        // String, Binary and Clock: any text (Binary's hex and Clock's lack of start are the unit's concern).
        _ => (true, ""),
    };
    if ok { Ok(()) } else { Err(expected) }
}

/// Event pass: well-formedness, required attributes, and the line of each variable element.
/// Returns the line of the root element and that of each variable.
fn scan(xml: &str, file: &str) -> Result<(usize, Vec<usize>), DescriptionError> {
    let line_of = |pos: u64| xml.as_bytes()[..(pos as usize).min(xml.len())].iter().filter(|&&b| b == b'\n').count() + 1;
    // Lines counted incrementally: each element's line from the previous element's (counting from the
    // document's start for every element made reading a 150 kB description quadratic).
    let mut counted = (0usize, 1usize);
    let mut line_at = |pos: usize| {
        let pos = pos.min(xml.len());
        if pos < counted.0 {
            counted = (0, 1);
        }
        counted.1 += xml.as_bytes()[counted.0..pos].iter().filter(|&&b| b == b'\n').count();
        counted.0 = pos;
        counted.1
    };
    let mut reader = Reader::from_str(xml);
    reader.config_mut().check_end_names = true;
    let mut depth_in_vars: Option<usize> = None;
    let mut depth = 0usize;
    let mut lines = Vec::new();
    let mut root_line = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|e| DescriptionError::Malformed {
            file: file.into(),
            line: line_of(reader.error_position()),
            message: e.to_string(),
        })?;
        let (start, empty) = match &ev {
            Event::Start(s) => (Some(s.clone()), false),
            Event::Empty(s) => (Some(s.clone()), true),
            Event::End(_) => {
                depth -= 1;
                if depth_in_vars == Some(depth) {
                    depth_in_vars = None;
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let s = start.expect("start or empty");
        let tag = String::from_utf8_lossy(s.local_name().as_ref()).into_owned();
        let line = line_at(pos as usize) + xml[pos as usize..].bytes().take_while(|b| b.is_ascii_whitespace()).filter(|&b| b == b'\n').count();
        if depth == 0 {
            if tag != "fmiModelDescription" {
                return Err(DescriptionError::Invalid {
                    file: file.into(),
                    line,
                    message: format!("expected root element <fmiModelDescription> but found <{tag}>"),
                });
            }
            root_line = Some(line);
        }
        if tag == "ModelVariables" && depth == 1 {
            depth_in_vars = Some(1);
        } else if depth_in_vars == Some(1) && depth == 2 {
            if !VARIABLE_TAGS.contains(&tag.as_str()) {
                return Err(DescriptionError::Invalid {
                    file: file.into(),
                    line,
                    message: format!("unknown variable type <{tag}> in ModelVariables"),
                });
            }
            let mut has = (false, false);
            for a in s.attributes() {
                let a = a.map_err(|e| DescriptionError::Malformed { file: file.into(), line, message: e.to_string() })?;
                match a.key.local_name().as_ref() {
                    b"name" => has.0 = true,
                    b"valueReference" => {
                        has.1 = true;
                        let v = String::from_utf8_lossy(&a.value).into_owned();
                        if v.trim().parse::<u32>().is_err() {
                            return Err(DescriptionError::Invalid {
                                file: file.into(),
                                line,
                                message: format!("<{tag}>: expected valueReference as an unsigned 32-bit integer but found \"{v}\""),
                            });
                        }
                    }
                    _ => {}
                }
            }
            if !has.0 || !has.1 {
                let missing = if !has.0 { "name" } else { "valueReference" };
                return Err(DescriptionError::Invalid {
                    file: file.into(),
                    line,
                    message: format!("<{tag}> lacks the required attribute {missing}"),
                });
            }
            lines.push(line);
        }
        if !empty {
            depth += 1;
        }
    }
    let Some(root_line) = root_line else {
        return Err(DescriptionError::Invalid { file: file.into(), line: 1, message: "empty document: expected <fmiModelDescription>".into() });
    };
    Ok((root_line, lines))
}

#[derive(Deserialize)]
struct RawDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName", default)]
    model_name: String,
    #[serde(rename = "@instantiationToken")]
    instantiation_token: Option<String>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<RawCoSimulation>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<RawExperiment>,
    #[serde(rename = "ModelVariables")]
    model_variables: Option<RawVariables>,
}

#[derive(Deserialize)]
struct RawCoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_state: Option<bool>,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_state: Option<bool>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_step: Option<bool>,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: Option<bool>,
}

#[derive(Deserialize)]
struct RawExperiment {
    #[serde(rename = "@stepSize")]
    step_size: Option<f64>,
    #[serde(rename = "@stopTime")]
    stop_time: Option<f64>,
}

#[derive(Deserialize, Default)]
struct RawVariables {
    #[serde(rename = "$value", default)]
    items: Vec<RawItem>,
}

#[derive(Deserialize)]
struct RawVar {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "Start")]
    start_elem: Option<RawStart>,
}

#[derive(Deserialize)]
struct RawStart {
    #[serde(rename = "@value", default)]
    value: String,
}

#[derive(Deserialize)]
enum RawItem {
    Float64(RawVar),
    Float32(RawVar),
    Int32(RawVar),
    Int64(RawVar),
    UInt32(RawVar),
    UInt64(RawVar),
    Boolean(RawVar),
    String(RawVar),
    Int8(RawVar),
    UInt8(RawVar),
    Int16(RawVar),
    UInt16(RawVar),
    Binary(RawVar),
    Clock(RawVar),
    Enumeration(RawVar),
}

impl RawItem {
    /// The element's tag, the type the master couples it as, and its attributes.
    fn split(self) -> (&'static str, ImportedVarType, RawVar) {
        use ImportedVarType as T;
        use RawItem::*;
        match self {
            Float64(v) => ("Float64", T::Float64, v),
            Float32(v) => ("Float32", T::Float32, v),
            Int32(v) => ("Int32", T::Int32, v),
            Int64(v) => ("Int64", T::Int64, v),
            UInt32(v) => ("UInt32", T::UInt32, v),
            UInt64(v) => ("UInt64", T::UInt64, v),
            Boolean(v) => ("Boolean", T::Boolean, v),
            String(v) => ("String", T::String, v),
            Int8(v) => ("Int8", T::Other, v),
            UInt8(v) => ("UInt8", T::Other, v),
            Int16(v) => ("Int16", T::Other, v),
            UInt16(v) => ("UInt16", T::Other, v),
            Binary(v) => ("Binary", T::Other, v),
            Clock(v) => ("Clock", T::Other, v),
            Enumeration(v) => ("Enumeration", T::Other, v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{tok}">
  <CoSimulation modelIdentifier="bridge" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <DefaultExperiment stopTime="2" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="span.L" valueReference="1" causality="parameter" variability="fixed" start="21" unit="m"/>
    <String name="bridge.file" valueReference="2" causality="parameter" variability="fixed">
      <Start value="alverca"/>
    </String>
    <Float64 name="wheelset[1].left.uy" valueReference="3" causality="output"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="3"/></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_identity_variables_and_starts() {
        let md = ImportedDescription::parse(GOOD, "md.xml").unwrap();
        assert_eq!(md.model_identifier, "bridge");
        assert!(md.can_get_and_set_state && md.can_serialize_state && !md.can_handle_variable_step);
        assert_eq!(md.default_step, Some(0.001));
        assert_eq!(md.variables.len(), 4);
        let f = md.variable("bridge.file").unwrap();
        assert_eq!((f.ty, f.start.as_deref(), f.line), (ImportedVarType::String, Some("alverca"), 8));
        let o = md.variable("wheelset[1].left.uy").unwrap();
        assert_eq!((o.vr, o.causality, o.variability.as_str(), o.line), (3, ImportedCausality::Output, "continuous", 11));
    }

    #[test]
    fn malformed_xml_names_the_line() {
        let bad = GOOD.replace("<ModelStructure>", "<ModelStructure");
        let e = ImportedDescription::parse(&bad, "md.xml").unwrap_err().to_string();
        assert!(e.starts_with("md.xml:13:") || e.starts_with("md.xml:14:"), "{e}");
    }

    #[test]
    fn missing_value_reference_names_the_line() {
        let bad = GOOD.replace(r#"name="span.L" valueReference="1""#, r#"name="span.L""#);
        let e = ImportedDescription::parse(&bad, "md.xml").unwrap_err().to_string();
        assert_eq!(e, "md.xml:7: <Float64> lacks the required attribute valueReference");
    }

    #[test]
    fn duplicate_value_reference_is_refused() {
        let bad = GOOD.replace(r#"valueReference="3""#, r#"valueReference="1""#);
        let e = ImportedDescription::parse(&bad, "md.xml").unwrap_err().to_string();
        assert!(e.contains("md.xml:11:") && e.contains("valueReference 1 already used by \"span.L\" (line 7)"), "{e}");
    }

    #[test]
    fn start_value_of_the_wrong_type_names_file_line_variable_and_value() {
        let bad = GOOD.replace(r#"start="21""#, r#"start="zero""#);
        let e = ImportedDescription::parse(&bad, "md.xml").unwrap_err().to_string();
        assert_eq!(e, "md.xml:7: variable \"span.L\": attribute start=\"zero\" is not a valid Float64 (expected a number, e.g. 0, -2.5 or 1e-3)");
        for (tag, value, ok) in [
            ("Float64", "1.5e3", true), ("Float64", "-INF", true), ("Float64", "0 1 2", true), ("Float64", "", false),
            ("Float64", "1,5", false), ("Float32", "0.5", true), ("UInt8", "255", true), ("UInt8", "256", false),
            ("Int8", "-129", false), ("Int32", "2147483648", false), ("UInt32", "-1", false), ("Int64", "7", true),
            ("UInt64", "18446744073709551615", true), ("Boolean", "true", true), ("Boolean", "1", true),
            ("Boolean", "yes", false), ("Enumeration", "2", true), ("Enumeration", "red", false), ("String", "zero", true),
        ] {
            let xml = GOOD.replace(
                r#"<Float64 name="span.L" valueReference="1" causality="parameter" variability="fixed" start="21" unit="m"/>"#,
                &format!(r#"<{tag} name="p" valueReference="1" causality="parameter" variability="fixed" start="{value}"/>"#),
            );
            let r = ImportedDescription::parse(&xml, "md.xml");
            assert_eq!(r.is_ok(), ok, "{tag} start=\"{value}\": {:?}", r.err());
            if let Err(e) = r {
                let e = e.to_string();
                assert!(e.starts_with("md.xml:7: variable \"p\": attribute start=") && e.contains(tag), "{e}");
            }
        }
    }

    #[test]
    fn missing_or_empty_instantiation_token_is_refused_with_the_file() {
        let none = GOOD.replace(r#" instantiationToken="{tok}""#, "");
        let e = ImportedDescription::parse(&none, "b.fmu!/modelDescription.xml").unwrap_err().to_string();
        assert!(e.starts_with("b.fmu!/modelDescription.xml:2: <fmiModelDescription> lacks the required attribute instantiationToken"), "{e}");
        let empty = GOOD.replace(r#"instantiationToken="{tok}""#, r#"instantiationToken=" ""#);
        let e = ImportedDescription::parse(&empty, "md.xml").unwrap_err().to_string();
        assert!(e.starts_with("md.xml:2: <fmiModelDescription>: expected a non-empty instantiationToken"), "{e}");
        assert_eq!(ImportedDescription::parse(GOOD, "md.xml").unwrap().instantiation_token, "{tok}");
    }

    #[test]
    fn fmi2_and_model_exchange_only_are_refused() {
        let e = ImportedDescription::parse(&GOOD.replace("fmiVersion=\"3.0\"", "fmiVersion=\"2.0\""), "a").unwrap_err();
        assert!(e.to_string().contains("expected fmiVersion=\"3.0\" but found \"2.0\""));
        let no_cs = GOOD.replace(r#"<CoSimulation modelIdentifier="bridge" canGetAndSetFMUState="true" canSerializeFMUState="true"/>"#, "");
        let e = ImportedDescription::parse(&no_cs, "a").unwrap_err();
        assert!(e.to_string().contains("does not support Co-Simulation"), "{e}");
    }
}

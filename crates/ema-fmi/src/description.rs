//! `modelDescription.xml` of a [`Catalogue`], in FMI 2.0 or 3.0: the same variables, value
//! references, starts, bounds, nominals and units in both, written in each version's schema.
//!
//! The differences are the standards': 2.0 wraps each variable in a `ScalarVariable` with a
//! `Real`, `Boolean` or `String` element, and its `derivative` attribute and `ModelStructure`
//! refer to variables by their 1-based index in `ModelVariables`; 3.0 names the type as the
//! element and refers by value reference. Both define every unit with its base-unit exponents
//! and display units from [`crate::units::UNITS`].

use crate::units::{self, Unit};
use crate::variables::{Catalogue, MODEL_IDENTIFIER, Role, ValueType, Variable, format_f64};
use ema_solver::markup::escape;

pub use crate::version::FmiVersion;

impl Catalogue {
    /// `modelDescription.xml` in `version`, Model Exchange and Co-Simulation.
    pub fn model_description(&self, version: FmiVersion) -> String {
        write(self, version)
    }
}

/// The description of `catalogue` in `version`.
pub(crate) fn write(catalogue: &Catalogue, version: FmiVersion) -> String {
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let (model_name, description, token) = (
        escape(catalogue.model_name()),
        escape(catalogue.description()),
        escape(catalogue.instantiation_token()),
    );
    let tool = env!("CARGO_PKG_VERSION");
    match version {
        FmiVersion::V2 => xml.push_str(&format!(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{model_name}\" \
             guid=\"{token}\" description=\"{description}\" generationTool=\"ema-fmi {tool}\" \
             version=\"{tool}\" variableNamingConvention=\"flat\" \
             numberOfEventIndicators=\"0\">\n  \
             <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" \
             canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" \
             providesDirectionalDerivative=\"false\"/>\n  \
             <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" \
             canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" \
             maxOutputDerivativeOrder=\"0\" canGetAndSetFMUstate=\"false\" \
             canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>\n"
        )),
        FmiVersion::V3 => xml.push_str(&format!(
            "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{model_name}\" \
             description=\"{description}\" instantiationToken=\"{token}\" \
             generationTool=\"ema-fmi {tool}\" version=\"{tool}\" \
             variableNamingConvention=\"flat\">\n  \
             <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" \
             canGetAndSetFMUState=\"false\" canSerializeFMUState=\"false\" \
             providesDirectionalDerivatives=\"false\"/>\n  \
             <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" \
             canHandleVariableCommunicationStepSize=\"true\" \
             canGetAndSetFMUState=\"false\" canSerializeFMUState=\"false\" \
             hasEventMode=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
             providesIntermediateUpdate=\"false\"/>\n"
        )),
    }
    unit_definitions(catalogue, &mut xml);
    xml.push_str(
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"2.0\" tolerance=\"1e-6\" \
         stepSize=\"0.001\"/>\n  <ModelVariables>\n",
    );
    match version {
        FmiVersion::V2 => {
            for v in catalogue.variables() {
                scalar_variable(catalogue, v, &mut xml);
            }
        }
        FmiVersion::V3 => {
            for v in catalogue.variables() {
                variable3(catalogue, v, &mut xml);
            }
        }
    }
    xml.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    match version {
        FmiVersion::V2 => model_structure2(catalogue, &mut xml),
        FmiVersion::V3 => model_structure3(catalogue, &mut xml),
    }
    xml.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    xml
}

/// The units the variables use, each from the table: the same element in both versions.
fn unit_definitions(catalogue: &Catalogue, xml: &mut String) {
    let used: Vec<&Unit> = units::UNITS
        .iter()
        .filter(|unit| {
            catalogue
                .variables()
                .iter()
                .any(|v| v.unit.as_deref() == Some(unit.name))
        })
        .collect();
    xml.push_str("  <UnitDefinitions>\n");
    for unit in used {
        xml.push_str(&format!(
            "    <Unit name=\"{}\">\n      <BaseUnit",
            escape(unit.name)
        ));
        for (name, exponent) in unit.dimension.exponents() {
            xml.push_str(&format!(" {name}=\"{exponent}\""));
        }
        if unit.factor != 1.0 {
            xml.push_str(&format!(" factor=\"{}\"", format_f64(unit.factor)));
        }
        if unit.offset != 0.0 {
            xml.push_str(&format!(" offset=\"{}\"", format_f64(unit.offset)));
        }
        xml.push_str("/>\n");
        for display in unit.display {
            xml.push_str(&format!(
                "      <DisplayUnit name=\"{}\" factor=\"{}\"",
                escape(display.name),
                format_f64(display.factor)
            ));
            if display.offset != 0.0 {
                xml.push_str(&format!(" offset=\"{}\"", format_f64(display.offset)));
            }
            xml.push_str("/>\n");
        }
        xml.push_str("    </Unit>\n");
    }
    xml.push_str("  </UnitDefinitions>\n");
}

/// The `initial` attribute of a variable, where it has one.
fn initial(v: &Variable) -> Option<&'static str> {
    match v.role {
        Role::Input(_) | Role::Time => None,
        Role::State(_) | Role::Parameter(_) | Role::Solver(_) => Some("exact"),
        Role::Derivative(_) | Role::Signal(_) => Some("calculated"),
    }
}

/// The type attributes both versions share: unit, display unit, bounds, nominal.
fn type_attributes(v: &Variable, xml: &mut String) {
    if let Some(unit) = &v.unit {
        xml.push_str(&format!(" unit=\"{}\"", escape(unit)));
        if let Some(display) = units::display_unit(unit) {
            xml.push_str(&format!(" displayUnit=\"{}\"", escape(display)));
        }
    }
    if let Some(min) = v.min {
        xml.push_str(&format!(" min=\"{}\"", format_f64(min)));
    }
    if let Some(max) = v.max {
        xml.push_str(&format!(" max=\"{}\"", format_f64(max)));
    }
    if let Some(nominal) = v.nominal {
        xml.push_str(&format!(" nominal=\"{}\"", format_f64(nominal)));
    }
}

/// The variable's name, reference, causality, variability and description.
fn common_attributes(v: &Variable, xml: &mut String) {
    xml.push_str(&format!(
        " name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"",
        escape(&v.name),
        v.value_reference,
        v.causality,
        v.variability.name(),
    ));
    if !v.description.is_empty() {
        xml.push_str(&format!(" description=\"{}\"", escape(&v.description)));
    }
    if let Some(initial) = initial(v) {
        xml.push_str(&format!(" initial=\"{initial}\""));
    }
}

/// An FMI 3.0 variable.
fn variable3(catalogue: &Catalogue, v: &Variable, xml: &mut String) {
    xml.push_str(&format!("    <{}", v.value_type.name()));
    common_attributes(v, xml);
    type_attributes(v, xml);
    if let Role::Derivative(i) = v.role {
        xml.push_str(&format!(
            " derivative=\"{}\"",
            catalogue.layout().states + i as u32
        ));
    }
    match (&v.start, v.value_type) {
        (Some(start), ValueType::String) => {
            xml.push_str(&format!(
                ">\n      <Start value=\"{}\"/>\n    </String>\n",
                escape(start)
            ));
        }
        (Some(start), _) => xml.push_str(&format!(" start=\"{}\"/>\n", escape(start))),
        (None, _) => xml.push_str("/>\n"),
    }
}

/// The 1-based index of the variable of `role` in `ModelVariables` (FMI 2.0's references).
fn index_of(catalogue: &Catalogue, role: Role) -> Option<usize> {
    catalogue
        .variables()
        .iter()
        .position(|v| v.role == role)
        .map(|i| i + 1)
}

/// An FMI 2.0 `ScalarVariable`.
fn scalar_variable(catalogue: &Catalogue, v: &Variable, xml: &mut String) {
    xml.push_str("    <ScalarVariable");
    common_attributes(v, xml);
    let element = match v.value_type {
        ValueType::Float64 => "Real",
        ValueType::Boolean => "Boolean",
        ValueType::String => "String",
    };
    xml.push_str(&format!(">\n      <{element}"));
    if v.value_type == ValueType::Float64 {
        type_attributes(v, xml);
    }
    if let Role::Derivative(i) = v.role
        && let Some(state) = index_of(catalogue, Role::State(i))
    {
        xml.push_str(&format!(" derivative=\"{state}\""));
    }
    if let Some(start) = &v.start {
        xml.push_str(&format!(" start=\"{}\"", escape(start)));
    }
    xml.push_str("/>\n    </ScalarVariable>\n");
}

/// FMI 3.0's outputs, derivatives and initial unknowns, by value reference.
fn model_structure3(catalogue: &Catalogue, xml: &mut String) {
    for (element, selected) in structure(catalogue) {
        for v in selected {
            xml.push_str(&format!(
                "    <{element} valueReference=\"{}\"/>\n",
                v.value_reference
            ));
        }
    }
}

/// FMI 2.0's outputs, derivatives and initial unknowns, by index.
fn model_structure2(catalogue: &Catalogue, xml: &mut String) {
    for (element, selected) in structure(catalogue) {
        let group = match element {
            "Output" => "Outputs",
            "ContinuousStateDerivative" => "Derivatives",
            _ => "InitialUnknowns",
        };
        xml.push_str(&format!("    <{group}>\n"));
        for v in selected {
            if let Some(index) = index_of(catalogue, v.role) {
                xml.push_str(&format!("      <Unknown index=\"{index}\"/>\n"));
            }
        }
        xml.push_str(&format!("    </{group}>\n"));
    }
}

/// The model structure (FMI 3.0's element names): every output; every state derivative;
/// as initial unknowns, the calculated outputs and derivatives (the states are exact).
fn structure(catalogue: &Catalogue) -> [(&'static str, Vec<&Variable>); 3] {
    let of = |keep: fn(&Variable) -> bool| -> Vec<&Variable> {
        catalogue.variables().iter().filter(|v| keep(v)).collect()
    };
    [
        ("Output", of(|v| v.causality == "output")),
        (
            "ContinuousStateDerivative",
            of(|v| matches!(v.role, Role::Derivative(_))),
        ),
        (
            "InitialUnknown",
            of(|v| matches!(v.role, Role::Derivative(_) | Role::Signal(_))),
        ),
    ]
}

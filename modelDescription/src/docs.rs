//! Documentation generated from the table: the FMU's `documentation/index.html` and the
//! Markdown variable table of the manual (docs/variables.md; hoist/README.md for HoistWinch).

use crate::{Causality, ModelInfo, UnitDef, VarDef, VarType};
use std::fmt::Write as _;

/// The prose of the documentation page that the table cannot say: what the model is, its sign
/// conventions, a diagram, and which variables the how-to examples use. All text is plain text
/// (it is HTML-escaped when written).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DocNotes<'a> {
    /// Paragraphs on what the model is and what it is for.
    pub overview: &'a [&'a str],
    /// The sign conventions, one bullet each.
    pub conventions: &'a [&'a str],
    /// A diagram drawn in text, shown preformatted.
    pub diagram: Option<&'a str>,
    /// Start values the how-to examples set: (variable name, value in the variable's unit).
    pub example_start_values: &'a [(&'a str, f64)],
    /// Outputs the how-to examples record and print.
    pub example_outputs: &'a [&'a str],
}

impl DocNotes<'_> {
    /// Checks that the examples name variables of the table: parameters or inputs with a start
    /// value for the start values, outputs for the outputs.
    pub fn check(&self, vars: &[VarDef]) -> Result<(), String> {
        let find = |n: &str| vars.iter().find(|v| v.name == n);
        let mut errors = Vec::new();
        for (n, x) in self.example_start_values {
            match find(n) {
                Some(v) if v.start.is_some() => {
                    if v.min.is_some_and(|lo| *x < lo) || v.max.is_some_and(|hi| *x > hi) {
                        errors.push(format!("documentation example: {n} = {x} is out of range"));
                    }
                }
                _ => errors.push(format!(
                    "documentation example: `{n}` is not a variable with a start value"
                )),
            }
        }
        for n in self.example_outputs {
            if !find(n).is_some_and(|v| v.causality == Causality::Output) {
                errors.push(format!("documentation example: `{n}` is not an output"));
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors.join("\n"))
        }
    }
}

/// Escapes text for HTML element content and attribute values.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A number as an engineer reads it: plain for ordinary magnitudes, `1.275e7` for large or
/// tiny ones, exact (shortest round-trip digits).
fn human(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// start/min/max of a variable as text in its own type ("" when not given).
fn value_text(v: &VarDef, x: Option<f64>) -> String {
    match (x, v.ty) {
        (None, _) => String::new(),
        (Some(x), VarType::Real) => human(x),
        (Some(x), VarType::Integer) => format!("{}", x as i64),
        (Some(x), VarType::Boolean) => (x != 0.0).to_string(),
    }
}

/// The base-unit expression of a unit (`kg.m.s-2`, `rad`, `1`).
fn base_units_text(u: &UnitDef) -> String {
    let parts: Vec<String> = [
        ("kg", u.kg),
        ("m", u.m),
        ("s", u.s),
        ("K", u.k),
        ("rad", u.rad),
    ]
    .iter()
    .filter(|(_, e)| *e != 0)
    .map(|(b, e)| {
        if *e == 1 {
            b.to_string()
        } else {
            format!("{b}{e}")
        }
    })
    .collect();
    if parts.is_empty() {
        "1".to_string()
    } else {
        parts.join(".")
    }
}

fn group_title(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "Parameters",
        Causality::CalculatedParameter => "Calculated parameters",
        Causality::Input => "Inputs",
        Causality::Output => "Outputs",
        Causality::Local => "Local variables",
        Causality::Independent => "Independent variable",
    }
}

const CAUSALITY_ORDER: [Causality; 6] = [
    Causality::Parameter,
    Causality::CalculatedParameter,
    Causality::Input,
    Causality::Output,
    Causality::Local,
    Causality::Independent,
];

/// The Markdown table of every variable (for docs/variables.md, or hoist/README.md).
pub fn variables_markdown(vars: &[VarDef]) -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let mut s = String::new();
    s.push_str(
        "| Name | VR | Causality | Variability | Type | Unit | Start | Min | Max | Description |\n",
    );
    s.push_str("|---|---:|---|---|---|---|---:|---:|---:|---|\n");
    for v in vars {
        writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            v.name,
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            v.ty.as_str(),
            cell(v.unit.unwrap_or("")),
            value_text(v, v.start),
            value_text(v, v.min),
            value_text(v, v.max),
            cell(
                &v.description
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        )
        .unwrap();
    }
    s
}

/// The documentation page with the model's description as the only prose.
pub fn documentation_html(info: &ModelInfo, vars: &[VarDef]) -> String {
    let overview = [info.description];
    documentation_html_with(
        info,
        vars,
        &DocNotes {
            overview: &overview,
            ..DocNotes::default()
        },
    )
}

fn python_literal(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'i', 'N']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// The FMU's `documentation/index.html`: what the model is, its sign conventions, every
/// variable with causality, unit, start, min, max and description, the units, the log
/// categories, and how to run the FMU with fmpy and OMSimulator.
pub fn documentation_html_with(info: &ModelInfo, vars: &[VarDef], notes: &DocNotes) -> String {
    documentation_html_for(info, vars, notes, Standard::Fmi2)
}

/// The standard a documentation page is written for: the FMU of each standard carries its
/// own page (function names, platform folders, how a master drives it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// `documentation/index.html` of the FMU of `standard`.
pub fn documentation_html_for(
    info: &ModelInfo,
    vars: &[VarDef],
    notes: &DocNotes,
    standard: Standard,
) -> String {
    let v3 = standard == Standard::Fmi3;
    let version = if v3 { "FMI 3.0" } else { "FMI 2.0" };
    let id = info.model_identifier;
    let fmu = format!("{id}.fmu");
    let caps = &info.capabilities;
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let interfaces = |info: &ModelInfo| {
        if info.model_exchange.is_some() {
            "Co-Simulation and Model Exchange"
        } else {
            "Co-Simulation"
        }
    };
    let mut h = String::new();
    let w = &mut h;

    writeln!(
        w,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"
    )
    .unwrap();
    writeln!(
        w,
        "<title>{} &#8212; {version} {} FMU</title>",
        esc(info.model_name),
        interfaces(info)
    )
    .unwrap();
    w.push_str(
        "<style>\n\
         body { font-family: sans-serif; max-width: 72em; margin: 2em auto; padding: 0 1em; line-height: 1.45; }\n\
         table { border-collapse: collapse; margin: 0.5em 0 1.5em; }\n\
         th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; text-align: left; }\n\
         th { background: #eee; }\n\
         td.num { text-align: right; white-space: nowrap; font-variant-numeric: tabular-nums; }\n\
         code, pre { font-family: monospace; }\n\
         pre { background: #f6f6f6; border: 1px solid #ddd; padding: 0.75em; overflow-x: auto; }\n\
         </style>\n</head>\n<body>\n",
    );
    writeln!(w, "<h1>{}</h1>", esc(info.model_name)).unwrap();
    writeln!(w, "<p>{}</p>", esc(info.description)).unwrap();

    // Facts.
    w.push_str("<table>\n");
    let t0 = human(info.default_start_time);
    let t1 = human(info.default_stop_time);
    let facts = [
        ("Standard", format!("{version}, {}", interfaces(info))),
        ("Model identifier", format!("<code>{}</code>", esc(id))),
        ("Version", esc(info.version)),
        ("Author", esc(info.author)),
        (
            "Platform",
            if v3 {
                format!(
                    "x86_64-linux (<code>binaries/x86_64-linux/{}.so</code>)",
                    esc(id)
                )
            } else {
                format!("linux64 (<code>binaries/linux64/{}.so</code>)", esc(id))
            },
        ),
        (
            "Default experiment",
            format!(
                "{t0} s to {t1} s, communication step {} s, tolerance {}",
                human(info.default_step_size),
                human(info.default_tolerance)
            ),
        ),
        (
            "Variable communication step size",
            yes_no(caps.can_handle_variable_communication_step_size).to_string(),
        ),
        (
            "Interpolates inputs",
            yes_no(caps.can_interpolate_inputs).to_string(),
        ),
        (
            "Highest output derivative",
            caps.max_output_derivative_order.to_string(),
        ),
        (
            "Get/set and serialize FMU state",
            format!(
                "{} / {}",
                yes_no(caps.can_get_and_set_fmu_state),
                yes_no(caps.can_serialize_fmu_state)
            ),
        ),
        (
            "Directional derivatives",
            yes_no(caps.provides_directional_derivative).to_string(),
        ),
        ("Instances per process", "any number".to_string()),
    ];
    for (k, v) in facts {
        writeln!(w, "<tr><th>{k}</th><td>{v}</td></tr>").unwrap();
    }
    w.push_str("</table>\n");

    // Prose.
    if !notes.overview.is_empty() || notes.diagram.is_some() {
        w.push_str("<h2>What the model is</h2>\n");
        for p in notes.overview {
            writeln!(w, "<p>{}</p>", esc(p)).unwrap();
        }
        if let Some(d) = notes.diagram {
            writeln!(w, "<pre>{}</pre>", esc(d.trim_matches('\n'))).unwrap();
        }
    }
    if !notes.conventions.is_empty() {
        w.push_str("<h2>Sign conventions</h2>\n<ul>\n");
        for c in notes.conventions {
            writeln!(w, "<li>{}</li>", esc(c)).unwrap();
        }
        w.push_str("</ul>\n");
    }

    // Variables, grouped by causality, each group in table order.
    w.push_str("<h2>Variables</h2>\n");
    writeln!(
        w,
        "<p>{} variables{}. Parameters are fixed: set them before initialization \
         ({}, or <code>start_values</code> in fmpy). Values outside [min, max] are refused. \
         Calculated parameters and outputs are computed by the model.</p>",
        vars.len(),
        if v3 {
            ", and the two kinds FMI 3.0 adds: the independent variable <code>time</code> and, \
             for Model Exchange, one local <code>eventIndicatorK</code> per event indicator \
             (value references after the table's)"
        } else {
            ""
        },
        if v3 {
            "<code>fmi3SetFloat64</code>/<code>fmi3SetInt32</code> after \
             <code>fmi3InstantiateCoSimulation</code>"
        } else {
            "<code>fmi2SetReal</code>/<code>fmi2SetInteger</code> after <code>fmi2Instantiate</code>"
        }
    )
    .unwrap();
    for c in CAUSALITY_ORDER {
        let group: Vec<&VarDef> = vars.iter().filter(|v| v.causality == c).collect();
        if group.is_empty() {
            continue;
        }
        writeln!(w, "<h3>{} ({})</h3>", group_title(c), group.len()).unwrap();
        w.push_str(
            "<table>\n<tr><th>Name</th><th>VR</th><th>Causality</th><th>Variability</th>\
             <th>Type</th><th>Unit</th><th>Start</th><th>Min</th><th>Max</th>\
             <th>Description</th></tr>\n",
        );
        for v in group {
            writeln!(
                w,
                "<tr id=\"{}\"><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td><td>{}</td>\
                 <td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
                 <td class=\"num\">{}</td><td>{}</td></tr>",
                esc(v.name),
                esc(v.name),
                v.vr,
                v.causality.as_str(),
                v.variability.as_str(),
                v.ty.as_str(),
                esc(v.unit.unwrap_or("")),
                esc(&value_text(v, v.start)),
                esc(&value_text(v, v.min)),
                esc(&value_text(v, v.max)),
                esc(v.description),
            )
            .unwrap();
        }
        w.push_str("</table>\n");
    }

    // Units and log categories.
    if !info.units.is_empty() {
        w.push_str(
            "<h2>Units</h2>\n<p>Value in base units = factor &#215; value.</p>\n<table>\n\
             <tr><th>Unit</th><th>Base units</th><th>Factor</th></tr>\n",
        );
        for u in info.units {
            writeln!(
                w,
                "<tr><td><code>{}</code></td><td><code>{}</code></td><td class=\"num\">{}</td></tr>",
                esc(u.name),
                esc(&base_units_text(u)),
                u.factor
            )
            .unwrap();
        }
        w.push_str("</table>\n");
    }
    if !info.log_categories.is_empty() {
        w.push_str(
            if v3 {
                "<h2>Log categories</h2>\n<p>Enable them with <code>fmi3SetDebugLogging</code> \
                 (in fmpy: <code>debug_logging=True</code>, <code>logger=...</code>).</p>\n<table>\n\
                 <tr><th>Category</th><th>Messages</th></tr>\n"
            } else {
                "<h2>Log categories</h2>\n<p>Enable them with <code>fmi2SetDebugLogging</code> \
                 (in fmpy: <code>debug_logging=True</code>, <code>logger=...</code>).</p>\n<table>\n\
                 <tr><th>Category</th><th>Messages</th></tr>\n"
            },
        );
        for (n, d) in info.log_categories {
            writeln!(
                w,
                "<tr><td><code>{}</code></td><td>{}</td></tr>",
                esc(n.name()),
                esc(d)
            )
            .unwrap();
        }
        w.push_str("</table>\n");
    }

    // How-to.
    let outputs: Vec<&str> = if notes.example_outputs.is_empty() {
        vars.iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.name)
            .take(3)
            .collect()
    } else {
        notes.example_outputs.to_vec()
    };
    let starts: String = notes
        .example_start_values
        .iter()
        .map(|(n, x)| format!("        '{n}': {},\n", python_literal(*x)))
        .collect();
    let outs: String = outputs
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ");
    let prints: String = outputs
        .iter()
        .map(|n| {
            let unit = vars
                .iter()
                .find(|v| v.name == *n)
                .and_then(|v| v.unit)
                .unwrap_or("");
            if unit.is_empty() {
                format!("print('{n}:', result['{n}'][-1])\n")
            } else {
                format!("print('{n}:', result['{n}'][-1], '{unit}')\n")
            }
        })
        .collect();
    let step = python_literal(info.default_step_size);
    let stop = python_literal(info.default_stop_time);
    let mut fmpy = String::new();
    writeln!(
        fmpy,
        "from fmpy import dump, simulate_fmu\n\ndump('{fmu}')  # model info and variables\n"
    )
    .unwrap();
    writeln!(fmpy, "result = simulate_fmu(\n    '{fmu}',\n    stop_time={stop},\n    output_interval={step},  # communication step, s").unwrap();
    if !starts.is_empty() {
        write!(fmpy, "    start_values={{\n{starts}    }},\n").unwrap();
    }
    writeln!(fmpy, "    output=[{outs}],\n)\n{prints}").unwrap();
    writeln!(
        fmpy,
        "# plot: from fmpy.util import plot_result; plot_result(result)"
    )
    .unwrap();
    w.push_str("<h2>How to run it</h2>\n<h3>fmpy (Python)</h3>\n");
    writeln!(
        w,
        "<p><code>pip install fmpy</code>, then <code>fmpy validate {fmu}</code> and:</p>"
    )
    .unwrap();
    writeln!(w, "<pre>{}</pre>", esc(fmpy.trim_end())).unwrap();
    w.push_str("<p>On the command line: <code>");
    write!(
        w,
        "fmpy simulate {fmu} --output-interval {step} --stop-time {stop}"
    )
    .unwrap();
    w.push_str("</code>.</p>\n");
    if v3 {
        w.push_str(
            "<h3>Any FMI 3.0 master</h3>\n<p><code>fmi3InstantiateCoSimulation</code> (the \
             <code>instantiationToken</code> of <code>modelDescription.xml</code>), set parameters, \
             <code>fmi3EnterInitializationMode</code> (tolerance, start and stop time), \
             <code>fmi3ExitInitializationMode</code>, then <code>fmi3DoStep</code> with \
             communication points equal to the FMU's current time, reading outputs between the \
             steps. Instantiated with <code>eventModeUsed</code> and \
             <code>earlyReturnAllowed</code>, a step returns early at the model's discrete events \
             (<code>earlyReturn</code>, <code>lastSuccessfulTime</code> = the event time, \
             <code>eventHandlingNeeded</code>): enter Event Mode, \
             <code>fmi3UpdateDiscreteStates</code>, <code>fmi3EnterStepMode</code>, and go on \
             from <code>lastSuccessfulTime</code>. Scheduled Execution is not provided.</p>\n\
             </body>\n</html>\n",
        );
        return h;
    }
    w.push_str("<h3>OMSimulator</h3>\n<p>Command line:</p>\n");
    writeln!(
        w,
        "<pre>OMSimulator --stopTime={stop} --resultFile={id}_res.csv {fmu}</pre>"
    )
    .unwrap();
    w.push_str("<p>Python scripting (the <code>OMSimulator</code> package):</p>\n");
    let mut oms = String::new();
    writeln!(
        oms,
        "from OMSimulator import OMSimulator\n\noms = OMSimulator()\noms.newModel('model')"
    )
    .unwrap();
    writeln!(oms, "oms.addSystem('model.root', oms.system_wc)").unwrap();
    writeln!(oms, "oms.addSubModel('model.root.fmu', '{fmu}')").unwrap();
    writeln!(oms, "oms.setResultFile('model', '{id}_res.mat')").unwrap();
    writeln!(oms, "oms.setStopTime('model', {stop})").unwrap();
    writeln!(oms, "oms.setFixedStepSize('model.root', {step})").unwrap();
    writeln!(oms, "oms.instantiate('model')").unwrap();
    for (n, x) in notes.example_start_values {
        let setter = match vars.iter().find(|v| v.name == *n).map(|v| v.ty) {
            Some(VarType::Integer) => {
                format!("oms.setInteger('model.root.fmu.{n}', {})", *x as i64)
            }
            Some(VarType::Boolean) => {
                format!("oms.setBoolean('model.root.fmu.{n}', {})", *x != 0.0)
            }
            _ => format!("oms.setReal('model.root.fmu.{n}', {})", python_literal(*x)),
        };
        writeln!(oms, "{setter}").unwrap();
    }
    writeln!(oms, "oms.initialize('model')\noms.simulate('model')").unwrap();
    for n in &outputs {
        let getter = match vars.iter().find(|v| v.name == *n).map(|v| v.ty) {
            Some(VarType::Integer) => "getInteger",
            Some(VarType::Boolean) => "getBoolean",
            _ => "getReal",
        };
        writeln!(oms, "print('{n}:', oms.{getter}('model.root.fmu.{n}')[0])").unwrap();
    }
    writeln!(oms, "oms.terminate('model')\noms.delete('model')").unwrap();
    writeln!(w, "<pre>{}</pre>", esc(oms.trim_end())).unwrap();
    w.push_str(
        "<h3>Any FMI 2.0 master</h3>\n<p><code>fmi2Instantiate</code> (type \
         <code>fmi2CoSimulation</code>, the GUID of <code>modelDescription.xml</code>), set \
         parameters, <code>fmi2SetupExperiment</code>, <code>fmi2EnterInitializationMode</code>, \
         <code>fmi2ExitInitializationMode</code>, then <code>fmi2DoStep</code> with \
         communication points equal to the FMU's current time, reading outputs between the \
         steps.</p>\n</body>\n</html>\n",
    );
    h
}

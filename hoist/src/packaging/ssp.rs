//! The HoistRunaway SSP 1.0 package: `SystemStructure.ssd` (two components, their connectors,
//! the connections, the scenario's parameter values, units, default experiment) and
//! `resources/` with both FMUs.
//!
//! Every connector and parameter is checked against the modelDescription.xml of the FMU it
//! belongs to (name, causality, type, unit), so the SSD cannot name a variable that is not
//! there or connect an output to an output.

use std::fmt::Write as _;

use model_description::schema::{FmiModelDescription, TypeElement};

/// One FMU of the system.
#[derive(Clone, Copy, Debug)]
pub struct Component {
    /// Element name in the SSD.
    pub name: &'static str,
    /// File name under `resources/`.
    pub fmu: &'static str,
    /// Variables exposed as connectors (inputs and outputs; those connected must be here).
    pub connectors: &'static [&'static str],
    /// Parameter values of the scenario (by variable name).
    pub parameters: &'static [(&'static str, Param)],
}

/// A parameter value, typed as the variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    Real(f64),
    Integer(i32),
}

/// One connection: (start element, start connector, end element, end connector).
pub type Connection = (&'static str, &'static str, &'static str, &'static str);

/// The scenario.
#[derive(Clone, Copy, Debug)]
pub struct System {
    pub name: &'static str,
    pub description: &'static str,
    pub components: &'static [Component],
    pub connections: &'static [Connection],
    pub start_time: f64,
    pub stop_time: f64,
    /// The co-simulation step suggested to libcosim (OSP annotation) and OMSimulator (its
    /// `org.openmodelica` annotation), s.
    pub step_size: f64,
}

/// The car starts 20 m above the door, at rest, held by the hoist; the hoist hauls it up at
/// 1 m/s (after a 2 s ramp) until the rope fails at 6 s, about 25 m above the door; the car
/// runs back down and hits the door at about 12.8 m/s; the arrester stops it.
pub const HOIST_RUNAWAY: System = System {
    name: "HoistRunaway",
    description:
        "A hoist hauls a tramcar up an inclined shaft; the hoist rope fails at failureTime, \
                  the car runs away, hits the intercepting door and is arrested by TramcarBrake",
    components: &[
        Component {
            name: "arrester",
            fmu: "TramcarBrake.fmu",
            connectors: &[
                "externalForce",
                "tramcar.position",
                "tramcar.velocity",
                "tramcar.acceleration",
                "ropeForce",
                "brakingDistance",
                "arrested",
            ],
            parameters: &[
                ("tramcar.mass", Param::Real(3000.0)),
                ("tramcar.startPosition", Param::Real(-20.0)),
                ("tramcar.initialVelocity", Param::Real(0.0)),
                ("absorber.count", Param::Integer(2)),
            ],
        },
        Component {
            name: "winch",
            fmu: "HoistWinch.fmu",
            connectors: &[
                "car.position",
                "car.velocity",
                "hoistForce",
                "rope.tension",
                "drum.ropeSpeed",
                "hoist.speedReference",
                "motor.torque",
                "rope.failed",
            ],
            parameters: &[
                ("hoist.speedSetpoint", Param::Real(-1.0)),
                ("hoist.rampTime", Param::Real(2.0)),
                ("rope.initialTension", Param::Real(10000.0)),
                ("failureTime", Param::Real(6.0)),
            ],
        },
    ],
    connections: &[
        ("arrester", "tramcar.position", "winch", "car.position"),
        ("arrester", "tramcar.velocity", "winch", "car.velocity"),
        ("winch", "hoistForce", "arrester", "externalForce"),
    ],
    start_time: 0.0,
    stop_time: 20.0,
    step_size: 0.001,
};

fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A double as xs:double text that reads back to the same value.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Type name, unit and causality of `name` in `md`.
fn variable<'a>(
    md: &'a FmiModelDescription,
    component: &str,
    name: &str,
) -> Result<(&'static str, Option<&'a str>, &'a str), String> {
    let v = md
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| {
            format!(
                "component `{component}` ({}): no variable `{name}`",
                md.model_name
            )
        })?;
    let (ty, unit) = match &v.value {
        TypeElement::Real(r) => ("Real", r.unit.as_deref()),
        TypeElement::Integer(_) => ("Integer", None),
        TypeElement::Boolean(_) => ("Boolean", None),
    };
    Ok((ty, unit, v.causality.as_deref().unwrap_or("local")))
}

/// The SSD of `system`; `models[i]` is the model description of `system.components[i]`.
pub fn ssd_xml(system: &System, models: &[&FmiModelDescription]) -> Result<String, String> {
    if models.len() != system.components.len() {
        return Err("one model description per component".into());
    }
    let find = |name: &str| {
        system
            .components
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| format!("connection names the unknown element `{name}`"))
    };
    // connections: output -> input, both declared as connectors, each input fed once
    let mut fed: Vec<(&str, &str)> = Vec::new();
    for &(a, ac, b, bc) in system.connections {
        let (ia, ib) = (find(a)?, find(b)?);
        for (i, c) in [(ia, ac), (ib, bc)] {
            if !system.components[i].connectors.contains(&c) {
                return Err(format!(
                    "`{}.{c}` is connected but not a connector",
                    system.components[i].name
                ));
            }
        }
        let (ta, ua, ca) = variable(models[ia], a, ac)?;
        let (tb, ub, cb) = variable(models[ib], b, bc)?;
        if ca != "output" || cb != "input" {
            return Err(format!(
                "{a}.{ac} ({ca}) -> {b}.{bc} ({cb}): must be output -> input"
            ));
        }
        if ta != tb || ua != ub {
            return Err(format!(
                "{a}.{ac} ({ta}, {ua:?}) -> {b}.{bc} ({tb}, {ub:?}): type or unit differ"
            ));
        }
        if fed.contains(&(b, bc)) {
            return Err(format!("{b}.{bc} is fed twice"));
        }
        fed.push((b, bc));
    }

    // OMSimulator reads a binding or connector name whose first segment is the component's
    // name as a path from the system ("arrester.x" of component `arrester` is variable `x`), so
    // a component must not share its name with the first segment of any of its variables.
    for c in system.components {
        let mut names = c
            .connectors
            .iter()
            .chain(c.parameters.iter().map(|(n, _)| n));
        if let Some(n) = names.find(|n| n.split('.').next() == Some(c.name)) {
            return Err(format!(
                "component `{}` has the variable `{n}` that starts with its name: \
                 OMSimulator would read it as a path; rename the component",
                c.name
            ));
        }
    }

    let mut units: Vec<(String, model_description::schema::BaseUnit)> = Vec::new();
    let mut x = String::new();
    let w = &mut x;
    w.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        w,
        "<ssd:SystemStructureDescription \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"{}\" generationTool=\"hoist package-ssp {}\">",
        esc(system.name),
        env!("CARGO_PKG_VERSION")
    )
    .unwrap();
    writeln!(
        w,
        "  <ssd:System name=\"{}\" description=\"{}\">",
        esc(system.name),
        esc(system.description)
    )
    .unwrap();
    w.push_str("    <ssd:Elements>\n");
    for (c, md) in system.components.iter().zip(models) {
        writeln!(
            w,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{}\" implementation=\"CoSimulation\">",
            esc(c.name),
            esc(c.fmu)
        )
        .unwrap();
        w.push_str("        <ssd:Connectors>\n");
        for &name in c.connectors {
            let (ty, unit, causality) = variable(md, c.name, name)?;
            if causality != "input" && causality != "output" {
                return Err(format!(
                    "connector {}.{name} is a {causality}, not an input or output",
                    c.name
                ));
            }
            let unit_attr = match unit {
                Some(u) => {
                    add_unit(&mut units, md, u)?;
                    format!(" unit=\"{}\"", esc(u))
                }
                None => String::new(),
            };
            writeln!(
                w,
                "          <ssd:Connector name=\"{}\" kind=\"{causality}\"><ssc:{ty}{unit_attr}/></ssd:Connector>",
                esc(name)
            )
            .unwrap();
        }
        w.push_str("        </ssd:Connectors>\n");
        if !c.parameters.is_empty() {
            w.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            writeln!(
                w,
                "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n                <ssv:Parameters>",
                esc(c.name)
            )
            .unwrap();
            for &(name, value) in c.parameters {
                let (ty, _, causality) = variable(md, c.name, name)?;
                if causality != "parameter" {
                    return Err(format!(
                        "{}.{name} is a {causality}, not a parameter",
                        c.name
                    ));
                }
                let text = match (ty, value) {
                    ("Real", Param::Real(v)) if v.is_finite() => num(v),
                    ("Integer", Param::Integer(i)) => i.to_string(),
                    _ => {
                        return Err(format!(
                            "{}.{name}: value {value:?} does not fit its type {ty}",
                            c.name
                        ))
                    }
                };
                writeln!(
                    w,
                    "                  <ssv:Parameter name=\"{}\"><ssv:{ty} value=\"{text}\"/></ssv:Parameter>",
                    esc(name)
                )
                .unwrap();
            }
            w.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        w.push_str("      </ssd:Component>\n");
    }
    w.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for &(a, ac, b, bc) in system.connections {
        writeln!(
            w,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            esc(a),
            esc(ac),
            esc(b),
            esc(bc)
        )
        .unwrap();
    }
    w.push_str("    </ssd:Connections>\n");
    // OMSimulator takes the kind of a system only from its own vendor annotation on the system
    // (Model::getSystemType; without it the import fails with "[NewSystem] internal error"):
    // a weakly coupled (co-simulation) system with its fixed-step master `oms-ma`. Other SSP
    // tools skip annotations of other types; libcosim reads the OSP one below.
    writeln!(
        w,
        "    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"org.openmodelica\" \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\">\n        \
         <oms:Annotations>\n          <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{}\" relativeTolerance=\"0.0001\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:System>",
        num(system.step_size)
    )
    .unwrap();
    if !units.is_empty() {
        w.push_str("  <ssd:Units>\n");
        for (name, b) in &units {
            let mut attrs = String::new();
            for (key, e) in [
                ("kg", b.kg),
                ("m", b.m),
                ("s", b.s),
                ("A", b.a),
                ("K", b.k),
                ("mol", b.mol),
                ("cd", b.cd),
                ("rad", b.rad),
            ] {
                if let Some(e) = e.filter(|&e| e != 0) {
                    write!(attrs, " {key}=\"{e}\"").unwrap();
                }
            }
            if let Some(f) = b.factor.filter(|f| f.0 != 1.0) {
                write!(attrs, " factor=\"{}\"", num(f.0)).unwrap();
            }
            if let Some(o) = b.offset.filter(|o| o.0 != 0.0) {
                write!(attrs, " offset=\"{}\"", num(o.0)).unwrap();
            }
            writeln!(
                w,
                "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
                esc(name)
            )
            .unwrap();
        }
        w.push_str("  </ssd:Units>\n");
    }
    writeln!(
        w,
        "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\" \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\">\n        \
         <osp:Algorithm>\n          \
         <osp:FixedStepAlgorithm baseStepSize=\"{}\"/>\n        </osp:Algorithm>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
        num(system.start_time),
        num(system.stop_time),
        num(system.step_size)
    )
    .unwrap();
    w.push_str("</ssd:SystemStructureDescription>\n");
    Ok(x)
}

/// Adds the unit `name` of `md` to `units`, refusing two different definitions of one name.
fn add_unit(
    units: &mut Vec<(String, model_description::schema::BaseUnit)>,
    md: &FmiModelDescription,
    name: &str,
) -> Result<(), String> {
    let def = md
        .unit_definitions
        .as_ref()
        .and_then(|u| u.units.iter().find(|u| u.name == name))
        .ok_or_else(|| format!("{}: unit `{name}` is not defined", md.model_name))?;
    let base = def.base_unit.clone().unwrap_or_default();
    match units.iter().find(|(n, _)| n == name) {
        Some((_, b)) if *b != base => Err(format!(
            "unit `{name}` is defined differently by {} and another FMU",
            md.model_name
        )),
        Some(_) => Ok(()),
        None => {
            units.push((name.to_string(), base));
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::parse_model_description;

    fn hoist_md() -> FmiModelDescription {
        parse_model_description(hoist_winch::generated::MODEL_DESCRIPTION).unwrap()
    }

    /// A stand-in for TramcarBrake's description: its three coupling variables and the
    /// scenario's parameters, with the units TramcarBrake declares.
    fn tramcar_md() -> FmiModelDescription {
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TramcarBrake" guid="{x}" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="TramcarBrake"/>
  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="tramcar.mass" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real unit="kg" start="3000"/></ScalarVariable>
    <ScalarVariable name="tramcar.initialVelocity" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Real unit="m/s" start="5"/></ScalarVariable>
    <ScalarVariable name="tramcar.startPosition" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="absorber.count" valueReference="10" causality="parameter" variability="fixed" initial="exact"><Integer start="2"/></ScalarVariable>
    <ScalarVariable name="externalForce" valueReference="3" causality="input" variability="continuous"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="tramcar.position" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="tramcar.velocity" valueReference="5" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="tramcar.acceleration" valueReference="6" causality="output" variability="continuous" initial="calculated"><Real unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="ropeForce" valueReference="7" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="brakingDistance" valueReference="8" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="arrested" valueReference="9" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="5"/><Unknown index="6"/><Unknown index="7"/><Unknown index="8"/><Unknown index="9"/><Unknown index="10"/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;
        parse_model_description(xml).unwrap()
    }

    #[test]
    fn the_scenario_ssd_names_real_variables_and_connects_outputs_to_inputs() {
        let (t, h) = (tramcar_md(), hoist_md());
        let ssd = ssd_xml(&HOIST_RUNAWAY, &[&t, &h]).unwrap();
        assert!(ssd.contains(
            r#"<ssd:Connection startElement="winch" startConnector="hoistForce" endElement="arrester" endConnector="externalForce"/>"#
        ));
        assert!(ssd.contains(r#"<ssv:Parameter name="tramcar.startPosition"><ssv:Real value="-20.0"/></ssv:Parameter>"#));
        assert!(ssd.contains(
            r#"<ssd:Connector name="arrested" kind="output"><ssc:Boolean/></ssd:Connector>"#
        ));
        assert!(
            ssd.contains(r#"<ssc:Unit name="N"><ssc:BaseUnit kg="1" m="1" s="-2"/></ssc:Unit>"#)
        );
        // each unit once, though both FMUs use N, m and m/s
        assert_eq!(ssd.matches(r#"<ssc:Unit name="N">"#).count(), 1);
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.0" stopTime="20.0">"#));
        // OMSimulator's annotation on the system, and libcosim's on the experiment
        let system_end = ssd.find("</ssd:System>").unwrap();
        let oms = ssd
            .find(r#"<ssc:Annotation type="org.openmodelica""#)
            .unwrap();
        assert!(oms < system_end && ssd[..oms].contains("</ssd:Connections>"));
        assert!(ssd.contains(
            r#"<oms:FixedStepMaster description="oms-ma" stepSize="0.001" relativeTolerance="0.0001"/>"#
        ));
        assert!(ssd[system_end..].contains(r#"<osp:FixedStepAlgorithm baseStepSize="0.001"/>"#));
    }

    #[test]
    fn a_component_named_like_the_first_segment_of_its_variables_is_refused() {
        let (t, h) = (tramcar_md(), hoist_md());
        let components = &[
            Component {
                name: "tramcar",
                ..HOIST_RUNAWAY.components[0]
            },
            HOIST_RUNAWAY.components[1],
        ];
        let leaked: &'static [Component] = Box::leak(Box::new(*components));
        let connections: Vec<Connection> = HOIST_RUNAWAY
            .connections
            .iter()
            .map(|&(a, ac, b, bc)| {
                let rename = |e: &'static str| if e == "arrester" { "tramcar" } else { e };
                (rename(a), ac, rename(b), bc)
            })
            .collect();
        let system = System {
            components: leaked,
            connections: Box::leak(connections.into_boxed_slice()),
            ..HOIST_RUNAWAY
        };
        let e = ssd_xml(&system, &[&t, &h]).unwrap_err();
        assert!(
            e.contains("`tramcar.position` that starts with its name"),
            "{e}"
        );
    }

    #[test]
    fn wrong_connections_and_parameters_are_refused() {
        let (t, h) = (tramcar_md(), hoist_md());
        let bad = |system: &System| ssd_xml(system, &[&t, &h]).unwrap_err();

        let mut connections = HOIST_RUNAWAY.connections.to_vec();
        connections.push(("winch", "car.position", "arrester", "externalForce"));
        let leaked: &'static [Connection] = Box::leak(connections.into_boxed_slice());
        let e = bad(&System {
            connections: leaked,
            ..HOIST_RUNAWAY
        });
        assert!(e.contains("car.position"), "{e}");

        let e = bad(&System {
            connections: &[("arrester", "tramcar.position", "winch", "car.velocity")],
            ..HOIST_RUNAWAY
        });
        assert!(e.contains("type or unit differ"), "{e}");

        let components = &[
            Component {
                parameters: &[("tramcar.position", Param::Real(1.0))],
                ..HOIST_RUNAWAY.components[0]
            },
            Component {
                ..HOIST_RUNAWAY.components[1]
            },
        ];
        let leaked: &'static [Component] = Box::leak(Box::new(*components));
        let e = bad(&System {
            components: leaked,
            ..HOIST_RUNAWAY
        });
        assert!(e.contains("not a parameter"), "{e}");

        let e = bad(&System {
            connections: &[("arrester", "tramcar.jerk", "winch", "car.position")],
            ..HOIST_RUNAWAY
        });
        assert!(
            e.contains("not a connector") || e.contains("no variable"),
            "{e}"
        );
    }
}

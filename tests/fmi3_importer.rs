//! The FMI 3.0 FMU through a real importer, the `fmi` crate (0.8) and its FMI 3.0 importer:
//! target/fmu/fmi3/TramcarBrake.fmu when the packager has built it for this build (same
//! instantiation token), else an FMU assembled here from the cdylib of this test run and the
//! generated FMI 3.0 modelDescription.xml. The FMI 2.0 side of the comparisons is loaded as in
//! tests/fmi_importer.rs (target/fmu/TramcarBrake.fmu or an assembled FMI 2.0 FMU).

mod common;

use std::io::Cursor;

use common::{library_path, messages, unique_name, GUID, MODEL_INFO};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::{CoSimulation, Common, Fmi3Error, Fmi3Model, GetSet};
use fmi::traits::FmiImport;
use fmi::EventFlags;
use tramcar_brake::generated::{self, vr, INSTANTIATION_TOKEN};

/// The FMI 3.0 FMU assembled from the cdylib of this test run and `model_description`.
fn assembled_fmu3(model_description: &str) -> Vec<u8> {
    fmu3_zip(
        model_description,
        std::fs::read(library_path()).expect("read the cdylib"),
    )
}

/// An FMI 3.0 FMU of `model_description` and the shared library `so`.
fn fmu3_zip(model_description: &str, so: Vec<u8>) -> Vec<u8> {
    let id = MODEL_INFO.model_identifier;
    let folder = fmi::fmi3::platform_folder(std::env::consts::OS, std::env::consts::ARCH)
        .expect("an FMI 3.0 platform");
    common::zip_of(vec![
        (
            "modelDescription.xml".to_string(),
            model_description.as_bytes().to_vec(),
        ),
        (
            format!("binaries/{folder}/{id}.{}", std::env::consts::DLL_EXTENSION),
            so,
        ),
    ])
}

fn manifest_path(relative: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Standard FMI 3.0 attributes that fmi-schema 0.8.0 (the parser of the `fmi` 0.8 importer)
/// does not know; it parses strictly and refuses a modelDescription.xml with any of them.
/// It spells `BaseUnit`'s `A` and `K` (fmi3Unit.xsd) as `a` and `k`, and its `Float64` has
/// no `quantity`, `unit`, `displayUnit`, `relativeQuantity`, `unbounded` or `nominal`
/// (fmi3Variable.xsd, fmi3RealVariableAttributes).
const UNKNOWN_TO_FMI_SCHEMA_0_8: [(&str, &str); 8] = [
    ("BaseUnit", "A"),
    ("BaseUnit", "K"),
    ("Float64", "quantity"),
    ("Float64", "unit"),
    ("Float64", "displayUnit"),
    ("Float64", "relativeQuantity"),
    ("Float64", "unbounded"),
    ("Float64", "nominal"),
];

/// `text` with attribute `field` of every `<tag ...>` element renamed to `rename` (or removed).
fn edit_attribute(text: &str, tag: &str, field: &str, rename: Option<&str>) -> String {
    let open = format!("<{tag} ");
    let attr = format!(" {field}=\"");
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(&open) {
        out.push_str(&rest[..i]);
        let end = i + rest[i..].find('>').expect("a closed tag") + 1;
        let mut element = rest[i..end].to_string();
        if let Some(j) = element.find(&attr) {
            let close = j + attr.len() + element[j + attr.len()..].find('"').unwrap() + 1;
            match rename {
                Some(new) => element.replace_range(j + 1..j + 1 + field.len(), new),
                None => element.replace_range(j..close, ""),
            }
        }
        out.push_str(&element);
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// The modelDescription.xml as the `fmi` 0.8 importer can read it, and the (element,
/// attribute) pairs changed for it: while fmi-schema 0.8.0 refuses the text with
/// `UnknownField { name, field }`, the attribute is removed from those elements (`BaseUnit`'s
/// `A` and `K` are renamed to fmi-schema's `a` and `k`, keeping the exponents). Only
/// attributes the FMU's binary never sees are touched (the importer passes the binary
/// nothing of the modelDescription.xml but the instantiation token).
fn readable_by_fmi_0_8(model_description: &str) -> (String, Vec<(String, String)>) {
    use fmi::schema::traits::FmiModelDescription;
    let mut text = model_description.to_string();
    let mut changed = Vec::new();
    loop {
        let e = match fmi::fmi3::schema::Fmi3ModelDescription::deserialize(&text) {
            Ok(_) => return (text, changed),
            Err(e) => format!("{e:?}"),
        };
        let quoted = |key: &str| -> Option<String> {
            let k = e.find(&format!("{key}: \""))? + key.len() + 3;
            Some(e[k..k + e[k..].find('"')?].to_string())
        };
        let (Some(name), Some(field)) = (quoted("name"), quoted("field")) else {
            panic!("fmi-schema 0.8.0 refuses the modelDescription.xml: {e}")
        };
        assert!(e.contains("UnknownField"), "{e}");
        let tag = name
            .strip_prefix("Fmi3")
            .or_else(|| name.strip_prefix("Fmi"))
            .unwrap_or(&name)
            .to_string();
        let rename = match (tag.as_str(), field.as_str()) {
            ("BaseUnit", "A") => Some("a"),
            ("BaseUnit", "K") => Some("k"),
            _ => None,
        };
        let edited = edit_attribute(&text, &tag, &field, rename);
        assert_ne!(edited, text, "no <{tag} {field}=...> to change for {e}");
        text = edited;
        changed.push((tag, field));
    }
}

fn readable_model_description() -> String {
    readable_by_fmi_0_8(generated::MODEL_DESCRIPTION_FMI3).0
}

/// The error fmi-schema 0.8.0 gives for one of `UNKNOWN_TO_FMI_SCHEMA_0_8`.
fn is_a_known_fmi_schema_gap(e: &fmi::Error) -> bool {
    let text = format!("{e:?}");
    text.contains("UnknownField")
        && UNKNOWN_TO_FMI_SCHEMA_0_8
            .iter()
            .any(|(_, field)| text.contains(&format!("field: \"{field}\"")))
}

/// The packaged FMI 3.0 FMU if it belongs to this build (same instantiation token) and the
/// importer reads it, else one assembled from the packaged binary (the packager's staging
/// directory target/fmu/fmi3/TramcarBrake/, when its modelDescription.xml has this build's
/// token) or from the cdylib of this test run, with the generated FMI 3.0
/// modelDescription.xml made readable for the importer (`readable_by_fmi_0_8`).
fn import3() -> Fmi3Import {
    common::capture_logs();
    match std::fs::read(manifest_path("target/fmu/fmi3/TramcarBrake.fmu"))
        .map(|bytes| fmi::import::new::<_, Fmi3Import>(Cursor::new(bytes)))
    {
        Ok(Ok(import)) if import.model_description().instantiation_token == INSTANTIATION_TOKEN => {
            return import
        }
        Ok(Err(e)) if !is_a_known_fmi_schema_gap(&e) => {
            eprintln!("target/fmu/fmi3/TramcarBrake.fmu not imported: {e}")
        }
        _ => {}
    }
    let md = readable_model_description();
    let staging = manifest_path("target/fmu/fmi3/TramcarBrake");
    let packaged_binary = std::fs::read_to_string(staging.join("modelDescription.xml"))
        .ok()
        .filter(|xml| xml.contains(&format!("instantiationToken=\"{INSTANTIATION_TOKEN}\"")))
        .and_then(|_| {
            std::fs::read(staging.join(format!(
                "binaries/{}/{}.{}",
                fmi::fmi3::platform_folder(std::env::consts::OS, std::env::consts::ARCH).ok()?,
                MODEL_INFO.model_identifier,
                std::env::consts::DLL_EXTENSION
            )))
            .ok()
        });
    let bytes = match packaged_binary {
        Some(so) => fmu3_zip(&md, so),
        None => assembled_fmu3(&md),
    };
    fmi::import::new::<_, Fmi3Import>(Cursor::new(bytes)).expect("import the FMI 3.0 FMU")
}

/// The packaged FMI 2.0 FMU if it belongs to this build (same GUID), else the assembled one.
fn import2() -> Fmi2Import {
    common::capture_logs();
    if let Ok(bytes) = std::fs::read(manifest_path("target/fmu/TramcarBrake.fmu")) {
        if let Ok(import) = fmi::import::new::<_, Fmi2Import>(Cursor::new(bytes)) {
            if import.model_description().guid == GUID {
                return import;
            }
        }
    }
    fmi::import::new::<_, Fmi2Import>(Cursor::new(common::assembled_fmu2()))
        .expect("import the FMU")
}

fn float64(inst: &mut InstanceCS, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    inst.get_float64(&[vr], &mut v)
        .unwrap_or_else(|e| panic!("fmi3GetFloat64(vr {vr}): {e}"));
    v[0]
}

fn boolean(inst: &mut InstanceCS, vr: u32) -> bool {
    let mut v = [false];
    inst.get_boolean(&[vr], &mut v)
        .unwrap_or_else(|e| panic!("fmi3GetBoolean(vr {vr}): {e}"));
    v[0]
}

/// What `fmi3DoStep` reported.
#[derive(Debug, Clone, Copy)]
struct Step {
    event_handling_needed: bool,
    terminate_simulation: bool,
    early_return: bool,
    last_successful_time: f64,
}

fn do_step(inst: &mut InstanceCS, t: f64, h: f64) -> Step {
    let mut s = Step {
        event_handling_needed: false,
        terminate_simulation: false,
        early_return: false,
        last_successful_time: f64::NAN,
    };
    inst.do_step(
        t,
        h,
        true,
        &mut s.event_handling_needed,
        &mut s.terminate_simulation,
        &mut s.early_return,
        &mut s.last_successful_time,
    )
    .unwrap_or_else(|e| {
        panic!("fmi3DoStep(currentCommunicationPoint = {t}, communicationStepSize = {h}): {e}")
    });
    s
}

/// A Co-Simulation instance, `start_position` set in Instantiated, initialized for start 0
/// and `stop` (with `event_mode_used`, the initial Event Mode is left for Step Mode).
fn initialized(
    import: &Fmi3Import,
    prefix: &str,
    event_mode_used: bool,
    early_return_allowed: bool,
    start_position: Option<f64>,
    stop: f64,
) -> InstanceCS {
    let mut inst = import
        .instantiate_cs(
            &unique_name(prefix),
            false,
            false,
            event_mode_used,
            early_return_allowed,
            &[],
        )
        .expect("fmi3InstantiateCoSimulation");
    if let Some(x0) = start_position {
        inst.set_float64(&[vr::TRAMCAR_START_POSITION], &[x0])
            .expect("fmi3SetFloat64(tramcar.startPosition)");
    }
    Common::enter_initialization_mode(
        &mut inst,
        Some(MODEL_INFO.default_tolerance),
        0.0,
        Some(stop),
    )
    .expect("fmi3EnterInitializationMode");
    Common::exit_initialization_mode(&mut inst).expect("fmi3ExitInitializationMode");
    if event_mode_used {
        let mut flags = EventFlags::default();
        Common::update_discrete_states(&mut inst, &mut flags).expect("fmi3UpdateDiscreteStates");
        assert!(!flags.discrete_states_need_update && !flags.terminate_simulation);
        inst.enter_step_mode().expect("fmi3EnterStepMode");
    }
    inst
}

#[test]
fn fmi3_model_description_as_the_importer_reads_it() {
    let import = import3();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.model_name, "TramcarBrake");
    assert_eq!(md.instantiation_token, INSTANTIATION_TOKEN);
    let cs = md.co_simulation.as_ref().expect("a CoSimulation element");
    assert_eq!(cs.model_identifier, "TramcarBrake");
    assert_eq!(cs.has_event_mode, Some(true));
    assert_eq!(cs.might_return_early_from_do_step, Some(true));
    let me = md.model_exchange.as_ref().expect("a ModelExchange element");
    assert_eq!(me.model_identifier, "TramcarBrake");
    let de = md.default_experiment.as_ref().expect("DefaultExperiment");
    assert_eq!((de.start_time, de.stop_time), (Some(0.0), Some(10.0)));
    assert_eq!(de.step_size, Some(0.01));
    // the FMU's own text: read as it is, or refused by fmi-schema 0.8.0 only for standard
    // FMI 3.0 attributes it does not know (the text above differs from it only there)
    let (_, changed) = readable_by_fmi_0_8(generated::MODEL_DESCRIPTION_FMI3);
    eprintln!("changed for fmi-schema 0.8.0: {changed:?}");
    for (tag, field) in &changed {
        assert!(
            UNKNOWN_TO_FMI_SCHEMA_0_8.contains(&(tag.as_str(), field.as_str())),
            "<{tag} {field}=...> is refused by fmi-schema 0.8.0"
        );
    }
}

/// The default experiment through both importers, steps of 0.01 s to 10 s: the same figures
/// to the last bit.
#[test]
fn fmi3_co_simulation_equals_fmi2_bit_for_bit() {
    let (t0, stop, h): (f64, f64, f64) = (0.0, 10.0, 0.01);
    let n = ((stop - t0) / h).round() as usize;

    let import = import3();
    let mut inst = initialized(&import, "fmi3-cs", false, false, None, stop);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        let s = do_step(&mut inst, t, h);
        assert!(
            !s.early_return && !s.event_handling_needed && !s.terminate_simulation,
            "{s:?} at {t}"
        );
    }
    let fmi3 = (
        float64(&mut inst, vr::BRAKING_DISTANCE),
        float64(&mut inst, vr::PEAK_ROPE_FORCE),
        float64(&mut inst, vr::ARREST_TIME),
        boolean(&mut inst, vr::ARRESTED),
    );
    Common::terminate(&mut inst).expect("fmi3Terminate");

    use fmi::fmi2::instance::{CoSimulation as _, Common as _};
    let import2 = import2();
    let mut inst2 = import2
        .instantiate_cs(&unique_name("fmi2-cs"), false, false)
        .expect("fmi2Instantiate");
    inst2
        .setup_experiment(Some(MODEL_INFO.default_tolerance), t0, Some(stop))
        .unwrap();
    inst2.enter_initialization_mode().unwrap();
    inst2.exit_initialization_mode().unwrap();
    for k in 0..n {
        let t = t0 + k as f64 * h;
        inst2
            .do_step(t, h, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep at {t}: {e}"));
    }
    let real = |inst2: &mut fmi::fmi2::instance::Instance<fmi::CS>, r: u32| {
        let mut v = [f64::NAN];
        inst2.get_real(&[r], &mut v).expect("fmi2GetReal");
        v[0]
    };
    let mut arrested2 = [-1];
    inst2.get_boolean(&[vr::ARRESTED], &mut arrested2).unwrap();
    let fmi2 = (
        real(&mut inst2, vr::BRAKING_DISTANCE),
        real(&mut inst2, vr::PEAK_ROPE_FORCE),
        real(&mut inst2, vr::ARREST_TIME),
        arrested2[0] != 0,
    );

    assert!(fmi3.3, "the car is arrested within 10 s");
    assert!(fmi3.0 > 0.0 && fmi3.1 > 0.0 && fmi3.2 > 0.0, "{fmi3:?}");
    for (name, a, b) in [
        ("brakingDistance", fmi3.0, fmi2.0),
        ("peakRopeForce", fmi3.1, fmi2.1),
        ("arrestTime", fmi3.2, fmi2.2),
    ] {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}: FMI 3.0 {a:e} vs FMI 2.0 {b:e}"
        );
    }
    assert_eq!(fmi3.3, fmi2.3, "arrested");
}

/// The time at which `tramcar.position` crosses 0 (the impact) with `start_position`, found
/// by bisection over single steps from 0 of fresh instances without early return.
fn position_crossing_time(
    import: &Fmi3Import,
    start_position: f64,
    mut lo: f64,
    mut hi: f64,
) -> (f64, f64) {
    let position_at = |t: f64| {
        let mut inst = initialized(
            import,
            "fmi3-crossing",
            false,
            false,
            Some(start_position),
            10.0,
        );
        if t > 0.0 {
            do_step(&mut inst, 0.0, t);
        }
        float64(&mut inst, vr::TRAMCAR_POSITION)
    };
    assert!(position_at(lo) < 0.0 && position_at(hi) > 0.0);
    while hi - lo > 1e-14 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if position_at(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}

/// One early return: where the step began, what it reported, outputs at the early return.
#[derive(Debug)]
struct EarlyReturn {
    step_start: f64,
    step: Step,
    position: f64,
    arrested: bool,
    arrest_time: f64,
    /// `arrested` after the event handling (Event Mode, Step Mode again).
    arrested_after: bool,
}

#[test]
fn fmi3_early_return_at_the_impact_and_at_the_first_stop() {
    let (x0, stop, h): (f64, f64, f64) = (-2.0, 10.0, 0.5);
    let import = import3();
    let mut inst = initialized(&import, "fmi3-early", true, true, Some(x0), stop);
    let mut t = 0.0;
    let mut early = Vec::<EarlyReturn>::new();
    let mut steps = 0;
    while stop - t > 1e-12 {
        steps += 1;
        assert!(steps < 1000, "no end of the steps: {early:?}");
        let step_start = t;
        let s = do_step(&mut inst, t, h.min(stop - t));
        assert!(!s.terminate_simulation, "{s:?} from {t}");
        if s.early_return {
            assert!(
                s.last_successful_time > t && s.last_successful_time <= t + h,
                "{s:?} from {t}"
            );
            early.push(EarlyReturn {
                step_start,
                step: s,
                position: float64(&mut inst, vr::TRAMCAR_POSITION),
                arrested: boolean(&mut inst, vr::ARRESTED),
                arrest_time: float64(&mut inst, vr::ARREST_TIME),
                arrested_after: false,
            });
            Common::enter_event_mode(&mut inst).expect("fmi3EnterEventMode");
            let mut flags = EventFlags::default();
            Common::update_discrete_states(&mut inst, &mut flags)
                .expect("fmi3UpdateDiscreteStates");
            assert!(!flags.terminate_simulation, "{flags:?}");
            inst.enter_step_mode().expect("fmi3EnterStepMode");
            early.last_mut().unwrap().arrested_after = boolean(&mut inst, vr::ARRESTED);
            t = s.last_successful_time;
        } else {
            assert!(!s.event_handling_needed, "{s:?} from {t}");
            assert_eq!(
                s.last_successful_time,
                t + h.min(stop - t),
                "{s:?} from {t}"
            );
            t = s.last_successful_time;
        }
    }
    let distance = float64(&mut inst, vr::BRAKING_DISTANCE);
    let arrested = boolean(&mut inst, vr::ARRESTED);
    eprintln!("early returns: {early:#?}");

    // the first early return: at the impact, in the first step
    let first = early.first().expect("an early return");
    assert_eq!(first.step_start, 0.0, "{first:?}");
    assert!(
        first.step.early_return && first.step.event_handling_needed,
        "{first:?}"
    );
    let t_impact = first.step.last_successful_time;
    assert!(t_impact > 0.0 && t_impact <= 0.5, "{first:?}");
    assert!(
        first.position.abs() <= 1e-9,
        "tramcar.position = {:e} at the first early return",
        first.position
    );
    assert!(!first.arrested);
    let (lo, hi) = position_crossing_time(&import, x0, 0.0, 0.5);
    assert!(
        t_impact >= lo - 1e-12 && t_impact <= hi + 1e-12,
        "early return at {t_impact:.17} s, tramcar.position crosses 0 in [{lo:.17}, {hi:.17}] s"
    );

    // a second early return: at the first stop of the car (arrestTime, the time from the
    // impact to that stop, is the time of this early return less the impact time), after
    // which the car is arrested
    assert!(early.len() >= 2, "{early:?}");
    let second = &early[1];
    assert!(
        second.step.early_return && second.step.event_handling_needed,
        "{second:?}"
    );
    assert!(!first.arrested_after, "{first:?}");
    assert!(
        (second.arrest_time - (second.step.last_successful_time - t_impact)).abs() <= 1e-12,
        "arrestTime {} at the second early return at {} s, impact at {t_impact} s",
        second.arrest_time,
        second.step.last_successful_time
    );
    assert!(second.arrest_time > 0.0);
    // Observed (fmi-layer 0.1.0): the car is not yet `arrested` at this first stop, it rocks
    // back and forth; `arrested` turns true inside the step 2.8839... -> 3.3839... s, which
    // does not return early (no third early return in the run).
    assert!(!second.arrested && !second.arrested_after, "{second:?}");
    assert_eq!(early.len(), 2, "{early:?}");
    assert!(arrested, "arrested at the end");

    // the same figure as a run without early return
    let mut plain = initialized(&import, "fmi3-plain", false, false, Some(x0), stop);
    let mut t = 0.0;
    while stop - t > 1e-12 {
        let s = do_step(&mut plain, t, h.min(stop - t));
        assert!(!s.early_return, "{s:?}");
        t = s.last_successful_time;
    }
    let plain_distance = float64(&mut plain, vr::BRAKING_DISTANCE);
    assert!(plain_distance > 0.0);
    assert_eq!(
        distance.to_bits(),
        plain_distance.to_bits(),
        "brakingDistance with early return {distance:e} vs without {plain_distance:e}"
    );
}

#[test]
fn fmi3_refuses_a_wrong_token_and_an_out_of_range_parameter() {
    common::capture_logs();
    let right = &readable_model_description();
    let wrong_token = "{00000000-0000-0000-0000-000000000000}";
    assert!(right.contains(INSTANTIATION_TOKEN));
    let wrong = right.replace(INSTANTIATION_TOKEN, wrong_token);
    let import_wrong = fmi::import::new::<_, Fmi3Import>(Cursor::new(assembled_fmu3(&wrong)))
        .expect("import the FMU with the wrong token");
    assert_eq!(
        import_wrong.model_description().instantiation_token,
        wrong_token
    );
    let cs = import_wrong.instantiate_cs(
        &unique_name("fmi3-wrong-token"),
        false,
        true,
        false,
        false,
        &[],
    );
    assert!(
        matches!(cs, Err(fmi::Error::Instantiation)),
        "fmi3InstantiateCoSimulation with instantiationToken {wrong_token}: {:?}",
        cs.err()
    );
    let me = import_wrong.instantiate_me(&unique_name("fmi3-wrong-token-me"), false, true);
    assert!(
        matches!(me, Err(fmi::Error::Instantiation)),
        "fmi3InstantiateModelExchange with instantiationToken {wrong_token}: {:?}",
        me.err()
    );
    // the same assembled FMU with the right token instantiates
    let import_right =
        fmi::import::new::<_, Fmi3Import>(Cursor::new(assembled_fmu3(right))).unwrap();
    let mut inst = import_right
        .instantiate_cs(&unique_name("fmi3-range"), false, true, false, false, &[])
        .expect("fmi3InstantiateCoSimulation with the right token");

    // Instantiated: tramcar.mass = -1 is outside [1, 1e6] kg
    assert_eq!(
        inst.set_float64(&[vr::TRAMCAR_MASS], &[-1.0]),
        Err(Fmi3Error::Error)
    );
    assert!(
        messages("logStatusError")
            .iter()
            .any(|(_, m)| m.contains("tramcar.mass") && m.contains("outside its range")),
        "no logStatusError message about tramcar.mass: {:?}",
        messages("logStatusError")
    );
    assert_eq!(
        inst.set_float64(&[vr::TRAMCAR_MASS], &[f64::NAN]),
        Err(Fmi3Error::Error)
    );
    // the refused values were not taken (values are read in Initialization Mode)
    Common::enter_initialization_mode(&mut inst, None, 0.0, Some(1.0))
        .expect("fmi3EnterInitializationMode after the refused calls");
    assert_eq!(float64(&mut inst, vr::TRAMCAR_MASS), 3000.0);
    assert_eq!(
        inst.set_float64(&[vr::TRAMCAR_MASS], &[-1.0]),
        Err(Fmi3Error::Error),
        "Initialization Mode"
    );
    inst.set_float64(&[vr::TRAMCAR_MASS], &[3500.0])
        .expect("a mass in range");
    assert_eq!(float64(&mut inst, vr::TRAMCAR_MASS), 3500.0);
}

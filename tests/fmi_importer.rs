//! The FMU through a real importer, the `fmi` crate (0.8): target/fmu/TramcarBrake.fmu when the
//! packager has built it for this build (same GUID), else an FMU assembled here from the
//! cdylib of this test run and the generated modelDescription.xml.

mod common;

use std::io::Cursor;

use common::{messages, unique_name, GUID};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance, ModelExchange};
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiImport, FmiStatus};
use fmi::{EventFlags, CS, ME};

/// The packaged FMU if it belongs to this build (same GUID), else the assembled one.
fn import() -> Fmi2Import {
    common::capture_logs();
    let packaged =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmu/TramcarBrake.fmu");
    if let Ok(bytes) = std::fs::read(&packaged) {
        if let Ok(import) = fmi::import::new::<_, Fmi2Import>(Cursor::new(bytes)) {
            if import.model_description().guid == GUID {
                return import;
            }
        }
    }
    fmi::import::new::<_, Fmi2Import>(Cursor::new(common::assembled_fmu2()))
        .expect("import the FMU")
}

fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .value_reference
}

fn real(inst: &mut Instance<CS>, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    inst.get_real(&[vr], &mut v).expect("fmi2GetReal");
    v[0]
}

fn boolean(inst: &mut Instance<CS>, vr: u32) -> bool {
    let mut v = [-1];
    inst.get_boolean(&[vr], &mut v).expect("fmi2GetBoolean");
    v[0] != 0
}

/// The figures an engineer reads at the end of the default experiment.
const FIGURES: [&str; 7] = [
    "brakingDistance",
    "peakRopeForce",
    "arrestTime",
    "absorber.absorbedEnergy",
    "tramcar.position",
    "rope.payout",
    "peakDeceleration",
];

/// Run the default experiment with communication step `h`; the figures at the stop time.
fn default_experiment(import: &Fmi2Import, h: f64) -> (Vec<f64>, bool, f64) {
    let md = import.model_description();
    let de = md.default_experiment.as_ref().expect("DefaultExperiment");
    let (start, stop) = (de.start_time(), de.stop_time());
    let name = unique_name("importer");
    let mut inst = import
        .instantiate_cs(&name, false, true)
        .expect("instantiate");
    inst.setup_experiment(Some(de.tolerance()), start, Some(stop))
        .unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let n = ((stop - start) / h).round() as usize;
    for k in 0..n {
        let t = start + k as f64 * h;
        inst.do_step(t, h, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep at {t}: {e}"));
    }
    let figures = FIGURES
        .iter()
        .map(|f| real(&mut inst, vr(import, f)))
        .collect();
    let arrested = boolean(&mut inst, vr(import, "arrested"));
    let preload = real(&mut inst, vr(import, "rope.preload"));
    inst.terminate().unwrap();
    (figures, arrested, preload)
}

#[test]
fn model_description_as_the_importer_reads_it() {
    let import = import();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.guid, GUID);
    let cs = md.co_simulation.as_ref().expect("a CoSimulation element");
    assert_eq!(cs.model_identifier, "TramcarBrake");
    let me = md.model_exchange.as_ref().expect("a ModelExchange element");
    assert_eq!(me.model_identifier, "TramcarBrake");
    assert_eq!(md.num_event_indicators(), 14);
    assert_eq!(md.num_states(), 11);
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!((de.start_time(), de.stop_time()), (0.0, 10.0));
    assert_eq!(de.step_size(), Some(0.01));
}

#[test]
fn default_experiment_is_physically_sane_and_independent_of_the_step_size() {
    let import = import();
    let (fine, arrested, preload) = default_experiment(&import, 0.01);
    let (coarse, arrested_coarse, _) = default_experiment(&import, 0.05);
    assert!(
        arrested && arrested_coarse,
        "the car is arrested within the default experiment"
    );
    let [distance, peak_force, arrest_time, energy, ..] = fine[..] else {
        unreachable!()
    };
    assert!(distance > 0.0, "braking distance {distance}");
    assert!(
        peak_force > preload,
        "peak rope force {peak_force} N vs preload {preload} N"
    );
    assert!(
        arrest_time > 0.0 && arrest_time < 10.0,
        "arrest time {arrest_time}"
    );
    assert!(energy > 0.0);
    for ((name, a), b) in FIGURES.iter().zip(&fine).zip(&coarse) {
        let rel = (a - b).abs() / a.abs().max(1e-300);
        assert!(
            rel < 1e-9,
            "{name}: {a} (h = 0.01) vs {b} (h = 0.05), relative difference {rel:e}"
        );
    }
}

#[test]
fn refusals_reach_the_importer_with_a_message() {
    let import = import();
    let name = unique_name("importer-refusals");
    let mut inst = import.instantiate_cs(&name, false, false).unwrap();
    let mass = vr(&import, "tramcar.mass");
    let logged = |needle: &str| {
        let m = messages(&name);
        assert!(
            m.last().is_some_and(|(_, text)| text.contains(needle)),
            "no message with {needle:?}: {m:?}"
        );
    };
    assert!(matches!(
        inst.set_real(&[mass], &[f64::NAN]),
        Err(Fmi2Error::Error)
    ));
    logged("tramcar.mass (vr 0) = NaN is not a finite number");
    assert!(matches!(
        inst.set_real(&[mass], &[-1.0]),
        Err(Fmi2Error::Error)
    ));
    logged("outside its range [1, 1000000] kg");
    assert!(matches!(
        inst.set_real(&[12345], &[1.0]),
        Err(Fmi2Error::Error)
    ));
    logged("value reference 12345 does not exist");
    let count = vr(&import, "absorber.count");
    assert!(matches!(
        inst.set_integer(&[count], &[101]),
        Err(Fmi2Error::Error)
    ));
    logged("absorber.count (vr 7) = 101 is outside its range [1, 100]");
    let arrested = vr(&import, "arrested");
    assert!(matches!(
        inst.set_boolean(&[arrested], &[1]),
        Err(Fmi2Error::Error)
    ));
    logged("cannot set arrested (vr 45) to 1: it is an output");
    assert!(matches!(
        inst.set_string(&[mass], &[std::ffi::CString::new("heavy").unwrap()]),
        Err(Fmi2Error::Error)
    ));
    logged("tramcar.mass (vr 0) is a Real variable, not a String");
    inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    assert!(matches!(
        inst.do_step(0.0, 0.1, true),
        Err(Fmi2Error::Error)
    ));
    logged("fmi2DoStep: not allowed in state instantiated");
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert!(matches!(
        inst.set_real(&[mass], &[3500.0]),
        Err(Fmi2Error::Error)
    ));
    logged("fixed parameter");
    assert!(matches!(
        inst.do_step(0.5, 0.1, true),
        Err(Fmi2Error::Error)
    ));
    logged("currentCommunicationPoint = 0.5 is not the instance's time 0");
    assert!(matches!(
        inst.do_step(0.0, -0.1, true),
        Err(Fmi2Error::Error)
    ));
    logged("communicationStepSize = -0.1");
    assert!(matches!(
        inst.do_step(0.0, 0.0, true),
        Err(Fmi2Error::Error)
    ));
    logged("communicationStepSize = 0: the step size must be a finite number > 0");
    let force = vr(&import, "externalForce");
    assert!(matches!(
        inst.set_real(&[force], &[f64::NAN]),
        Err(Fmi2Error::Error)
    ));
    logged("externalForce (vr 30) = NaN is not a finite number");
    assert!(matches!(
        inst.do_step(0.0, 1.5, true),
        Err(Fmi2Error::Error)
    ));
    logged("stopTime = 1");
    // nothing was lost: the run goes on as one without the refused calls
    inst.do_step(0.0, 0.5, true).unwrap();
    assert_eq!(real(&mut inst, mass), 3000.0);
    assert!(inst.last_successful_time().unwrap() == 0.5);
    let mut clean = import
        .instantiate_cs(&unique_name("importer-clean"), false, false)
        .unwrap();
    clean.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    clean.enter_initialization_mode().unwrap();
    clean.exit_initialization_mode().unwrap();
    clean.do_step(0.0, 0.5, true).unwrap();
    for name in FIGURES {
        let r = vr(&import, name);
        assert_eq!(
            real(&mut inst, r).to_bits(),
            real(&mut clean, r).to_bits(),
            "{name}"
        );
    }
}

#[test]
fn state_save_restore_and_serialization_through_the_importer() {
    let import = import();
    let mut inst = import
        .instantiate_cs(&unique_name("importer-state"), false, false)
        .unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let outputs: Vec<u32> = FIGURES.iter().map(|f| vr(&import, f)).collect();
    let mut t = 0.0;
    for _ in 0..25 {
        inst.do_step(t, 0.01, true).unwrap();
        t += 0.01;
    }
    let saved = inst.get_fmu_state().unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    let run = |inst: &mut Instance<CS>| -> Vec<u64> {
        let mut t = t;
        let mut bits = vec![];
        for _ in 0..100 {
            inst.do_step(t, 0.02, true).unwrap();
            t += 0.02;
            let mut v = vec![0.0; outputs.len()];
            inst.get_real(&outputs, &mut v).unwrap();
            bits.extend(v.iter().map(|x| x.to_bits()));
        }
        bits
    };
    let first = run(&mut inst);
    inst.set_fmu_state(&saved).ok().unwrap();
    let second = run(&mut inst);
    assert_eq!(first, second, "restored state continues bit for bit");
    let mut other = import
        .instantiate_cs(&unique_name("importer-state-b"), false, false)
        .unwrap();
    let restored = other.deserialize_fmu_state(&bytes).unwrap();
    other.set_fmu_state(&restored).ok().unwrap();
    assert_eq!(
        run(&mut other),
        first,
        "deserialized state continues bit for bit"
    );
    let mut corrupted = bytes.clone();
    let mid = corrupted.len() / 2;
    corrupted[mid] ^= 1;
    assert!(matches!(
        other.deserialize_fmu_state(&corrupted),
        Err(Fmi2Error::Error)
    ));
    assert!(matches!(
        other.deserialize_fmu_state(&bytes[..bytes.len() - 1]),
        Err(Fmi2Error::Error)
    ));
}

/// The default experiment up to the first stop of the car through the importer's Model
/// Exchange instance: explicit Euler steps, events at the step ends.
#[test]
fn model_exchange_through_the_importer_stops_the_car_as_co_simulation_does() {
    let import = import();
    let md = import.model_description();
    let (nx, nz) = (md.num_states(), md.num_event_indicators());
    let name = unique_name("importer-me");
    let mut inst: Instance<ME> = import
        .instantiate_me(&name, false, false)
        .expect("instantiate Model Exchange");
    inst.setup_experiment(Some(1e-8), 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut flags = EventFlags::default();
    ModelExchange::new_discrete_states(&mut inst, &mut flags).unwrap();
    assert!(!flags.discrete_states_need_update && !flags.terminate_simulation);
    ModelExchange::enter_continuous_time_mode(&mut inst).unwrap();
    let (mut x, mut dx, mut z) = (vec![0.0; nx], vec![0.0; nx], vec![0.0; nz]);
    let h = 1e-4;
    let mut events = 0;
    for k in 1..=10_000 {
        ModelExchange::get_continuous_states(&mut inst, &mut x).unwrap();
        ModelExchange::get_derivatives(&mut inst, &mut dx).unwrap();
        ModelExchange::set_time(&mut inst, k as f64 * h).unwrap();
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += h * di;
        }
        ModelExchange::set_continuous_states(&mut inst, &x).unwrap();
        assert!(ModelExchange::get_event_indicators(&mut inst, &mut z).unwrap());
        let (mut enter, mut terminate) = (true, true);
        ModelExchange::completed_integrator_step(&mut inst, true, &mut enter, &mut terminate)
            .unwrap();
        assert!(!enter && !terminate);
        if z[..nz - 1].iter().any(|&zi| zi <= 0.0) {
            events += 1;
            ModelExchange::enter_event_mode(&mut inst).unwrap();
            ModelExchange::new_discrete_states(&mut inst, &mut flags).unwrap();
            ModelExchange::enter_continuous_time_mode(&mut inst).unwrap();
        }
    }
    let get = |inst: &mut Instance<ME>, n: &str| {
        let mut v = [f64::NAN];
        inst.get_real(&[vr(&import, n)], &mut v).unwrap();
        v[0]
    };
    let (distance, arrest_time) = (
        get(&mut inst, "brakingDistance"),
        get(&mut inst, "arrestTime"),
    );
    inst.terminate().unwrap();
    assert!(events >= 4, "{events} events");
    // the Co-Simulation figures of the same experiment
    let (cs, _, _) = default_experiment(&import, 0.01);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(arrest_time > 0.0, "the car has stopped within 1 s");
    assert!(rel(distance, cs[0]) < 2e-3, "{distance} vs {}", cs[0]);
    assert!(rel(arrest_time, cs[2]) < 2e-3, "{arrest_time} vs {}", cs[2]);
}

//! Writes the committed seed corpus of the fuzz targets (fuzz/corpus/): serialized states of
//! real runs (both standards, Co-Simulation and Model Exchange, before, during and after the
//! arrest) and programs of FMI calls that make well-formed runs. Run from the repository root:
//! `cargo run --manifest-path fuzz/Cargo.toml --example make_seeds` (no sanitizer needed).

use harness::{instantiate, serialized, Kind};
use std::path::Path;
use tramcar_brake as fmu;

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    let states = root.join("serialized_state");
    // ---- serialized states of real runs
    for (kind, tag) in [
        (Kind::Fmi2Cs, "fmi2cs"),
        (
            Kind::Fmi3Cs {
                early_return: false,
                event_mode: false,
            },
            "fmi3cs",
        ),
        (Kind::Fmi2Me, "fmi2me"),
        (Kind::Fmi3Me, "fmi3me"),
    ] {
        let slot = instantiate(kind, c"seed").expect("instantiates");
        let c = slot.c;
        let fmi3 = matches!(kind, Kind::Fmi3Cs { .. } | Kind::Fmi3Me);
        let me = matches!(kind, Kind::Fmi2Me | Kind::Fmi3Me);
        write(
            &states,
            &format!("{tag}-instantiated"),
            &[&[0u8][..], &serialized(&slot).unwrap()].concat(),
        );
        // SAFETY: a live instance, valid arguments.
        unsafe {
            if fmi3 {
                fmu::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0);
                fmu::fmi3ExitInitializationMode(c);
            } else {
                fmu::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
                fmu::fmi2EnterInitializationMode(c);
                fmu::fmi2ExitInitializationMode(c);
            }
            if me {
                if fmi3 {
                    fmu::fmi3EnterContinuousTimeMode(c);
                } else {
                    fmu::fmi2EnterContinuousTimeMode(c);
                }
            }
        }
        let times = [0.0, 0.05, 0.3, 0.8, 1.5, 3.0, 20.0];
        let mut now = 0.0f64;
        for (k, &t) in times.iter().enumerate() {
            // SAFETY: as above.
            unsafe {
                if t > now {
                    if me {
                        // a crude explicit Euler master, enough to move the states
                        let n = 11;
                        let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
                        let steps = ((t - now) / 1e-3).ceil() as usize;
                        let h = (t - now) / steps as f64;
                        for j in 1..=steps.min(200) {
                            if fmi3 {
                                fmu::fmi3GetContinuousStates(c, x.as_mut_ptr(), n);
                                fmu::fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), n);
                            } else {
                                fmu::fmi2GetContinuousStates(c, x.as_mut_ptr(), n);
                                fmu::fmi2GetDerivatives(c, dx.as_mut_ptr(), n);
                            }
                            for i in 0..n {
                                x[i] += h * dx[i];
                            }
                            let tt = now + h * j as f64;
                            if fmi3 {
                                fmu::fmi3SetTime(c, tt);
                                fmu::fmi3SetContinuousStates(c, x.as_ptr(), n);
                            } else {
                                fmu::fmi2SetTime(c, tt);
                                fmu::fmi2SetContinuousStates(c, x.as_ptr(), n);
                            }
                        }
                    } else if fmi3 {
                        let (mut a, mut b, mut e, mut l) = (false, false, false, 0.0);
                        fmu::fmi3DoStep(c, now, t - now, true, &mut a, &mut b, &mut e, &mut l);
                    } else {
                        fmu::fmi2DoStep(c, now, t - now, 1);
                    }
                    now = t;
                }
            }
            if let Some(bytes) = serialized(&slot) {
                write(
                    &states,
                    &format!("{tag}-{k}"),
                    &[&[(k as u8) << 2][..], &bytes].concat(),
                );
            }
        }
    }
    // ---- programs of calls (see harness::call_program for the encoding)
    let programs = root.join("call_program");
    // instantiate (slot, op 0, kind, no hostility)
    let inst = |slot: u8, kind: u8| vec![slot, 0, kind, 0];
    // an op on a slot: slot, op, the own-instance selector, then its argument bytes
    let op = |slot: u8, op: u8, args: &[u8]| [&[slot, op, 1][..], args].concat();
    let mut cs2 = inst(0, 0);
    cs2.extend(op(0, 2, &[0, 0, 0, 0, 0])); // setup: no tolerance, start 0, no stop
    cs2.extend(op(0, 3, &[]));
    cs2.extend(op(0, 4, &[]));
    for _ in 0..12 {
        cs2.extend(op(0, 27, &[1, 3, 1])); // DoStep(time, 0.1)
    }
    cs2.extend(op(0, 18, &[0, 1])); // GetFMUstate (new)
    cs2.extend(op(0, 21, &[3, 0, 1, 1, 0])); // serialize it, read it back
    cs2.extend(op(0, 27, &[1, 14, 1])); // DoStep(time, 1e12)
    cs2.extend(op(0, 19, &[3, 0])); // SetFMUstate
    cs2.extend(op(0, 7, &[2, 3, 40, 1, 1])); // GetReal of everything
    write(&programs, "fmi2-cs-run", &cs2);
    let mut cs3 = inst(1, 2 | 8);
    cs3.extend(op(1, 2, &[0, 0, 0, 0, 0]));
    cs3.extend(op(1, 3, &[]));
    for _ in 0..12 {
        cs3.extend(op(1, 26, &[1, 3, 1, 1]));
    }
    cs3.extend(op(1, 18, &[0, 1]));
    cs3.extend(op(1, 21, &[3, 0, 1, 1, 0]));
    cs3.extend(op(1, 16, &[3, 40, 1, 1]));
    cs3.extend(op(1, 26, &[1, 5, 1, 1])); // DoStep(time, 1e300)
    write(&programs, "fmi3-cs-run", &cs3);
    let mut me2 = inst(0, 1);
    me2.extend(op(0, 2, &[0, 0, 0, 0, 0]));
    me2.extend(op(0, 3, &[]));
    me2.extend(op(0, 4, &[]));
    me2.extend(op(0, 35, &[]));
    for _ in 0..6 {
        me2.extend(op(0, 37, &[3])); // SetTime(0.1)
        me2.extend(op(0, 39, &[0, 2, 1])); // GetDerivatives
        me2.extend(op(0, 39, &[1, 2, 1])); // GetEventIndicators
        me2.extend(op(0, 36, &[1, 1])); // CompletedIntegratorStep
    }
    me2.extend(op(0, 38, &[2, 1, 5, 0, 5])); // SetContinuousStates(1e300 ...)
    me2.extend(op(0, 37, &[5])); // SetTime(1e300)
    me2.extend(op(0, 7, &[2, 3, 40, 1, 1]));
    me2.extend(op(0, 33, &[]));
    me2.extend(op(0, 34, &[1]));
    write(&programs, "fmi2-me-run", &me2);
    let mut me3 = inst(1, 4);
    me3.extend(op(1, 2, &[0, 0, 0, 0, 0]));
    me3.extend(op(1, 3, &[]));
    me3.extend(op(1, 32, &[]));
    for _ in 0..6 {
        me3.extend(op(1, 34, &[3]));
        me3.extend(op(1, 36, &[0, 2, 1]));
        me3.extend(op(1, 36, &[1, 2, 1]));
        me3.extend(op(1, 33, &[1, 1]));
    }
    me3.extend(op(1, 4, &[]));
    me3.extend(op(1, 31, &[1]));
    me3.extend(op(1, 16, &[3, 40, 7, 1])); // dependencies with nDependencies = SIZE_MAX
    write(&programs, "fmi3-me-run", &me3);
    let mut both = [cs2.clone(), me3.clone()].concat();
    both.extend(op(0, 13, &[2, 3, 5, 1, 11])); // SetReal(inf)
    write(&programs, "two-instances", &both);
    println!("seeds written under {}", root.display());
}

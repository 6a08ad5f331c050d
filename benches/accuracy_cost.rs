//! The accuracy-cost curve of the physics core: for relative tolerances 1e-4 .. 1e-12, the
//! default arrest (0 -> 10 s in one `advance_to`) against a reference run at the tightest
//! tolerance the integrator accepts (1e-14), with the work counters of `Arrest::stats()` and the
//! median time per arrest.
//!
//!   cargo bench --bench accuracy_cost            # writes bench/accuracy_cost.csv
//!   BENCH_EVENTS=1 cargo bench --bench accuracy_cost   # also prints the default run's events
//!
//! Then `.venv-bench/bin/python bench/accuracy_cost_plot.py` draws bench/accuracy_cost.png.
//! The CSV also carries the outputs compare.py compares SciPy with (the rows of the grid).

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;
use tramcar_brake::physics::{Arrest, Params};

const T_END: f64 = 10.0;
const REFERENCE_RTOL: f64 = 1e-14;

struct Run {
    braking_distance: f64,
    peak_rope_force: f64,
    arrest_time: f64,
    peak_deceleration: f64,
    energy_residual: f64,
    rhs: u64,
    accepted: u64,
    rejected: u64,
    events: u64,
    closed_form: u64,
}

fn run(params: Params, rtol: f64, log: &mut dyn FnMut(std::fmt::Arguments<'_>)) -> Run {
    let mut a = Arrest::new(params, rtol).expect("valid parameters");
    a.advance_to(T_END, log).expect("the arrest runs");
    let o = a.outputs();
    assert!(o.arrested, "not arrested at {T_END} s (rtol {rtol})");
    let s = a.stats();
    Run {
        braking_distance: o.braking_distance,
        peak_rope_force: o.peak_rope_force,
        arrest_time: o.arrest_time,
        peak_deceleration: o.peak_deceleration,
        energy_residual: a.energy().residual(),
        rhs: s.rhs_evaluations,
        accepted: s.accepted_steps,
        rejected: s.rejected_steps,
        events: s.events,
        closed_form: s.closed_form_segments,
    }
}

/// Median wall time of one complete arrest (construction included), in nanoseconds.
fn median_ns(params: Params, rtol: f64) -> f64 {
    // enough repetitions for ~0.2 s per tolerance, at least 5
    let t0 = Instant::now();
    black_box(run(params, rtol, &mut |_| {}));
    let once = t0.elapsed().as_secs_f64();
    let reps = ((0.2 / once) as usize).clamp(5, 2001);
    let mut ns: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            black_box(run(black_box(params), rtol, &mut |_| {}));
            t.elapsed().as_nanos() as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    ns[ns.len() / 2]
}

fn rel(a: f64, reference: f64) -> f64 {
    ((a - reference) / reference).abs()
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let p = Params::default();
    if std::env::var_os("BENCH_EVENTS").is_some() {
        println!(
            "events of the default arrest at rtol {}:",
            Arrest::DEFAULT_TOLERANCE
        );
        run(p, Arrest::DEFAULT_TOLERANCE, &mut |m| println!("  {m}"));
    }
    let reference = run(p, REFERENCE_RTOL, &mut |_| {});
    let mut csv = String::from(
        "scenario,mass,velocity,rtol,braking_distance,peak_rope_force,arrest_time,peak_deceleration,\
         distance_rel_error,rope_force_rel_error,arrest_time_abs_error,energy_residual,\
         rhs_evaluations,accepted_steps,rejected_steps,events,closed_form_segments,median_ns_per_arrest\n",
    );
    let row = |csv: &mut String, name: &str, p: Params, rtol: f64, r: &Run, rf: &Run, ns: f64| {
        writeln!(
            csv,
            "{name},{},{},{rtol:e},{:.15e},{:.15e},{:.15e},{:.15e},{:.3e},{:.3e},{:.3e},{:.3e},{},{},{},{},{},{ns:.0}",
            p.mass,
            p.initial_velocity,
            r.braking_distance,
            r.peak_rope_force,
            r.arrest_time,
            r.peak_deceleration,
            rel(r.braking_distance, rf.braking_distance),
            rel(r.peak_rope_force, rf.peak_rope_force),
            (r.arrest_time - rf.arrest_time).abs(),
            r.energy_residual,
            r.rhs,
            r.accepted,
            r.rejected,
            r.events,
            r.closed_form,
        )
        .unwrap();
    };
    println!(
        "{:>7} {:>12} {:>10} {:>10} {:>7} {:>6} {:>6} {:>6} {:>10}",
        "rtol", "distance m", "rel.err", "F rel.err", "rhs", "steps", "rej", "events", "µs/arrest"
    );
    let tolerances = [
        1e-4,
        3e-5,
        1e-5,
        3e-6,
        1e-6,
        3e-7,
        1e-7,
        3e-8,
        1e-8,
        3e-9,
        1e-9,
        3e-10,
        1e-10,
        3e-11,
        1e-11,
        3e-12,
        1e-12,
        1e-13,
        REFERENCE_RTOL,
    ];
    for rtol in tolerances {
        let r = run(p, rtol, &mut |_| {});
        let ns = median_ns(p, rtol);
        println!(
            "{rtol:>7.0e} {:>12.9} {:>10.2e} {:>10.2e} {:>7} {:>6} {:>6} {:>6} {:>10.1}",
            r.braking_distance,
            rel(r.braking_distance, reference.braking_distance),
            rel(r.peak_rope_force, reference.peak_rope_force),
            r.rhs,
            r.accepted,
            r.rejected,
            r.events,
            ns / 1e3
        );
        row(&mut csv, "default", p, rtol, &r, &reference, ns);
    }
    // The grid at the default tolerance and at 1e-12, against its own 1e-14 reference.
    let mut worst: f64 = 0.0;
    for mass in [1000.0, 2000.0, 3000.0, 4000.0, 5000.0] {
        for initial_velocity in [3.0, 4.0, 5.0, 6.0, 7.0] {
            let cell = Params {
                mass,
                initial_velocity,
                ..p
            };
            let rf = run(cell, REFERENCE_RTOL, &mut |_| {});
            for rtol in [Arrest::DEFAULT_TOLERANCE, 1e-12] {
                let r = run(cell, rtol, &mut |_| {});
                if rtol == Arrest::DEFAULT_TOLERANCE {
                    worst = worst.max(rel(r.braking_distance, rf.braking_distance));
                }
                let ns = median_ns(cell, rtol);
                row(&mut csv, "grid", cell, rtol, &r, &rf, ns);
            }
        }
    }
    println!(
        "grid 5x5 at rtol {:e}: worst braking-distance relative error {worst:.2e}",
        Arrest::DEFAULT_TOLERANCE
    );
    let path = root.join("bench").join("accuracy_cost.csv");
    std::fs::write(&path, csv).expect("write bench/accuracy_cost.csv");
    println!("wrote {}", path.display());
}

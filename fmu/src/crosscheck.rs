//! The FMI Cross-Check files of the FMU (FMI Cross-Check rules 4.1, section 9.1.4 and
//! appendix B): `TramcarBrake_ref.csv` (the reference result: the time and every output at
//! every output point of the DefaultExperiment), `TramcarBrake_ref.opt` (the options it was
//! computed with) and `TramcarBrake_in.csv` (the input signal; the FMU has an input). The
//! packager writes them next to the FMU and into the FMU under `extra/`.
//!
//! CSV rules: comma separated, no separator at the end of a line, the variable names quoted in
//! the first line exactly as in modelDescription.xml, numbers unquoted as C floating-point
//! literals (here the shortest text that reads back to the same `f64`), Booleans as 0 and 1,
//! times increasing, at most 1 MB.
//!
//! Booleans are written `0` and `1` (and Integers without a decimal point), not as the Real
//! literals `0.0` and `1.0`: the Reference FMUs' fmusim (v0.0.39, `FMIParseValues`) accepts
//! only `0`, `1`, `false` and `true` for a Boolean in both standards and reads an Integer with
//! `strtol` up to the end of the cell; fmpy (`fmpy.util.read_csv`) reads every cell with
//! `float()`, so it accepts `0`/`1` and refuses `false`/`true`. `0`/`1` is therefore the one
//! spelling both read, for the FMI 2.0 and the FMI 3.0 FMU alike, which carry the same files
//! (the Rust fmusim 0.8.0 reads FMI 2.0 Booleans as 0/1 or false/true, but FMI 3.0 Booleans
//! only as `true`/`false`, with Rust's `bool` parser: see docs/importers.md).

use model_description::VarType;
use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

use crate::scenario::Trajectory;

/// The size limit of a cross-check CSV file.
pub const MAX_CSV_BYTES: usize = 1_000_000;

/// The files, as (file name, contents).
pub fn files(reference: &Trajectory) -> Result<Vec<(String, String)>, String> {
    let id = MODEL_INFO.model_identifier;
    Ok(vec![
        (format!("{id}_ref.csv"), reference_csv(reference)?),
        (format!("{id}_ref.opt"), options()),
        (format!("{id}_in.csv"), input_csv()),
    ])
}

/// A number as a C floating-point literal that reads back to the same value ("0.0", "1e-8",
/// "4.17963884828913"). Non-finite values have no literal: refused.
fn literal(x: f64) -> Result<String, String> {
    if x.is_finite() {
        // Debug of f64 is the shortest round-trip text, with a decimal point or an exponent
        Ok(format!("{x:?}"))
    } else {
        Err(format!("{x} has no C literal"))
    }
}

/// One cell of the column `name`: a Boolean of the table as `0` / `1`, an Integer as a decimal
/// integer, anything else as a floating-point literal. A Boolean that is not 0 or 1, or an
/// Integer that is not a whole number, is refused.
fn cell(name: &str, x: f64) -> Result<String, String> {
    match VARIABLES.iter().find(|v| v.name == name).map(|v| v.ty) {
        Some(VarType::Boolean) if x == 0.0 || x == 1.0 => Ok(format!("{}", x as u8)),
        Some(VarType::Boolean) => Err(format!("{x} is not a Boolean (0 or 1)")),
        Some(VarType::Integer) if x.fract() == 0.0 && x.abs() <= i32::MAX as f64 => {
            Ok(format!("{}", x as i32))
        }
        Some(VarType::Integer) => Err(format!("{x} is not an Integer")),
        _ => literal(x),
    }
}

fn header(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(",")
}

/// `<id>_ref.csv`: "time" and every output, one row per communication point.
pub fn reference_csv(reference: &Trajectory) -> Result<String, String> {
    let start = MODEL_INFO.default_start_time;
    let stop = MODEL_INFO.default_stop_time;
    let (Some(first), Some(last)) = (reference.rows.first(), reference.rows.last()) else {
        return Err("the reference run has no output point".into());
    };
    if first[0] != start || (last[0] - stop).abs() > 1e-9 * (1.0 + stop.abs()) {
        return Err(format!(
            "the reference run covers {} s to {} s, not the DefaultExperiment's {start} s to {stop} s",
            first[0], last[0]
        ));
    }
    let mut names = vec!["time"];
    names.extend(&reference.names);
    let mut out = header(&names);
    out.push('\n');
    let mut previous = f64::NEG_INFINITY;
    for row in &reference.rows {
        if row.len() != names.len() {
            return Err(format!(
                "a row of {} values for {} names",
                row.len(),
                names.len()
            ));
        }
        if row[0] <= previous {
            return Err(format!("time {} after {previous}: not increasing", row[0]));
        }
        previous = row[0];
        let cells: Result<Vec<String>, String> = row
            .iter()
            .zip(&names)
            .map(|(&x, name)| cell(name, x).map_err(|e| format!("{name} at t = {}: {e}", row[0])))
            .collect();
        out.push_str(&cells?.join(","));
        out.push('\n');
    }
    if out.len() > MAX_CSV_BYTES {
        return Err(format!(
            "the reference CSV has {} bytes, the cross-check rules allow {MAX_CSV_BYTES}",
            out.len()
        ));
    }
    Ok(out)
}

/// `<id>_ref.opt`: the DefaultExperiment the reference was computed with (StepSize is the
/// fixed communication step, RelTol the integrator's relative tolerance) and the spacing of
/// the reference points.
pub fn options() -> String {
    let m = &MODEL_INFO;
    format!(
        "StartTime, {:?}\nStopTime, {:?}\nStepSize, {:?}\nRelTol, {:?}\nOutputIntervalLength, {:?}\n",
        m.default_start_time,
        m.default_stop_time,
        m.default_step_size,
        m.default_tolerance,
        m.default_step_size
    )
}

/// `<id>_in.csv`: every input at its start value over the whole experiment (the reference
/// run sets none).
pub fn input_csv() -> String {
    let inputs: Vec<_> = VARIABLES
        .iter()
        .filter(|v| v.causality == model_description::Causality::Input)
        .collect();
    let mut names = vec!["time"];
    names.extend(inputs.iter().map(|v| v.name));
    let mut out = header(&names);
    out.push('\n');
    for t in [MODEL_INFO.default_start_time, MODEL_INFO.default_stop_time] {
        let mut row = vec![format!("{t:?}")];
        row.extend(
            inputs
                .iter()
                .map(|v| format!("{:?}", v.start.unwrap_or(0.0))),
        );
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectory(rows: Vec<Vec<f64>>) -> Trajectory {
        Trajectory {
            names: vec!["a", "b"],
            rows,
        }
    }

    #[test]
    fn literals_are_c_floating_point_literals_that_read_back() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-8,
            4.179638848289128,
            1e300,
            -2.5e-310,
        ] {
            let s = literal(x).unwrap();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.contains('.') || s.contains('e'), "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert!(literal(f64::NAN).is_err());
    }

    #[test]
    fn reference_csv_follows_the_rules() {
        let stop = MODEL_INFO.default_stop_time;
        let csv = reference_csv(&trajectory(vec![
            vec![0.0, 1.5, 0.0],
            vec![stop, -2.0, 1.0],
        ]))
        .unwrap();
        assert_eq!(
            csv,
            format!("\"time\",\"a\",\"b\"\n0.0,1.5,0.0\n{stop:?},-2.0,1.0\n")
        );
        // not the DefaultExperiment, not increasing, a NaN, a short row
        assert!(
            reference_csv(&trajectory(vec![vec![0.0, 1.0, 0.0], vec![1.0, 1.0, 0.0]])).is_err()
        );
        assert!(reference_csv(&trajectory(vec![
            vec![0.0, 1.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![stop, 1.0, 0.0]
        ]))
        .is_err());
        let e = reference_csv(&trajectory(vec![
            vec![0.0, f64::NAN, 0.0],
            vec![stop, 1.0, 0.0],
        ]))
        .unwrap_err();
        assert!(e.contains("a at t = 0"), "{e}");
        assert!(reference_csv(&trajectory(vec![vec![0.0, 1.0], vec![stop, 1.0, 0.0]])).is_err());
        assert!(reference_csv(&trajectory(vec![])).is_err());
    }

    #[test]
    fn booleans_are_written_0_and_1_as_fmusim_and_fmpy_read_them() {
        let stop = MODEL_INFO.default_stop_time;
        let t = |rows| Trajectory {
            names: vec!["arrested", "brakingDistance"],
            rows,
        };
        let csv = reference_csv(&t(vec![vec![0.0, 0.0, 0.0], vec![stop, 1.0, 1.0]])).unwrap();
        assert_eq!(
            csv,
            format!("\"time\",\"arrested\",\"brakingDistance\"\n0.0,0,0.0\n{stop:?},1,1.0\n")
        );
        let e = reference_csv(&t(vec![vec![0.0, 0.5, 0.0], vec![stop, 1.0, 1.0]])).unwrap_err();
        assert!(
            e.contains("arrested at t = 0") && e.contains("not a Boolean"),
            "{e}"
        );
        assert_eq!(cell("absorber.count", 2.0).unwrap(), "2");
        assert!(cell("absorber.count", 2.5).is_err());
    }

    #[test]
    fn options_and_input_files() {
        let opt = options();
        for key in ["StartTime", "StopTime", "StepSize", "RelTol"] {
            let line = opt
                .lines()
                .find(|l| l.starts_with(&format!("{key},")))
                .unwrap_or_else(|| panic!("{key} missing: {opt}"));
            // "Key, number": two comma-separated fields, the second a number
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 2, "{line}");
            fields[1].trim().parse::<f64>().unwrap();
        }
        assert!(opt.contains(&format!("RelTol, {:?}", MODEL_INFO.default_tolerance)));
        let input = input_csv();
        let lines: Vec<&str> = input.lines().collect();
        assert_eq!(lines[0], "\"time\",\"externalForce\"");
        assert_eq!(lines.len(), 3);
        assert!(lines[2].starts_with(&format!("{:?},", MODEL_INFO.default_stop_time)));
    }
}

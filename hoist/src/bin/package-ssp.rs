//! `cargo run --release -p hoist --bin package-ssp`: writes `target/fmu/HoistWinch.fmu` and
//! `target/fmu/fmi3/HoistWinch.fmu` (as `package-fmu` does) and the SSP 1.0 package
//! `target/fmu/HoistRunaway.ssp` with
//! `SystemStructure.ssd` (components, connectors, connections, the scenario's parameter values,
//! units, default experiment) and `resources/HoistWinch.fmu`, `resources/TramcarBrake.fmu`.
//!
//! TramcarBrake.fmu is taken from `target/fmu/` (built by `cargo run --release -p fmu --
//! --no-run`; `--build-tramcar` runs that first) or from `--tramcar-fmu PATH`.

// Shared with the other packager binary; each uses only a part of it.
#[path = "../packaging/mod.rs"]
#[allow(dead_code)]
mod packaging;

use std::path::PathBuf;
use std::process::ExitCode;

use model_description::parse_model_description;
use packaging::ssp::{ssd_xml, HOIST_RUNAWAY};
use packaging::{read_zip, write_zip, Entry};

const USAGE: &str = "\
usage: cargo run --release -p hoist --bin package-ssp -- [OPTIONS]

Writes target/fmu/HoistWinch.fmu and target/fmu/HoistRunaway.ssp (HoistWinch + TramcarBrake).

options:
  --build-tramcar       build TramcarBrake.fmu first (cargo run --release -p fmu -- --no-run)
  --tramcar-fmu PATH    take TramcarBrake.fmu from PATH (default: target/fmu/TramcarBrake.fmu)
  --platforms LIST      HoistWinch.fmu with the binaries of LIST too (`all`, or win64,darwin64),
                        as `package-fmu -- --platforms LIST`
  -h, --help            this text";

#[derive(Debug, PartialEq)]
struct Options {
    build_tramcar: bool,
    tramcar_fmu: Option<PathBuf>,
    /// The platforms of HoistWinch.fmu (linux64 first, always).
    platforms: Vec<fmu_platforms::Platform>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            build_tramcar: false,
            tramcar_fmu: None,
            platforms: vec![fmu_platforms::Platform::Linux64],
        }
    }
}

fn parse_args(args: impl Iterator<Item = String>) -> Result<Option<Options>, String> {
    let mut o = Options::default();
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--build-tramcar" => o.build_tramcar = true,
            "--tramcar-fmu" => {
                let p = args
                    .next()
                    .ok_or_else(|| format!("--tramcar-fmu needs a path\n\n{USAGE}"))?;
                o.tramcar_fmu = Some(PathBuf::from(p));
            }
            "--platforms" => {
                let list = args
                    .next()
                    .ok_or_else(|| format!("--platforms needs a list\n\n{USAGE}"))?;
                o.platforms = fmu_platforms::parse(&list)?;
            }
            "-h" | "--help" => return Ok(None),
            other => return Err(format!("unknown option `{other}`\n\n{USAGE}")),
        }
    }
    Ok(Some(o))
}

fn run(o: &Options) -> Result<(), String> {
    let root = packaging::workspace_root();
    let target = packaging::target_dir(&root);
    let out = target.join("fmu");
    if o.build_tramcar {
        packaging::cargo(&root, &["run", "--release", "-p", "fmu", "--", "--no-run"])?;
    }
    let libraries = packaging::build_libraries(&root, &o.platforms)?;
    let hoist_fmu = out.join("HoistWinch.fmu");
    packaging::fmu::write_fmu(&hoist_fmu, &libraries)?;
    println!("wrote {}", hoist_fmu.display());
    // the FMI 3.0 HoistWinch.fmu beside it (the same binaries), as package-fmu writes it
    let hoist_fmu3 = out.join("fmi3").join("HoistWinch.fmu");
    packaging::fmu::write_fmu3(&hoist_fmu3, &libraries)?;
    println!("wrote {}", hoist_fmu3.display());

    let tramcar_fmu = o
        .tramcar_fmu
        .clone()
        .unwrap_or_else(|| out.join("TramcarBrake.fmu"));
    if !tramcar_fmu.is_file() {
        return Err(format!(
            "{} does not exist: build it with `cargo run --release -p fmu -- --no-run` or pass \
             --build-tramcar",
            tramcar_fmu.display()
        ));
    }
    let tramcar_xml = read_zip(&tramcar_fmu)?
        .into_iter()
        .find(|(n, _)| n == "modelDescription.xml")
        .map(|(_, d)| d)
        .ok_or_else(|| format!("{}: no modelDescription.xml", tramcar_fmu.display()))?;
    let tramcar_xml = String::from_utf8(tramcar_xml).map_err(|_| {
        format!(
            "{}: modelDescription.xml is not UTF-8",
            tramcar_fmu.display()
        )
    })?;
    let tramcar_md = parse_model_description(&tramcar_xml)
        .map_err(|e| format!("{}: {e}", tramcar_fmu.display()))?;
    let hoist_md = parse_model_description(hoist_winch::generated::MODEL_DESCRIPTION)?;

    let mut models = Vec::new();
    let mut resources = Vec::new();
    for c in HOIST_RUNAWAY.components {
        let (md, path) = match c.fmu {
            "TramcarBrake.fmu" => (&tramcar_md, &tramcar_fmu),
            "HoistWinch.fmu" => (&hoist_md, &hoist_fmu),
            other => return Err(format!("no FMU for the component file `{other}`")),
        };
        models.push(md);
        let data =
            std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        resources.push(Entry {
            name: format!("resources/{}", c.fmu),
            data,
            mode: 0o644,
        });
    }
    let ssd = ssd_xml(&HOIST_RUNAWAY, &models)?;
    let mut entries = vec![Entry {
        name: "SystemStructure.ssd".into(),
        data: ssd.into_bytes(),
        mode: 0o644,
    }];
    entries.extend(resources);
    let ssp = out.join(format!("{}.ssp", HOIST_RUNAWAY.name));
    write_zip(&ssp, &entries)?;
    println!(
        "wrote {} (SystemStructure.ssd, resources/{})",
        ssp.display(),
        HOIST_RUNAWAY
            .components
            .iter()
            .map(|c| c.fmu)
            .collect::<Vec<_>>()
            .join(", resources/")
    );
    Ok(())
}

fn main() -> ExitCode {
    let options = match parse_args(std::env::args().skip(1)) {
        Ok(Some(o)) => o,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("package-ssp: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-ssp: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse() {
        let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
        assert_eq!(args(&[]).unwrap(), Some(Options::default()));
        let o = args(&["--build-tramcar", "--tramcar-fmu", "x.fmu"])
            .unwrap()
            .unwrap();
        assert!(o.build_tramcar);
        assert_eq!(o.tramcar_fmu, Some(PathBuf::from("x.fmu")));
        assert!(args(&["--tramcar-fmu"]).is_err());
        assert_eq!(args(&["-h"]).unwrap(), None);
        assert!(args(&["--bogus"]).unwrap_err().contains("--bogus"));
        let o = args(&["--platforms", "win64"]).unwrap().unwrap();
        assert_eq!(o.platforms.len(), 2);
    }
}

//! The packager of TramcarBrake.fmu.
//!
//! `cargo run --release -p fmu` builds the FMU library in release (`cargo build --release --lib
//! -p tramcar_brake`), runs the DefaultExperiment through it for the FMI Cross-Check reference
//! result, writes `target/fmu/TramcarBrake.fmu` (modelDescription.xml,
//! binaries/linux64/TramcarBrake.so, documentation/index.html, the license texts
//! documentation/licenses/LICENSE-MIT.txt and LICENSE-APACHE.txt, and the cross-check files
//! extra/TramcarBrake_ref.csv, _ref.opt, _in.csv) with `target/fmu/modelDescription.xml` and
//! the cross-check files beside it, unpacks the FMU again and runs the default scenario through
//! its binary with the FMI 2.0 C functions, printing the figures an engineer looks at.
//!
//! The XML, the GUID and the documentation come from `tramcar_brake::generated`, the same
//! constants the library was compiled with, so the packager and the binary cannot disagree;
//! the packager also checks that the shared library it packs carries this GUID.

mod crosscheck;
mod package;
mod readme;
mod scenario;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use tramcar_brake::generated;
use tramcar_brake::variables::MODEL_INFO;

const USAGE: &str = "\
usage: cargo run --release -p fmu -- [OPTIONS]

Builds the FMU library in release, computes the FMI Cross-Check reference result
through it, writes target/fmu/TramcarBrake.fmu (with the cross-check files under
extra/), target/fmu/modelDescription.xml and target/fmu/TramcarBrake_ref.csv,
_ref.opt and _in.csv, then runs the default scenario through the FMU.

options:
  --no-run        package only, do not run the default scenario
  --readme        rewrite the variable table of README.md (between
                  <!-- variables:begin --> and <!-- variables:end -->)
  --check-readme  fail if README.md's variable table is not the generated one
  --log           run the scenario with the FMU's debug logging on (all categories)
  -h, --help      this text";

/// Command-line options.
#[derive(Debug, Default, PartialEq)]
struct Options {
    no_run: bool,
    readme: bool,
    check_readme: bool,
    log: bool,
}

fn parse_args(args: impl Iterator<Item = String>) -> Result<Option<Options>, String> {
    let mut o = Options::default();
    for a in args {
        match a.as_str() {
            "--no-run" => o.no_run = true,
            "--readme" => o.readme = true,
            "--check-readme" => o.check_readme = true,
            "--log" => o.log = true,
            "-h" | "--help" => return Ok(None),
            other => return Err(format!("unknown option `{other}`\n\n{USAGE}")),
        }
    }
    Ok(Some(o))
}

/// The workspace root (the parent of this crate's directory).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu/ lives inside the workspace")
        .to_path_buf()
}

/// Cargo's target directory: `CARGO_TARGET_DIR` when set, else `<root>/target`.
fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => root.join(d),
        None => root.join("target"),
    }
}

/// `cargo build --release --lib -p tramcar_brake`, with the cargo that runs us.
fn build_library(root: &Path) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("fmu: cargo build --release --lib -p tramcar_brake");
    let status = Command::new(&cargo)
        .args(["build", "--release", "--lib", "-p", "tramcar_brake"])
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", Path::new(&cargo).display()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo build of the FMU library failed ({status})"))
    }
}

fn run(o: &Options) -> Result<(), String> {
    let root = workspace_root();
    let readme_path = root.join("README.md");
    if o.readme {
        if readme::update(&readme_path, generated::VARIABLES_MARKDOWN)? {
            println!("updated the variable table in {}", readme_path.display());
        } else {
            println!(
                "{}: the variable table is up to date",
                readme_path.display()
            );
        }
    }
    if o.check_readme {
        readme::check(&readme_path, generated::VARIABLES_MARKDOWN)?;
        println!(
            "{}: the variable table is up to date",
            readme_path.display()
        );
    }

    build_library(&root)?;
    let target = target_dir(&root);
    let so = target.join("release").join("libtramcar_brake.so");
    let out = target.join("fmu");
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    // The cross-check reference: the DefaultExperiment through the library about to be packed.
    let reference = scenario::run_default(&so, &out, false)?;
    let extra = crosscheck::files(&reference.trajectory)?;
    let fmu = out.join(format!("{}.fmu", MODEL_INFO.model_identifier));
    package::write_fmu(&fmu, &so, &extra)?;
    let xml_path = out.join("modelDescription.xml");
    std::fs::write(&xml_path, generated::MODEL_DESCRIPTION)
        .map_err(|e| format!("cannot write {}: {e}", xml_path.display()))?;
    println!("wrote {} (GUID {})", fmu.display(), generated::GUID);
    println!("wrote {}", xml_path.display());
    for (name, contents) in &extra {
        let path = out.join(name);
        std::fs::write(&path, contents)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!(
            "wrote {} (also in the FMU as {}/{name})",
            path.display(),
            package::EXTRA
        );
    }

    if !o.no_run {
        let unpacked = out.join(MODEL_INFO.model_identifier);
        package::unpack_and_check(&fmu, &unpacked, &extra)?;
        let binary = unpacked
            .join("binaries")
            .join(package::PLATFORM)
            .join(format!("{}.so", MODEL_INFO.model_identifier));
        let result = scenario::run_default(&binary, &unpacked, o.log)?;
        if result.trajectory != reference.trajectory {
            return Err(format!(
                "the packed binary does not reproduce the reference result {}",
                extra[0].0
            ));
        }
        println!();
        print!("{}", scenario::summary(&fmu, &result));
    }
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
            eprintln!("fmu: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Result<Option<Options>, String> {
        parse_args(a.iter().map(|s| s.to_string()))
    }

    #[test]
    fn options_parse() {
        assert_eq!(args(&[]).unwrap(), Some(Options::default()));
        let o = args(&["--no-run", "--readme", "--log"]).unwrap().unwrap();
        assert!(o.no_run && o.readme && o.log && !o.check_readme);
        assert_eq!(args(&["--help"]).unwrap(), None);
        assert!(args(&["--bogus"]).unwrap_err().contains("--bogus"));
    }
}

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
//! With `--platforms all` (or a list such as `win64,darwin64`) the FMU also carries
//! `binaries/win64/TramcarBrake.dll` and `binaries/darwin64/TramcarBrake.dylib` (universal
//! x86_64 + arm64), cross-built as `fmu_platforms` describes, after
//! `scripts/platforms-setup.sh` has installed what they need.
//!
//! The XML, the GUID and the documentation come from `tramcar_brake::generated`, the same
//! constants the library was compiled with, so the packager and the binary cannot disagree;
//! the packager also checks that the shared library it packs carries this GUID.

mod crosscheck;
mod package;
mod scenario;
mod variables_page;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use fmu_platforms::Platform;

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
  --docs          rewrite the variable table of docs/variables.md (between
                  <!-- variables:begin --> and <!-- variables:end -->)
  --check-docs    fail if docs/variables.md's table is not the generated one
  --log           run the scenario with the FMU's debug logging on (all categories)
  --platforms LIST  also pack the binaries of LIST: `all` or a comma-separated
                  list of win64, darwin64 (linux64, the host, is always packed);
                  runs scripts/platforms-setup.sh first (as root it installs
                  the cross tools), then the release cross builds of the cdylib
  -h, --help      this text";

/// Command-line options.
#[derive(Debug, PartialEq)]
struct Options {
    no_run: bool,
    docs: bool,
    check_docs: bool,
    log: bool,
    /// The platforms to pack (linux64 first, always).
    platforms: Vec<Platform>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            no_run: false,
            docs: false,
            check_docs: false,
            log: false,
            platforms: vec![Platform::Linux64],
        }
    }
}

fn parse_args(args: impl Iterator<Item = String>) -> Result<Option<Options>, String> {
    let mut o = Options::default();
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--no-run" => o.no_run = true,
            "--docs" => o.docs = true,
            "--check-docs" => o.check_docs = true,
            "--log" => o.log = true,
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

/// The workspace root (the parent of this crate's directory).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu/ lives inside the workspace")
        .to_path_buf()
}

fn run(o: &Options) -> Result<(), String> {
    let root = workspace_root();
    let page = root.join("docs").join("variables.md");
    if o.docs {
        if variables_page::update(&page, generated::VARIABLES_MARKDOWN)? {
            println!("updated the variable table in {}", page.display());
        } else {
            println!("{}: the variable table is up to date", page.display());
        }
    }
    if o.check_docs {
        variables_page::check(&page, generated::VARIABLES_MARKDOWN)?;
        println!("{}: the variable table is up to date", page.display());
    }

    fmu_platforms::setup(&root, &o.platforms)?;
    let id = MODEL_INFO.model_identifier;
    let mut binaries = Vec::new();
    for &p in &o.platforms {
        let path = fmu_platforms::build(&root, "tramcar_brake", "tramcar_brake", id, p)?;
        binaries.push((p, path));
    }
    let target = fmu_platforms::target_dir(&root);
    let so = binaries[0].1.clone();
    let out = target.join("fmu");
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    // The cross-check reference: the DefaultExperiment through the library about to be packed.
    let reference = scenario::run_default(&so, &out, false)?;
    let extra = crosscheck::files(&reference.trajectory)?;
    let fmu = out.join(format!("{}.fmu", MODEL_INFO.model_identifier));
    package::write_fmu(package::Fmi::V2, &fmu, &binaries, &extra)?;
    // The FMI 3.0 FMU: the same binaries (they export both standards' functions), the FMI 3.0
    // modelDescription.xml, the platform tuples as folders, the same reference files.
    let fmu3 = out
        .join("fmi3")
        .join(format!("{}.fmu", MODEL_INFO.model_identifier));
    package::write_fmu(package::Fmi::V3, &fmu3, &binaries, &extra)?;
    let xml_path = out.join("modelDescription.xml");
    std::fs::write(&xml_path, generated::MODEL_DESCRIPTION)
        .map_err(|e| format!("cannot write {}: {e}", xml_path.display()))?;
    let folders: Vec<&str> = o.platforms.iter().map(|p| p.folder()).collect();
    println!(
        "wrote {} (GUID {}; binaries: {})",
        fmu.display(),
        generated::GUID,
        folders.join(", ")
    );
    println!(
        "wrote {} (FMI 3.0, instantiationToken {})",
        fmu3.display(),
        generated::INSTANTIATION_TOKEN
    );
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
        package::unpack_and_check(package::Fmi::V2, &fmu, &unpacked, &o.platforms, &extra)?;
        let unpacked3 = out.join("fmi3").join(MODEL_INFO.model_identifier);
        package::unpack_and_check(package::Fmi::V3, &fmu3, &unpacked3, &o.platforms, &extra)?;
        let binary = unpacked.join(Platform::Linux64.entry(id));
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
        let o = args(&["--no-run", "--docs", "--log"]).unwrap().unwrap();
        assert!(o.no_run && o.docs && o.log && !o.check_docs);
        assert_eq!(args(&["--help"]).unwrap(), None);
        assert!(args(&["--bogus"]).unwrap_err().contains("--bogus"));
        let o = args(&["--platforms", "all", "--no-run"]).unwrap().unwrap();
        assert_eq!(o.platforms, fmu_platforms::ALL);
        assert!(o.no_run);
        assert!(args(&["--platforms"]).is_err());
        assert!(args(&["--platforms", "amiga"])
            .unwrap_err()
            .contains("amiga"));
    }
}

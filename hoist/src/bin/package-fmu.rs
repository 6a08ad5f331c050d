//! `cargo run --release -p hoist --bin package-fmu`: builds the HoistWinch library in release
//! (`cargo build --release --lib -p hoist`) and writes `target/fmu/HoistWinch.fmu`
//! (modelDescription.xml, binaries/linux64/HoistWinch.so, documentation/index.html).
//! `-- --platforms all` also packs binaries/win64/HoistWinch.dll and
//! binaries/darwin64/HoistWinch.dylib (see `fmu_platforms`).

// Shared with the other packager binary; each uses only a part of it.
#[path = "../packaging/mod.rs"]
#[allow(dead_code)]
mod packaging;

use std::process::ExitCode;

const USAGE: &str = "usage: cargo run --release -p hoist --bin package-fmu [-- OPTIONS]

  --readme          also rewrite the variable table of hoist/README.md (between
                    <!-- variables:begin --> and <!-- variables:end -->)
  --platforms LIST  also pack the binaries of LIST: `all` or a comma-separated list of
                    win64, darwin64 (linux64 is always packed); runs
                    scripts/platforms-setup.sh first";

fn run() -> Result<(), String> {
    let mut readme = false;
    let mut platforms = vec![fmu_platforms::Platform::Linux64];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--readme" => readme = true,
            "--platforms" => {
                let list = args
                    .next()
                    .ok_or_else(|| format!("--platforms needs a list\n\n{USAGE}"))?;
                platforms = fmu_platforms::parse(&list)?;
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}`\n\n{USAGE}")),
        }
    }
    if readme {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
        let changed = packaging::readme::update(&path, hoist_winch::generated::VARIABLES_MARKDOWN)?;
        println!(
            "{}: the variable table {}",
            path.display(),
            if changed {
                "was updated"
            } else {
                "is up to date"
            }
        );
    }
    let root = packaging::workspace_root();
    let libraries = packaging::build_libraries(&root, &platforms)?;
    let target = packaging::target_dir(&root);
    let fmu = target.join("fmu").join("HoistWinch.fmu");
    packaging::fmu::write_fmu(&fmu, &libraries)?;
    let folders: Vec<&str> = platforms.iter().map(|p| p.folder()).collect();
    println!(
        "wrote {} (GUID {}; binaries: {})",
        fmu.display(),
        hoist_winch::generated::GUID,
        folders.join(", ")
    );
    let fmu3 = target.join("fmu").join("fmi3").join("HoistWinch.fmu");
    packaging::fmu::write_fmu3(&fmu3, &libraries)?;
    println!(
        "wrote {} (FMI 3.0, instantiationToken {})",
        fmu3.display(),
        hoist_winch::generated::INSTANTIATION_TOKEN
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-fmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}

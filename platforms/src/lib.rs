//! The FMI 2.0 platforms the packagers build (`--platforms`): `linux64` (the host, always),
//! `win64` and `darwin64`, and how each binary is made on this Linux x86-64 machine.
//!
//! - **linux64**: `cargo build --release --lib -p PACKAGE` (the host build, as before).
//! - **win64**: `cargo rustc --release --lib -p PACKAGE --target x86_64-pc-windows-gnu` linked
//!   by Debian's `x86_64-w64-mingw32-gcc` (Rust links libgcc statically on this target, so the
//!   DLL needs no MinGW runtime DLL), then renamed `<modelIdentifier>.dll`.
//! - **darwin64**: the same for `x86_64-apple-darwin` (`MACOSX_DEPLOYMENT_TARGET` 10.12) and
//!   `aarch64-apple-darwin` (11.0), linked by Debian's `ld64.lld-14` (`-C linker-flavor=ld64.lld`)
//!   against the stub SDK `target/platforms/MacOSX.sdk` (`SDKROOT`), with the install name
//!   `@rpath/<modelIdentifier>.dylib`, and the two joined by `llvm-lipo-14 -create` into one
//!   universal `<modelIdentifier>.dylib`.
//!
//! The linker and the extra link arguments are given to `cargo rustc` for the final crate only,
//! so the dependencies of each target are built once and reused (the builds are incremental),
//! and a `RUSTFLAGS` of the environment does not get in the way. `scripts/platforms-setup.sh`
//! installs the Rust targets, the Debian packages and the stub SDK; [`setup`] runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

/// An FMI 2.0 platform folder this project builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    Linux64,
    Win64,
    Darwin64,
}

pub use Platform::{Darwin64, Linux64, Win64};

/// Every platform, in the order of the archive.
pub const ALL: [Platform; 3] = [Linux64, Win64, Darwin64];

/// One Rust target of a platform's binary.
struct Target {
    triple: &'static str,
    linker: &'static str,
    /// `MACOSX_DEPLOYMENT_TARGET` (Apple targets).
    deployment_target: Option<&'static str>,
}

const WINDOWS: [Target; 1] = [Target {
    triple: "x86_64-pc-windows-gnu",
    linker: "x86_64-w64-mingw32-gcc",
    deployment_target: None,
}];

const APPLE: [Target; 2] = [
    Target {
        triple: "x86_64-apple-darwin",
        linker: "ld64.lld-14",
        deployment_target: Some("10.12"),
    },
    Target {
        triple: "aarch64-apple-darwin",
        linker: "ld64.lld-14",
        deployment_target: Some("11.0"),
    },
];

/// The tool that joins the Apple slices into one universal file.
const LIPO: &str = "llvm-lipo-14";

impl Platform {
    /// The folder under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Linux64 => "linux64",
            Win64 => "win64",
            Darwin64 => "darwin64",
        }
    }

    /// The folders under `binaries/` of an FMI 3.0 FMU (its platform tuples; the universal
    /// macOS library goes into both Apple folders).
    pub fn fmi3_folders(self) -> &'static [&'static str] {
        match self {
            Linux64 => &["x86_64-linux"],
            Win64 => &["x86_64-windows"],
            Darwin64 => &["x86_64-darwin", "aarch64-darwin"],
        }
    }

    /// The binary's paths inside an FMI 3.0 FMU.
    pub fn fmi3_entries(self, model_identifier: &str) -> Vec<String> {
        self.fmi3_folders()
            .iter()
            .map(|f| format!("binaries/{f}/{model_identifier}.{}", self.extension()))
            .collect()
    }

    /// The file extension of the shared library.
    pub fn extension(self) -> &'static str {
        match self {
            Linux64 => "so",
            Win64 => "dll",
            Darwin64 => "dylib",
        }
    }

    /// The binary's path inside the FMU.
    pub fn entry(self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.folder(),
            self.extension()
        )
    }

    /// What the binary needs to load, for the documentation page.
    pub fn requirement(self) -> &'static str {
        match self {
            Linux64 => "Linux x86-64, glibc 2.34 or later",
            Win64 => "Windows 10 or later, x86-64",
            Darwin64 => {
                "macOS 10.12 or later on x86-64, macOS 11 or later on Apple silicon (universal)"
            }
        }
    }

    fn targets(self) -> &'static [Target] {
        match self {
            Linux64 => &[],
            Win64 => &WINDOWS,
            Darwin64 => &APPLE,
        }
    }
}

/// `--platforms` values: `all`, or folder names separated by commas. `linux64` (the host) is
/// always in the result, first; the result follows [`ALL`]'s order, without repeats.
pub fn parse(list: &str) -> Result<Vec<Platform>, String> {
    let mut wanted = vec![Linux64];
    for name in list.split(',').map(str::trim) {
        match name {
            "all" => wanted.extend(ALL),
            other => wanted.push(ALL.into_iter().find(|p| p.folder() == other).ok_or_else(
                || format!("unknown platform `{other}` (known: all, linux64, win64, darwin64)"),
            )?),
        }
    }
    Ok(ALL.into_iter().filter(|p| wanted.contains(p)).collect())
}

/// The Documentation page with its "Platform" row (the generated one names the host only)
/// listing `platforms`; unchanged when that is linux64 alone. `fmi3`: the page of the FMI 3.0
/// FMU (its row names the platform tuples, `x86_64-linux`, ...).
pub fn documentation(
    html: &str,
    model_identifier: &str,
    platforms: &[Platform],
    fmi3: bool,
) -> Result<String, String> {
    if platforms == [Linux64] {
        return Ok(html.to_string());
    }
    // (folder, entries) of a platform in this FMU
    let folder = |p: Platform| -> (String, Vec<String>) {
        if fmi3 {
            (
                p.fmi3_folders().join(", "),
                p.fmi3_entries(model_identifier),
            )
        } else {
            (p.folder().to_string(), vec![p.entry(model_identifier)])
        }
    };
    let (host, host_entries) = folder(Linux64);
    let row = format!(
        "<tr><th>Platform</th><td>{host} (<code>{}</code>)</td></tr>",
        host_entries[0]
    );
    if !html.contains(&row) {
        return Err(format!(
            "the documentation page has no row `{row}` to list the platforms in"
        ));
    }
    let cells: Vec<String> = platforms
        .iter()
        .map(|&p| {
            let (name, entries) = folder(p);
            let code: Vec<String> = entries
                .iter()
                .map(|e| format!("<code>{e}</code>"))
                .collect();
            format!("{name} ({}): {}", code.join(", "), p.requirement())
        })
        .collect();
    Ok(html.replace(
        &row,
        &format!("<tr><th>Platforms</th><td>{}</td></tr>", cells.join("<br>")),
    ))
}

/// Reads the binaries `libraries` (platform, path) to pack, each checked to carry the GUID
/// `guid`: the library checks the GUID at fmi2Instantiate, so it holds the GUID string; if it
/// is not there, the library was built from another variable table (`variables_rs`) than the
/// packager.
pub fn read_binaries(
    libraries: &[(Platform, PathBuf)],
    guid: &str,
    variables_rs: &str,
) -> Result<Vec<(Platform, Vec<u8>)>, String> {
    let mut binaries = Vec::new();
    for (platform, library) in libraries {
        let lib = std::fs::read(library)
            .map_err(|e| format!("cannot read {}: {e}", library.display()))?;
        let needle = guid.as_bytes();
        if needle.is_empty() || !lib.windows(needle.len()).any(|w| w == needle) {
            return Err(format!(
                "{} does not carry the GUID {guid} of this packager's modelDescription.xml: it \
                 was built from a different {variables_rs}; run the packager again",
                library.display(),
            ));
        }
        binaries.push((*platform, lib));
    }
    Ok(binaries)
}

/// Runs `scripts/platforms-setup.sh --require` for the platforms other than linux64: installs
/// what they need (the Debian packages as root) or fails, saying what is missing.
pub fn setup(root: &Path, platforms: &[Platform]) -> Result<(), String> {
    let cross: Vec<&str> = platforms
        .iter()
        .filter(|p| **p != Linux64)
        .map(|p| p.folder())
        .collect();
    if cross.is_empty() {
        return Ok(());
    }
    eprintln!("scripts/platforms-setup.sh --require {}", cross.join(" "));
    let status = Command::new("bash")
        .arg(root.join("scripts/platforms-setup.sh"))
        .arg("--require")
        .args(&cross)
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run bash: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "scripts/platforms-setup.sh could not set up {} (see its SKIPPED lines above)",
            cross.join(", ")
        ))
    }
}

/// Cargo's target directory: `CARGO_TARGET_DIR` (relative to `root`) when set, else
/// `<root>/target`.
pub fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => root.join(d),
        None => root.join("target"),
    }
}

fn run(root: &Path, cmd: &mut Command) -> Result<(), String> {
    let shown = format!(
        "{} {}",
        Path::new(cmd.get_program()).display(),
        cmd.get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(" ")
    );
    eprintln!("{shown}");
    let status = cmd
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run `{shown}`: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`{shown}` failed ({status})"))
    }
}

/// The `cargo rustc` of one cross target; `library` is the crate's library name (the file
/// cargo writes is `lib<library>.dylib` or `<library>.dll`).
fn cargo_rustc(root: &Path, package: &str, model_identifier: &str, t: &Target) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "rustc",
        "--release",
        "--lib",
        "-p",
        package,
        "--target",
        t.triple,
    ])
    .args(["--", "-C", &format!("linker={}", t.linker)]);
    if let Some(version) = t.deployment_target {
        let install_name = format!("@rpath/{model_identifier}.dylib");
        cmd.args(["-C", "linker-flavor=ld64.lld"])
            .args(["-C", "link-arg=-install_name", "-C"])
            .arg(format!("link-arg={install_name}"))
            .env("MACOSX_DEPLOYMENT_TARGET", version)
            .env(
                "SDKROOT",
                target_dir(root).join("platforms").join("MacOSX.sdk"),
            );
    }
    cmd
}

/// Builds the release cdylib of `package` (library name `library`) for `platform` and returns
/// the path of the file to pack as `binaries/<platform>/<model_identifier>.<ext>`.
pub fn build(
    root: &Path,
    package: &str,
    library: &str,
    model_identifier: &str,
    platform: Platform,
) -> Result<PathBuf, String> {
    let target = target_dir(root);
    if platform == Linux64 {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        run(
            root,
            Command::new(cargo).args(["build", "--release", "--lib", "-p", package]),
        )?;
        return Ok(target.join("release").join(format!("lib{library}.so")));
    }
    let mut slices = Vec::new();
    for t in platform.targets() {
        run(root, &mut cargo_rustc(root, package, model_identifier, t))?;
        let file = match platform {
            Win64 => format!("{library}.dll"),
            _ => format!("lib{library}.dylib"),
        };
        slices.push(target.join(t.triple).join("release").join(file));
    }
    if platform == Win64 {
        return Ok(slices.remove(0));
    }
    let dir = target.join("platforms").join(platform.folder());
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let universal = dir.join(format!("{model_identifier}.dylib"));
    run(
        root,
        Command::new(LIPO)
            .arg("-create")
            .args(&slices)
            .arg("-output")
            .arg(&universal),
    )?;
    Ok(universal)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_lists_parse() {
        assert_eq!(parse("all").unwrap(), ALL);
        assert_eq!(parse("win64").unwrap(), [Linux64, Win64]);
        assert_eq!(parse("darwin64,linux64,win64,win64").unwrap(), ALL);
        assert!(parse("win32").unwrap_err().contains("win32"));
        assert_eq!(Darwin64.entry("M"), "binaries/darwin64/M.dylib");
        assert_eq!(Win64.entry("M"), "binaries/win64/M.dll");
    }

    #[test]
    fn documentation_lists_the_platforms() {
        let html = "<table>\n<tr><th>Platform</th><td>linux64 (<code>binaries/linux64/M.so</code>)</td></tr>\n</table>";
        assert_eq!(documentation(html, "M", &[Linux64], false).unwrap(), html);
        let all = documentation(html, "M", &ALL, false).unwrap();
        assert!(all.contains("<th>Platforms</th>"), "{all}");
        for p in ALL {
            assert!(
                all.contains(&p.entry("M")) && all.contains(p.requirement()),
                "{all}"
            );
        }
        assert!(documentation("<p>other</p>", "M", &ALL, false).is_err());
        // the FMI 3.0 page names the platform tuples
        let html3 = "<table>\n<tr><th>Platform</th><td>x86_64-linux (<code>binaries/x86_64-linux/M.so</code>)</td></tr>\n</table>";
        let all3 = documentation(html3, "M", &ALL, true).unwrap();
        for p in ALL {
            for e in p.fmi3_entries("M") {
                assert!(all3.contains(&e), "{all3}");
            }
        }
        assert!(documentation(html, "M", &ALL, true).is_err());
    }

    #[test]
    fn cross_builds_name_their_linker_and_sdk() {
        let root = Path::new("/r");
        let cmd = cargo_rustc(root, "p", "M", &APPLE[1]);
        let args: Vec<String> = cmd
            .get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert!(args
            .windows(2)
            .any(|w| w == ["--target", "aarch64-apple-darwin"]));
        assert!(args.contains(&"linker=ld64.lld-14".to_string()));
        assert!(args.contains(&"link-arg=@rpath/M.dylib".to_string()));
        let envs: Vec<(String, String)> = cmd
            .get_envs()
            .filter_map(|(k, v)| Some((k.to_str()?.to_string(), v?.to_str()?.to_string())))
            .collect();
        assert!(envs.contains(&("MACOSX_DEPLOYMENT_TARGET".into(), "11.0".into())));
        assert!(envs
            .iter()
            .any(|(k, v)| k == "SDKROOT" && v.ends_with("platforms/MacOSX.sdk")));
        let win = cargo_rustc(root, "p", "M", &WINDOWS[0]);
        assert_eq!(win.get_envs().count(), 0);
    }
}

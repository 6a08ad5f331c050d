//! Packaging shared by the `package-fmu` and `package-ssp` binaries: building the cdylib,
//! writing HoistWinch.fmu and the HoistRunaway SSP. Only the binaries use this module (and the
//! zip crate); the FMU library never references it.

pub mod fmu;
pub mod readme;
pub mod ssp;

use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};
use std::process::Command;

use fmu_platforms::Platform;
use hoist_winch::variables::MODEL_INFO;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

/// The workspace root (the parent of the hoist crate's directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("hoist/ lives inside the workspace")
        .to_path_buf()
}

/// Cargo's target directory: `CARGO_TARGET_DIR` when set, else `<root>/target`.
pub fn target_dir(root: &Path) -> PathBuf {
    fmu_platforms::target_dir(root)
}

/// Sets up (`scripts/platforms-setup.sh`) and builds the HoistWinch library for `platforms`:
/// (platform, path of the binary to pack), linux64 first.
pub fn build_libraries(
    root: &Path,
    platforms: &[Platform],
) -> Result<Vec<(Platform, PathBuf)>, String> {
    fmu_platforms::setup(root, platforms)?;
    let id = MODEL_INFO.model_identifier;
    platforms
        .iter()
        .map(|&p| {
            Ok((
                p,
                fmu_platforms::build(root, "hoist", "hoist_winch", id, p)?,
            ))
        })
        .collect()
}

/// Runs the cargo that runs us with `args` in the workspace root.
pub fn cargo(root: &Path, args: &[&str]) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", Path::new(&cargo).display()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`cargo {}` failed ({status})", args.join(" ")))
    }
}

/// An archive entry: path inside the archive, contents, unix permissions.
pub struct Entry {
    pub name: String,
    pub data: Vec<u8>,
    pub mode: u32,
}

/// Writes a zip archive at `path` (through a temporary name, so that a reader never sees a
/// half-written file). No timestamps: the same inputs give the same bytes.
pub fn write_zip(path: &Path, entries: &[Entry]) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let io = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let zerr = |e: zip::result::ZipError| format!("cannot write {}: {e}", path.display());
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let file = std::fs::File::create(&partial).map_err(io)?;
    let mut zip = ZipWriter::new(file);
    for e in entries {
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(e.mode);
        zip.start_file(e.name.as_str(), options).map_err(zerr)?;
        zip.write_all(&e.data).map_err(io)?;
    }
    zip.finish().map_err(zerr)?;
    std::fs::rename(&partial, path).map_err(io)?;
    Ok(())
}

/// All entries of a zip archive: (name, contents), refusing names that would leave the
/// archive (absolute paths, `..`).
pub fn read_zip(path: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    let zerr = |e: zip::result::ZipError| format!("cannot read {}: {e}", path.display());
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut archive = ZipArchive::new(file).map_err(zerr)?;
    let mut out = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(zerr)?;
        let name = entry.name().map_err(zerr)?.to_string();
        if !Path::new(&name)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(format!(
                "{}: entry `{name}` escapes the archive",
                path.display()
            ));
        }
        let mut data = Vec::new();
        entry
            .read_to_end(&mut data)
            .map_err(|e| format!("{}: cannot read `{name}`: {e}", path.display()))?;
        out.push((name, data));
    }
    Ok(out)
}

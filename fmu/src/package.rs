//! Writing the `.fmu` (a zip archive) and unpacking it again.

use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};

use fmu_platforms::Platform;
use tramcar_brake::generated;
use tramcar_brake::variables::MODEL_INFO;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

/// The version of the standard an FMU is written for: the same binary (it exports the
/// functions of both), its own modelDescription.xml and binary folders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

impl Fmi {
    fn model_description(self) -> &'static str {
        match self {
            Fmi::V2 => generated::MODEL_DESCRIPTION,
            Fmi::V3 => generated::MODEL_DESCRIPTION_FMI3,
        }
    }

    /// The paths of a platform's binary inside the FMU.
    pub fn entries(self, p: Platform, id: &str) -> Vec<String> {
        match self {
            Fmi::V2 => vec![p.entry(id)],
            Fmi::V3 => p.fmi3_entries(id),
        }
    }
}

/// The folder of the FMU that holds the cross-check files.
pub const EXTRA: &str = "extra";

/// The documentation page of an FMU of `fmi` with the binaries of `platforms`.
fn documentation(fmi: Fmi, platforms: &[Platform]) -> Result<String, String> {
    let html = match fmi {
        Fmi::V2 => generated::DOCUMENTATION_HTML,
        Fmi::V3 => generated::DOCUMENTATION_HTML_FMI3,
    };
    fmu_platforms::documentation(html, MODEL_INFO.model_identifier, platforms, fmi == Fmi::V3)
}

/// The archive's entries: (path in the FMU, contents, unix permissions); `libraries` are the
/// binaries (platform, contents), `extra` the files under `extra/` (name, contents).
fn entries(
    fmi: Fmi,
    libraries: Vec<(Platform, Vec<u8>)>,
    extra: &[(String, String)],
) -> Result<Vec<(String, Vec<u8>, u32)>, String> {
    let id = MODEL_INFO.model_identifier;
    let platforms: Vec<Platform> = libraries.iter().map(|(p, _)| *p).collect();
    let mut entries = vec![(
        "modelDescription.xml".to_string(),
        fmi.model_description().as_bytes().to_vec(),
        0o644,
    )];
    for (p, library) in libraries {
        for entry in fmi.entries(p, id) {
            entries.push((entry, library.clone(), 0o755));
        }
    }
    entries.push((
        "documentation/index.html".to_string(),
        documentation(fmi, &platforms)?.into_bytes(),
        0o644,
    ));
    for (name, text) in model_description::FMU_LICENSE_FILES {
        entries.push((name.to_string(), text.as_bytes().to_vec(), 0o644));
    }
    for (name, contents) in extra {
        entries.push((
            format!("{EXTRA}/{name}"),
            contents.as_bytes().to_vec(),
            0o644,
        ));
    }
    Ok(entries)
}

/// Writes the FMU at `fmu` with the shared libraries `libraries` (platform, path) and the
/// files `extra` (name, contents) under `extra/`.
pub fn write_fmu(
    fmi: Fmi,
    fmu: &Path,
    libraries: &[(Platform, PathBuf)],
    extra: &[(String, String)],
) -> Result<(), String> {
    let binaries = fmu_platforms::read_binaries(libraries, generated::GUID, "src/variables.rs")?;
    let entries = entries(fmi, binaries, extra)?;
    if let Some(dir) = fmu.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let io = |e: std::io::Error| format!("cannot write {}: {e}", fmu.display());
    let zerr = |e: zip::result::ZipError| format!("cannot write {}: {e}", fmu.display());
    // Write to a temporary name and rename, so a reader never sees a half-written FMU.
    let partial = fmu.with_extension("fmu.partial");
    let file = std::fs::File::create(&partial).map_err(io)?;
    let mut zip = ZipWriter::new(file);
    for (name, data, mode) in entries {
        // No timestamp option: the zip crate writes its fixed default date, so the archive
        // is the same bytes for the same inputs.
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(mode);
        zip.start_file(name, options).map_err(zerr)?;
        zip.write_all(&data).map_err(io)?;
    }
    zip.finish().map_err(zerr)?;
    std::fs::rename(&partial, fmu).map_err(io)?;
    Ok(())
}

/// A path inside an archive as a relative path, refusing anything that would leave the
/// destination (absolute paths, `..`).
fn safe_relative(name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    p.components()
        .all(|c| matches!(c, Component::Normal(_)))
        .then(|| p.to_path_buf())
}

/// Unpacks the FMU into `dir` (emptied first) and checks that its entries are exactly what
/// this packager writes, byte for byte (the binaries of `platforms`, `extra` as given to
/// [`write_fmu`]).
pub fn unpack_and_check(
    fmi: Fmi,
    fmu: &Path,
    dir: &Path,
    platforms: &[Platform],
    extra: &[(String, String)],
) -> Result<(), String> {
    let zerr = |e: zip::result::ZipError| format!("cannot read {}: {e}", fmu.display());
    let file =
        std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut archive = ZipArchive::new(file).map_err(zerr)?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| format!("cannot empty {}: {e}", dir.display()))?;
    }
    let mut names = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(zerr)?;
        let name = entry.name().map_err(zerr)?.to_string();
        let rel = safe_relative(&name)
            .ok_or_else(|| format!("{}: entry `{name}` escapes the archive", fmu.display()))?;
        let mut data = Vec::new();
        entry
            .read_to_end(&mut data)
            .map_err(|e| format!("{}: cannot read `{name}`: {e}", fmu.display()))?;
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        std::fs::write(&path, &data)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        names.push((name, data));
    }
    let id = MODEL_INFO.model_identifier;
    let html = documentation(fmi, platforms)?;
    let mut expected = vec![(
        "modelDescription.xml".to_string(),
        Some(fmi.model_description().as_bytes()),
    )];
    for &p in platforms {
        for entry in fmi.entries(p, id) {
            expected.push((entry, None));
        }
    }
    expected.push((
        "documentation/index.html".to_string(),
        Some(html.as_bytes()),
    ));
    for (name, text) in model_description::FMU_LICENSE_FILES {
        expected.push((name.to_string(), Some(text.as_bytes())));
    }
    for (name, contents) in extra {
        expected.push((format!("{EXTRA}/{name}"), Some(contents.as_bytes())));
    }
    if names.len() != expected.len() {
        return Err(format!(
            "{}: {} entries, expected {}",
            fmu.display(),
            names.len(),
            expected.len()
        ));
    }
    for (name, content) in expected {
        let found = names.iter().find(|(n, _)| *n == name);
        match (found, content) {
            (None, _) => return Err(format!("{}: no entry `{name}`", fmu.display())),
            (Some((_, data)), Some(c)) if data.as_slice() != c => {
                return Err(format!(
                    "{}: `{name}` differs from the generated one",
                    fmu.display()
                ))
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn archive_paths_must_stay_inside() {
        assert!(safe_relative("binaries/linux64/TramcarBrake.so").is_some());
        assert!(safe_relative("../evil").is_none());
        assert!(safe_relative("/etc/passwd").is_none());
        assert!(safe_relative("a/../../b").is_none());
    }

    #[test]
    fn fmu_round_trips_and_refuses_a_foreign_library() {
        let dir = std::env::temp_dir().join(format!("fmu-packager-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lib = dir.join("lib.so");
        let fmu = dir.join("T.fmu");

        std::fs::write(&lib, b"not a library of ours").unwrap();
        let extra = vec![("T_ref.csv".to_string(), "\"time\"\n0.0\n".to_string())];
        let linux = [(Platform::Linux64, lib.clone())];
        let e = write_fmu(Fmi::V2, &fmu, &linux, &extra).unwrap_err();
        assert!(e.contains("different src/variables.rs"), "{e}");
        assert!(!fmu.exists());

        let body = [b"\x7fELF..." as &[u8], generated::GUID.as_bytes(), b"..."].concat();
        std::fs::write(&lib, &body).unwrap();
        write_fmu(Fmi::V2, &fmu, &linux, &extra).unwrap();
        let out = dir.join("unpacked");
        unpack_and_check(Fmi::V2, &fmu, &out, &[Platform::Linux64], &extra).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("extra/T_ref.csv")).unwrap(),
            extra[0].1
        );
        // other extra files than written: refused
        let other = vec![("T_ref.csv".to_string(), "\"time\"\n1.0\n".to_string())];
        let e = unpack_and_check(Fmi::V2, &fmu, &out, &[Platform::Linux64], &other).unwrap_err();
        assert!(e.contains("extra/T_ref.csv"), "{e}");
        assert!(unpack_and_check(Fmi::V2, &fmu, &out, &[Platform::Linux64], &[]).is_err());
        let so = out.join(Platform::Linux64.entry(MODEL_INFO.model_identifier));
        assert_eq!(std::fs::read(so).unwrap(), body);
        assert_eq!(
            std::fs::read_to_string(out.join("documentation/index.html")).unwrap(),
            generated::DOCUMENTATION_HTML
        );

        // three platforms: three binaries, and the documentation lists them
        let all: Vec<(Platform, PathBuf)> = fmu_platforms::ALL
            .iter()
            .map(|p| (*p, lib.clone()))
            .collect();
        write_fmu(Fmi::V2, &fmu, &all, &extra).unwrap();
        assert!(unpack_and_check(Fmi::V2, &fmu, &out, &[Platform::Linux64], &extra).is_err());
        unpack_and_check(Fmi::V2, &fmu, &out, &fmu_platforms::ALL, &extra).unwrap();
        let id = MODEL_INFO.model_identifier;
        assert!(out.join(format!("binaries/win64/{id}.dll")).is_file());
        assert!(out.join(format!("binaries/darwin64/{id}.dylib")).is_file());
        let html = std::fs::read_to_string(out.join("documentation/index.html")).unwrap();
        assert!(html.contains("<th>Platforms</th>") && html.contains("Windows 10"));
        assert_eq!(
            std::fs::read_to_string(out.join("modelDescription.xml")).unwrap(),
            generated::MODEL_DESCRIPTION
        );
        let mit = std::fs::read_to_string(out.join("documentation/licenses/LICENSE-MIT.txt"));
        assert!(mit.unwrap().starts_with("MIT License"));
        assert!(generated::MODEL_DESCRIPTION.contains(generated::GUID));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! HoistWinch.fmu: modelDescription.xml, binaries/linux64/HoistWinch.so (and with
//! `--platforms`, binaries/win64/HoistWinch.dll and binaries/darwin64/HoistWinch.dylib),
//! documentation/index.html and the license texts under documentation/licenses/, all taken from
//! `hoist_winch::generated` (the constants the library was compiled with),
//! `model_description::FMU_LICENSE_FILES` and the release cdylibs.

use std::path::{Path, PathBuf};

use super::{read_zip, write_zip, Entry};
use fmu_platforms::Platform;
use hoist_winch::generated;
use hoist_winch::variables::MODEL_INFO;

/// The archive's entries for the shared libraries `libraries` (platform, contents).
/// `fmi3`: the FMI 3.0 FMU (its modelDescription and platform-tuple folders, the same binary).
fn entries(libraries: Vec<(Platform, Vec<u8>)>, fmi3: bool) -> Result<Vec<Entry>, String> {
    let id = MODEL_INFO.model_identifier;
    let platforms: Vec<Platform> = libraries.iter().map(|(p, _)| *p).collect();
    let mut entries = vec![Entry {
        name: "modelDescription.xml".into(),
        data: if fmi3 {
            generated::MODEL_DESCRIPTION_FMI3
        } else {
            generated::MODEL_DESCRIPTION
        }
        .as_bytes()
        .to_vec(),
        mode: 0o644,
    }];
    for (p, data) in libraries {
        let names = if fmi3 {
            p.fmi3_entries(id)
        } else {
            vec![p.entry(id)]
        };
        for name in names {
            entries.push(Entry {
                name,
                data: data.clone(),
                mode: 0o755,
            });
        }
    }
    entries.push(Entry {
        name: "documentation/index.html".into(),
        data: fmu_platforms::documentation(
            if fmi3 {
                generated::DOCUMENTATION_HTML_FMI3
            } else {
                generated::DOCUMENTATION_HTML
            },
            id,
            &platforms,
            fmi3,
        )?
        .into_bytes(),
        mode: 0o644,
    });
    entries.extend(
        model_description::FMU_LICENSE_FILES.map(|(name, text)| Entry {
            name: name.into(),
            data: text.as_bytes().to_vec(),
            mode: 0o644,
        }),
    );
    Ok(entries)
}

/// Writes the FMU at `fmu` with the shared libraries `libraries` (platform, path), then reads
/// it back and checks that it holds exactly these entries.
pub fn write_fmu(fmu: &Path, libraries: &[(Platform, PathBuf)]) -> Result<(), String> {
    write(fmu, libraries, false)
}

/// The FMI 3.0 HoistWinch.fmu (same binaries, FMI 3.0 modelDescription and folders).
pub fn write_fmu3(fmu: &Path, libraries: &[(Platform, PathBuf)]) -> Result<(), String> {
    write(fmu, libraries, true)
}

fn write(fmu: &Path, libraries: &[(Platform, PathBuf)], fmi3: bool) -> Result<(), String> {
    let binaries =
        fmu_platforms::read_binaries(libraries, generated::GUID, "hoist/src/variables.rs")?;
    let expected = entries(binaries, fmi3)?;
    write_zip(fmu, &expected)?;
    let found = read_zip(fmu)?;
    let same = found.len() == expected.len()
        && expected
            .iter()
            .zip(&found)
            .all(|(e, (name, data))| e.name == *name && e.data == *data);
    if same {
        Ok(())
    } else {
        Err(format!(
            "{}: the archive does not read back as written",
            fmu.display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmu_round_trips_and_refuses_a_foreign_library() {
        let dir = std::env::temp_dir().join(format!("hoist-fmu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lib = dir.join("lib.so");
        let fmu = dir.join("H.fmu");
        std::fs::write(&lib, b"not a library of ours").unwrap();
        let linux = [(Platform::Linux64, lib.clone())];
        let e = write_fmu(&fmu, &linux).unwrap_err();
        assert!(e.contains("different hoist/src/variables.rs"), "{e}");
        assert!(!fmu.exists());

        let body = [b"\x7fELF..." as &[u8], generated::GUID.as_bytes(), b"..."].concat();
        std::fs::write(&lib, &body).unwrap();
        write_fmu(&fmu, &linux).unwrap();
        let entries = read_zip(&fmu).unwrap();
        let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/linux64/HoistWinch.so",
                "documentation/index.html",
                "documentation/licenses/LICENSE-MIT.txt",
                "documentation/licenses/LICENSE-APACHE.txt"
            ]
        );
        assert_eq!(entries[1].1, body);
        assert_eq!(entries[2].1, generated::DOCUMENTATION_HTML.as_bytes());

        let all: Vec<(Platform, PathBuf)> = fmu_platforms::ALL
            .iter()
            .map(|p| (*p, lib.clone()))
            .collect();
        write_fmu(&fmu, &all).unwrap();
        let names: Vec<String> = read_zip(&fmu)
            .unwrap()
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/linux64/HoistWinch.so",
                "binaries/win64/HoistWinch.dll",
                "binaries/darwin64/HoistWinch.dylib",
                "documentation/index.html",
                "documentation/licenses/LICENSE-MIT.txt",
                "documentation/licenses/LICENSE-APACHE.txt"
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

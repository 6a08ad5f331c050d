//! HoistWinch.fmu: modelDescription.xml, binaries/linux64/HoistWinch.so,
//! documentation/index.html and the license texts under documentation/licenses/, taken from
//! `hoist_winch::generated` (the constants the library was compiled with),
//! `model_description::FMU_LICENSE_FILES` and the release cdylib.

use std::path::Path;

use super::{contains, read_zip, write_zip, Entry, PLATFORM};
use hoist_winch::generated;
use hoist_winch::variables::MODEL_INFO;

/// The archive's entries for the shared library `library`.
fn entries(library: Vec<u8>) -> Vec<Entry> {
    let id = MODEL_INFO.model_identifier;
    let licenses = model_description::FMU_LICENSE_FILES.map(|(name, text)| Entry {
        name: name.into(),
        data: text.as_bytes().to_vec(),
        mode: 0o644,
    });
    let mut entries = vec![
        Entry {
            name: "modelDescription.xml".into(),
            data: generated::MODEL_DESCRIPTION.as_bytes().to_vec(),
            mode: 0o644,
        },
        Entry {
            name: format!("binaries/{PLATFORM}/{id}.so"),
            data: library,
            mode: 0o755,
        },
        Entry {
            name: "documentation/index.html".into(),
            data: generated::DOCUMENTATION_HTML.as_bytes().to_vec(),
            mode: 0o644,
        },
    ];
    entries.extend(licenses);
    entries
}

/// Writes the FMU at `fmu` with the shared library at `library`, then reads it back and checks
/// that it holds exactly these entries.
pub fn write_fmu(fmu: &Path, library: &Path) -> Result<(), String> {
    let lib =
        std::fs::read(library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    // The library checks the GUID at fmi2Instantiate, so it holds the GUID string; if not, it
    // was built from another variable table than this packager.
    if !contains(&lib, generated::GUID.as_bytes()) {
        return Err(format!(
            "{} does not carry the GUID {} of this packager's modelDescription.xml: it was \
             built from a different hoist/src/variables.rs; run the packager again",
            library.display(),
            generated::GUID
        ));
    }
    let expected = entries(lib);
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
        let e = write_fmu(&fmu, &lib).unwrap_err();
        assert!(e.contains("different hoist/src/variables.rs"), "{e}");
        assert!(!fmu.exists());

        let body = [b"\x7fELF..." as &[u8], generated::GUID.as_bytes(), b"..."].concat();
        std::fs::write(&lib, &body).unwrap();
        write_fmu(&fmu, &lib).unwrap();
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
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

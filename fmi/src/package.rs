//! Packaging: write `<modelIdentifier>.fmu` from the shared libraries built for it and the model
//! description derived from the same declarations the binaries were built with.
//!
//! Layout: `modelDescription.xml` at the ZIP root, one binary per platform
//! (`binaries/linux64/<modelIdentifier>.so`, `binaries/win64/<modelIdentifier>.dll`),
//! `documentation/index.html`. Entries have a fixed order, a fixed time stamp (1980-01-01) and
//! fixed permissions, so the same sources give the same bytes.

use crate::model::Model;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An FMI 2.0 platform folder under `binaries/` (FMI 2.0 §2.4, "linux64", "win64").
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    /// x86_64 Linux: an ELF shared object, `binaries/linux64/<id>.so`.
    Linux64,
    /// x86_64 Windows: a PE DLL, `binaries/win64/<id>.dll`.
    Win64,
}

impl Platform {
    /// The folder name under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The file extension of the binary.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
        }
    }

    /// Does `bytes` start like a binary of this platform (ELF, or DOS/PE "MZ")? Catches a
    /// library passed for the wrong platform.
    fn looks_like(self, bytes: &[u8]) -> bool {
        match self {
            Platform::Linux64 => bytes.starts_with(b"\x7fELF"),
            Platform::Win64 => bytes.starts_with(b"MZ"),
        }
    }
}

/// Package `M` with a linux64 binary only. `library` is the cdylib built for it; the FMU goes to
/// `out_dir/<id>.fmu`. Refuses a library whose compiled-in GUID differs from the description
/// derived now.
pub fn write_fmu<M: Model>(library: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    write_fmu_for::<M>(&[(Platform::Linux64, library)], out_dir)
}

/// Package `M` with one binary per platform in `binaries` (at least one, each platform at most
/// once; the FMU lists them in the order of [`Platform`] whatever the order given). Every binary
/// must start like a binary of its platform and contain the GUID of the description derived
/// now, so all of them were built from the same declarations as the packed
/// `modelDescription.xml`.
pub fn write_fmu_for<M: Model>(
    binaries: &[(Platform, &Path)],
    out_dir: &Path,
) -> Result<PathBuf, String> {
    let (xml, guid) = crate::describe::<M>().map_err(|e| e.to_string())?;
    let md = model_description::read(&xml).map_err(|e| e.to_string())?;
    let id = M::info().model_identifier;
    if binaries.is_empty() {
        return Err(format!("{id}: no binary to package"));
    }
    let mut bins: Vec<(Platform, &Path)> = binaries.to_vec();
    bins.sort_by_key(|b| b.0);
    if let Some(w) = bins.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(format!("{id}: two binaries for {}", w[0].0.folder()));
    }
    let folders: Vec<&str> = bins.iter().map(|b| b.0.folder()).collect();
    let html = model_description::to_html(&md, &folders);
    let mut entries: Vec<(String, Vec<u8>)> = vec![("modelDescription.xml".into(), xml.into())];
    for (platform, library) in bins {
        let bytes = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
        if !bytes.windows(guid.len()).any(|w| w == guid.as_bytes()) {
            return Err(format!(
                "{} does not contain GUID {guid}: it was built from other declarations; rebuild it",
                library.display()
            ));
        }
        if !platform.looks_like(&bytes) {
            return Err(format!(
                "{} is not a {} binary",
                library.display(),
                platform.folder()
            ));
        }
        let name = format!(
            "binaries/{}/{id}.{}",
            platform.folder(),
            platform.extension()
        );
        entries.push((name, bytes));
    }
    entries.push(("documentation/index.html".into(), html.into()));

    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in &entries {
        zip.start_file(name.as_str(), opts)
            .map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

//! Packaging: write `<modelIdentifier>.fmu` from a built shared library and the model description
//! derived from the same declarations the binary was built with.
//!
//! Layout: `modelDescription.xml` at the ZIP root, `binaries/linux64/<modelIdentifier>.so`,
//! `documentation/index.html`. Entries have a fixed order, a fixed time stamp (1980-01-01) and
//! fixed permissions, so the same sources give the same bytes.

use crate::model::Model;
use std::io::Write;
use std::path::Path;

/// Package `M`. `library` is the cdylib built for it; the FMU goes to `out_dir/<id>.fmu`.
/// Refuses a library whose compiled-in GUID differs from the description derived now.
pub fn write_fmu<M: Model>(library: &Path, out_dir: &Path) -> Result<std::path::PathBuf, String> {
    let (xml, guid) = crate::describe::<M>().map_err(|e| e.to_string())?;
    let md = model_description::read(&xml).map_err(|e| e.to_string())?;
    let html = model_description::to_html(&md, &["linux64"]);
    let so = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    if !so.windows(guid.len()).any(|w| w == guid.as_bytes()) {
        return Err(format!(
            "{} does not contain GUID {guid}: it was built from other declarations; rebuild it",
            library.display()
        ));
    }
    let id = M::info().model_identifier;
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".to_string(), xml.as_bytes()),
        (format!("binaries/linux64/{id}.so"), &so),
        ("documentation/index.html".to_string(), html.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), opts)
            .map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

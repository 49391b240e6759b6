//! Writing the `.fmu` archive: `modelDescription.xml` of the FMI version asked for, the shared
//! library (which exports both versions' functions) under `binaries/x86_64-linux/ema.so`
//! (FMI 3.0) or `binaries/linux64/ema.so` (FMI 2.0), and the start values in `resources/`
//! (the reference's parameter file, or a model's self-contained model file).

use crate::error::FmuError;
use crate::model::FmuModel;
use crate::variables::{Catalogue, MODEL_IDENTIFIER};
use crate::version::FmiVersion;
use ema_system::output::RunInputs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file name cargo gives the FMU's shared library.
pub const LIBRARY_FILE: &str = "libema_fmi.so";

/// Where `ema fmu` looks for the shared library when none is given: beside the running
/// executable, and in its `deps/` folder (where cargo leaves it when it builds `ema-fmi` as
/// a dependency of `ema-cli`).
pub fn library_candidates(executable: &Path) -> Vec<PathBuf> {
    let Some(dir) = executable.parent() else {
        return Vec::new();
    };
    vec![dir.join(LIBRARY_FILE), dir.join("deps").join(LIBRARY_FILE)]
}

/// The first existing candidate, or the error that names where it looked and how to build it.
pub fn find_library(candidates: &[PathBuf]) -> Result<PathBuf, FmuError> {
    candidates
        .iter()
        .find(|path| path.is_file())
        .cloned()
        .ok_or_else(|| FmuError::LibraryMissing {
            searched: candidates
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" or "),
        })
}

/// Writes the FMI `version` FMU of `model` (its parameter sets the start values) to `out`, with the shared
/// library read from `library`, through the guarded atomic writer: `out` may not be one of
/// `inputs` (nor the library), a device, a FIFO or a dangling link, and the archive is
/// written whole under a unique temporary name in its directory first.
///
/// # Errors
/// [`FmuError::Model`] if the parameters are refused or `out` cannot be written there,
/// [`FmuError::Io`] or [`FmuError::Zip`] if a file cannot be read or written.
pub fn write_fmu(
    out: &Path,
    model: &FmuModel,
    library: &Path,
    inputs: &RunInputs,
    version: FmiVersion,
) -> Result<(), FmuError> {
    let mut inputs = inputs.clone();
    inputs.add("shared library", library);
    // Refused before the library is read.
    let file = inputs.create(out)?;
    crate::ranges::check_parameters(model.parameters())?;
    let catalogue = Catalogue::of(model)?;
    let description = catalogue.model_description(version);
    let resources = model.resources()?;
    let binary = std::fs::read(library).map_err(|source| FmuError::Io {
        path: library.display().to_string(),
        source,
    })?;
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| FmuError::Io { path, source }
    };
    let zip_error = |source| FmuError::Zip {
        path: out.display().to_string(),
        source,
    };
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .unix_permissions(0o644);
    let mut entries: Vec<(String, &[u8])> = vec![
        ("modelDescription.xml".into(), description.as_bytes()),
        (
            format!("binaries/{}/{MODEL_IDENTIFIER}.so", version.platform()),
            binary.as_slice(),
        ),
    ];
    for (name, text) in &resources {
        entries.push((format!("resources/{name}"), text.as_bytes()));
    }
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(zip_error)?;
        zip.write_all(bytes).map_err(io(out))?;
    }
    zip.finish().map_err(zip_error)?.commit()?;
    Ok(())
}

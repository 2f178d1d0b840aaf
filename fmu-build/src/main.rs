//! The packager: builds the railbridge cdylib in release and writes one `dist/<id>.fmu` per unit of
//! `railbridge::fmus::UNITS`, each holding `modelDescription.xml` (generated from the unit's variable
//! table), `binaries/x86_64-linux/<id>.so` (the one library serving every unit), `resources/` (a
//! copy of the top-level `resources/` directory, if present) and `resources/instantiationToken.txt`
//! (the archive's own token, which the library then requires at instantiation).
//!
//! ```text
//! cargo run --release -p fmu-build                                  # build and pack dist/*.fmu
//! cargo run --release -p fmu-build -- --write-model-descriptions    # rewrite modelDescription/*.xml
//! ```

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use railbridge::fmi::instance::TOKEN_FILE;
use railbridge::fmi::xml::model_description_xml;
use railbridge::fmus::UNITS;

/// Platform tuple of the binaries folder (FMI 3.0 §2.5.1.1).
const PLATFORM: &str = "x86_64-linux";

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("fmu-build lives in the workspace").to_path_buf()
}

fn write_model_descriptions(root: &Path) -> Result<()> {
    let dir = root.join("modelDescription");
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for unit in UNITS {
        let path = dir.join(format!("{}.xml", unit.model_identifier));
        fs::write(&path, model_description_xml(&(unit.description)())).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn build_library(root: &Path) -> Result<PathBuf> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(&cargo)
        .current_dir(root)
        .args(["build", "--release", "--lib", "-p", "railbridge"])
        .status()
        .with_context(|| format!("running {cargo} build"))?;
    if !status.success() {
        bail!("cargo build --release --lib -p railbridge failed with {status}");
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    let lib = target.join("release").join("librailbridge.so");
    if !lib.is_file() {
        bail!("expected the shared library at {} after the build, but it is not there", lib.display());
    }
    Ok(lib)
}

/// Files under `dir`, sorted, as (archive path with '/', file path).
fn files_under(dir: &Path, prefix: &str, out: &mut Vec<(String, PathBuf)>) -> Result<()> {
    let mut entries: Vec<_> = fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?.collect::<Result<_, _>>()?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let name = e.file_name().into_string().map_err(|n| anyhow::anyhow!("file name {n:?} in {} is not UTF-8", dir.display()))?;
        if name.contains('\\') {
            bail!("file name {name:?} in {} contains a backslash", dir.display());
        }
        let arch = format!("{prefix}/{name}");
        let path = e.path();
        if e.file_type()?.is_dir() {
            files_under(&path, &arch, out)?;
        } else {
            out.push((arch, path));
        }
    }
    Ok(())
}

fn pack(root: &Path, lib: &Path, unit: &railbridge::fmi::Unit) -> Result<PathBuf> {
    let dist = root.join("dist");
    fs::create_dir_all(&dist)?;
    let fmu = dist.join(format!("{}.fmu", unit.model_identifier));
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), model_description_xml(&(unit.description)()).into_bytes()),
        (
            format!("binaries/{PLATFORM}/{}.so", unit.model_identifier),
            fs::read(lib).with_context(|| format!("reading {}", lib.display()))?,
        ),
    ];
    let resources = root.join("resources");
    if resources.is_dir() {
        let mut files = Vec::new();
        files_under(&resources, "resources", &mut files)?;
        for (arch, path) in files {
            entries.push((arch, fs::read(&path).with_context(|| format!("reading {}", path.display()))?));
        }
    }
    // The archive's own token: the shared library serves every unit, an archive only its own.
    entries.push((format!("resources/{TOKEN_FILE}"), format!("{}\n", unit.instantiation_token).into_bytes()));
    let file = fs::File::create(&fmu).with_context(|| format!("creating {}", fmu.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    // The shared library is stored as it is: inflating its 7.8 MB took 25-30 ms of every load, more
    // than a tenth of a crossing's start-up; the archive is 5.5 MB larger for it.
    let stored = deflated.compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in &entries {
        // Relative, forward slashes only (FMI 3.0 §2.5: the archive is a ZIP with '/' separators).
        assert!(!name.starts_with('/') && !name.contains('\\') && !name.contains(".."), "bad archive path {name}");
        let opts = if name.starts_with("binaries/") { stored } else { deflated };
        zip.start_file(name.as_str(), opts)?;
        zip.write_all(bytes)?;
    }
    zip.finish()?;
    println!("wrote {} ({} files)", fmu.display(), entries.len());
    Ok(fmu)
}

fn main() -> Result<()> {
    let root = workspace_root();
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["--write-model-descriptions"] => write_model_descriptions(&root),
        [] => {
            let lib = build_library(&root)?;
            for unit in UNITS {
                pack(&root, &lib, unit)?;
            }
            Ok(())
        }
        other => bail!("unknown arguments {other:?}; expected none or --write-model-descriptions"),
    }
}

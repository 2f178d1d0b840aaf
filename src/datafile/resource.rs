//! The one rule by which a data file named in a parameter or in another file is found.
//!
//! - A **name** (no path separator, not absolute: `shinkansen`, `alverca.toml`, `default.csv`) is
//!   looked up only in `<resources>/<kind folder>/`, with the kind's extension added when it is
//!   missing. `resources` is the folder the caller gives: a unit's own `resources/`, or the folder the
//!   command line was told. Nothing else is searched: no current folder, no source tree.
//! - A **path** (`./my.toml`, `/data/t.toml`, `../aero/x.csv`) is used as given; a relative path is
//!   taken from `base` when the caller gives one (the folder of the file that names it), else from
//!   the current folder.
//!
//! When nothing is found the error lists every place looked at.

use std::path::{Path, PathBuf};

/// A kind of data file: where its names live and their extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResourceKind {
    /// Folder inside the resources folder.
    pub folder: &'static str,
    /// Extension added to a name without it (no dot).
    pub extension: &'static str,
    /// What the file is, for messages.
    pub what: &'static str,
}

/// Train definitions: `<resources>/trains/<name>.toml`.
pub const TRAINS: ResourceKind = ResourceKind { folder: "trains", extension: "toml", what: "train file" };
/// Bridge definitions: `<resources>/bridges/<name>.toml`.
pub const BRIDGES: ResourceKind = ResourceKind { folder: "bridges", extension: "toml", what: "bridge file" };
/// Aerodynamic coefficient tables: `<resources>/aero/<name>.csv`.
pub const AERO_TABLES: ResourceKind = ResourceKind { folder: "aero", extension: "csv", what: "aerodynamic table" };

/// A data file was not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} `{given}` not found: {}{}", looked_text(.looked), .hint.as_deref().map(|h| format!(" ({h})")).unwrap_or_default())]
pub struct NotFound {
    /// What was looked for (`train file`).
    pub what: &'static str,
    /// The name or path as given.
    pub given: String,
    /// Every place looked at, in order.
    pub looked: Vec<PathBuf>,
    /// What to do instead, when there is a likely cause.
    pub hint: Option<String>,
}

fn looked_text(looked: &[PathBuf]) -> String {
    if looked.is_empty() {
        "looked nowhere".to_string()
    } else {
        let l: Vec<String> = looked.iter().map(|p| p.display().to_string()).collect();
        format!("looked for {}", l.join(", "))
    }
}

/// `true` when `given` is a resource name (no path separator, not absolute), `false` for a path.
pub fn is_name(given: &str) -> bool {
    !given.contains('/') && !given.contains('\\') && !Path::new(given).is_absolute()
}

/// Find the file `given` names (see the module docs for the rule).
pub fn resolve(given: &str, kind: &ResourceKind, resources: Option<&Path>, base: Option<&Path>) -> Result<PathBuf, NotFound> {
    let not_found = |looked: Vec<PathBuf>, hint: Option<String>| NotFound { what: kind.what, given: given.to_string(), looked, hint };
    if given.trim().is_empty() {
        return Err(not_found(vec![], Some("the name is empty".into())));
    }
    if !is_name(given) {
        let p = match base {
            Some(b) if Path::new(given).is_relative() => b.join(given),
            _ => PathBuf::from(given),
        };
        return if p.is_file() { Ok(p) } else { Err(not_found(vec![p], None)) };
    }
    let file = if Path::new(given).extension().is_some_and(|e| e.eq_ignore_ascii_case(kind.extension)) {
        given.to_string()
    } else {
        format!("{given}.{}", kind.extension)
    };
    let Some(res) = resources else {
        return Err(not_found(
            vec![],
            Some(format!("a name is looked up in the resources folder's {}/, and none was given; give a path instead", kind.folder)),
        ));
    };
    let p = res.join(kind.folder).join(&file);
    if p.is_file() {
        return Ok(p);
    }
    let hint = if Path::new(given).is_file() {
        Some(format!("a name is looked up in the resources folder only; to read the file `{given}` of the current folder write ./{given}"))
    } else {
        Some(format!("a name is looked up in {}; give a path for any other file", res.join(kind.folder).display()))
    };
    Err(not_found(vec![p], hint))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_only_in_the_given_resources_paths_as_given() {
        let dir = std::env::temp_dir().join(format!("railbridge-resolve-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("trains")).unwrap();
        std::fs::write(dir.join("trains/a.toml"), "").unwrap();
        std::fs::write(dir.join("b.toml"), "").unwrap();
        // A name, with or without the extension, never doubled.
        assert_eq!(resolve("a", &TRAINS, Some(&dir), None).unwrap(), dir.join("trains/a.toml"));
        assert_eq!(resolve("a.toml", &TRAINS, Some(&dir), None).unwrap(), dir.join("trains/a.toml"));
        // A name is not looked for outside trains/ (b.toml sits in the resources folder itself).
        let e = resolve("b", &TRAINS, Some(&dir), None).unwrap_err();
        assert_eq!(e.looked, vec![dir.join("trains/b.toml")]);
        assert!(e.to_string().contains("train file `b` not found: looked for") && e.to_string().contains("trains/b.toml"), "{e}");
        // No resources folder: a name fails, saying why.
        let e = resolve("a", &TRAINS, None, None).unwrap_err().to_string();
        assert!(e.contains("none was given"), "{e}");
        // Paths: absolute as given, relative from the base.
        let abs = dir.join("b.toml");
        assert_eq!(resolve(abs.to_str().unwrap(), &TRAINS, None, None).unwrap(), abs);
        assert_eq!(resolve("trains/a.toml", &TRAINS, None, Some(&dir)).unwrap(), dir.join("trains/a.toml"));
        let e = resolve("./nope.toml", &TRAINS, Some(&dir), Some(&dir)).unwrap_err();
        assert_eq!(e.looked, vec![dir.join("./nope.toml")]);
        assert!(resolve(" ", &TRAINS, Some(&dir), None).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! The parameter file: TOML, one `NAME = value` line per parameter that differs from its
//! default, so a default improved in a later build still reaches every user who never
//! changed that parameter (PX4 also saves only non-default values). A parameter not in the
//! file takes its default.
//!
//! Reading is forgiving: an unknown name or a refused value is a warning and is skipped, the
//! rest loads. Writing is atomic: a temporary file in the same folder, renamed over the old.

use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use autopilot::params::{ParamStore, ParamType};

/// What the file starts with.
const HEADER: &str = "\
# quadsitl parameters: NAME = value, names and units as PX4's where PX4 has the parameter.
# Only values that differ from the defaults are listed; any other parameter takes this
# build's default. Written on every change: comments are rewritten, values are kept.
";

/// The file could not be read, parsed or written.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    /// The file exists but cannot be read.
    #[error("cannot read parameter file {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    /// Not TOML.
    #[error("parameter file {}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The file (or its temporary) cannot be written or renamed.
    #[error("cannot write parameter file {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
}

/// A line of the file that was skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsFileWarning {
    pub path: PathBuf,
    pub line: usize,
    pub name: String,
    pub reason: String,
}

impl fmt::Display for ParamsFileWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter file {}:{}: {}: {}; skipped",
            self.path.display(),
            self.line,
            self.name,
            self.reason
        )
    }
}

/// Applies the file at `path` over `store`. A missing file is no error (nothing changes);
/// unknown names and refused values are skipped and returned as warnings, in file order.
pub fn load(
    path: &Path,
    store: &mut ParamStore,
) -> Result<Vec<ParamsFileWarning>, ParamsFileError> {
    match fs::read_to_string(path) {
        Ok(text) => apply(path, &text, store),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(source) => Err(ParamsFileError::Read {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// [`load`] on text already read (`path` only names it in messages). Nothing is applied
/// if the text does not parse.
pub fn apply(
    path: &Path,
    text: &str,
    store: &mut ParamStore,
) -> Result<Vec<ParamsFileWarning>, ParamsFileError> {
    let line_of = |offset: usize| text[..offset.min(text.len())].matches('\n').count() + 1;
    let table: std::collections::BTreeMap<String, toml::Spanned<toml::Value>> =
        toml::from_str(text).map_err(|e| ParamsFileError::Parse {
            path: path.to_path_buf(),
            line: e.span().map_or(1, |s| line_of(s.start)),
            message: e.message().trim().to_string(),
        })?;
    let mut entries: Vec<_> = table.into_iter().collect();
    entries.sort_by_key(|(_, v)| v.span().start);
    let mut warnings = Vec::new();
    for (name, value) in entries {
        let line = line_of(value.span().start);
        if let Err(reason) = apply_one(store, &name, value.get_ref()) {
            warnings.push(ParamsFileWarning {
                path: path.to_path_buf(),
                line,
                name,
                reason,
            });
        }
    }
    Ok(warnings)
}

fn apply_one(store: &mut ParamStore, name: &str, value: &toml::Value) -> Result<(), String> {
    let index = store
        .index_of(name)
        .ok_or_else(|| "unknown parameter".to_string())?;
    let is_int = store.info(index).is_some_and(|i| i.ty == ParamType::Int32);
    let v = match value {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(f) => *f,
        // PX4's booleans are integers; `true` reads as 1.
        toml::Value::Boolean(b) if is_int => f64::from(u8::from(*b)),
        other => return Err(format!("expected a number, found {}", other.type_str())),
    };
    store.set(name, v).map(drop).map_err(|e| {
        // The error names the parameter; the warning already does.
        let text = e.to_string();
        text.strip_prefix(&format!("{name}: "))
            .map_or(text.clone(), str::to_string)
    })
}

/// The file's text for `store`: the header, then every parameter that differs from its
/// default, with its unit, default and meaning in a comment.
pub fn render(store: &ParamStore) -> String {
    let mut out = String::from(HEADER);
    let mut first = true;
    for (name, value) in store.changed_from_default() {
        let Some(index) = store.index_of(name) else {
            continue;
        };
        let (Some(info), Some(default)) = (store.info(index), store.default_value(index)) else {
            continue;
        };
        if first {
            out.push('\n');
            first = false;
        }
        let unit = if info.unit.is_empty() {
            String::new()
        } else {
            format!("{}, ", info.unit)
        };
        out.push_str(&format!(
            "{name} = {}  # {unit}default {}: {}\n",
            toml_number(info.ty, value),
            short_number(info.ty, default),
            info.description
        ));
    }
    out
}

fn toml_number(ty: ParamType, v: f64) -> String {
    match ty {
        ParamType::Int32 => toml::Value::Integer(v.round() as i64).to_string(),
        ParamType::Float => toml::Value::Float(v).to_string(),
    }
}

/// A default as a comment shows it: to the precision a ground station shows (f32).
fn short_number(ty: ParamType, v: f64) -> String {
    match ty {
        ParamType::Int32 => toml_number(ty, v),
        ParamType::Float => {
            let s = (v as f32).to_string();
            if s.contains(['.', 'e', 'i', 'N']) {
                s
            } else {
                s + ".0"
            }
        }
    }
}

/// Writes [`render`]'s text to `path` atomically: a crash leaves the old file or the new
/// one, never half of either.
pub fn save(path: &Path, store: &ParamStore) -> Result<(), ParamsFileError> {
    let write_err = |source| ParamsFileError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path
        .file_name()
        .ok_or_else(|| write_err(io::Error::new(io::ErrorKind::InvalidInput, "not a file")))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let written = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(render(store).as_bytes())?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written.map_err(write_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder under the system's temporary one, removed when dropped.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> TempDir {
            let dir =
                std::env::temp_dir().join(format!("quadsitl-params-{tag}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn a_missing_file_means_defaults() {
        let dir = TempDir::new("missing");
        let mut store = ParamStore::default();
        let warnings = load(&dir.0.join("none.toml"), &mut store).unwrap();
        assert!(warnings.is_empty());
        assert_eq!(store.changed_from_default().count(), 0);
    }

    #[test]
    fn save_then_load_gives_the_same_values_and_leaves_no_temporary() {
        let dir = TempDir::new("roundtrip");
        let path = dir.0.join("params.toml");
        let mut store = ParamStore::default();
        store.set("MPC_XY_VEL_MAX", 8.5).unwrap();
        store.set("NAV_DLL_ACT", 2.0).unwrap();
        store.set("EKF2_GYR_B_NOISE", 1.5e-5).unwrap();
        store.set("EKF2_NOAID_TOUT", 2_000_000.0).unwrap();
        save(&path, &store).unwrap();
        save(&path, &store).unwrap();
        let text = fs::read_to_string(&path).unwrap();
        assert!(text.starts_with(HEADER), "{text}");
        assert!(
            text.contains(
                "MPC_XY_VEL_MAX = 8.5  # m/s, default 12.0: Maximum horizontal velocity\n"
            ),
            "{text}"
        );
        assert!(
            text.contains("NAV_DLL_ACT = 2  # default 0: GCS connection loss action"),
            "{text}"
        );
        let entries: Vec<_> = fs::read_dir(&dir.0).unwrap().collect();
        assert_eq!(entries.len(), 1, "a temporary file was left behind");

        let mut loaded = ParamStore::default();
        assert!(load(&path, &mut loaded).unwrap().is_empty());
        assert_eq!(
            loaded.changed_from_default().collect::<Vec<_>>(),
            store.changed_from_default().collect::<Vec<_>>()
        );
        assert_eq!(loaded.params().commander.nav_dll_act, 2);
        assert_eq!(loaded.params().flight.ekf.noaid_tout_s, 2.0);
    }

    #[test]
    fn defaults_write_only_the_header() {
        assert_eq!(render(&ParamStore::default()), HEADER);
    }

    #[test]
    fn bad_entries_are_skipped_with_a_warning_and_the_rest_loads() {
        let path = Path::new("dir/params.toml");
        let text = "\
# a comment
MPC_XY_VEL_MAX = 8
NO_SUCH_PARAM = 1.0
MPC_Z_P = 99.0
NAV_DLL_ACT = 1.5
MIS_TAKEOFF_ALT = \"high\"
SYS_FAILURE_EN = true
MPC_XY_CRUISE = 4.0
";
        let mut store = ParamStore::default();
        let warnings = apply(path, text, &mut store).unwrap();
        let got: Vec<_> = warnings
            .iter()
            .map(|w| (w.line, w.name.as_str(), w.reason.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                (3, "NO_SUCH_PARAM", "unknown parameter"),
                (4, "MPC_Z_P", "99 outside 0.1..1.5"),
                (5, "NAV_DLL_ACT", "1.5 is not a whole number"),
                (6, "MIS_TAKEOFF_ALT", "expected a number, found string"),
            ]
        );
        assert_eq!(
            warnings[0].to_string(),
            "parameter file dir/params.toml:3: NO_SUCH_PARAM: unknown parameter; skipped"
        );
        let p = store.params();
        assert_eq!(p.flight.control.mpc_xy_vel_max, 8.0);
        assert_eq!(p.navigator.mpc_xy_cruise, 4.0);
        assert_eq!(p.commander.sys_failure_en, 1);
        assert_eq!(p.flight.control.mpc_z_p, 1.0);
        assert_eq!(p.commander.nav_dll_act, 0);
    }

    #[test]
    fn a_file_that_does_not_parse_names_file_and_line_and_changes_nothing() {
        let text = "MPC_XY_VEL_MAX = 8.0\nMPC_Z_P = = 1\n";
        let mut store = ParamStore::default();
        let e = apply(Path::new("p.toml"), text, &mut store).unwrap_err();
        let ParamsFileError::Parse { line, .. } = &e else {
            panic!("{e}");
        };
        assert_eq!(*line, 2);
        assert!(
            e.to_string().starts_with("parameter file p.toml:2: "),
            "{e}"
        );
        assert_eq!(store.changed_from_default().count(), 0);
    }

    #[test]
    fn an_unwritable_place_is_an_error_naming_the_file() {
        let dir = TempDir::new("unwritable");
        let path = dir.0.join("no-such-dir").join("params.toml");
        let e = save(&path, &ParamStore::default()).unwrap_err();
        assert!(e.to_string().contains("params.toml"), "{e}");
    }
}

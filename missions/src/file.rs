//! Mission files: what went wrong reading one, said in one line with where (the file, its
//! line where there is one, the plan item and the place in the file), and the reader that
//! tells a `.plan` from a `QGC WPL 110` file by its content.

use std::fmt;
use std::path::Path;

use crate::check::{PlanError, Warning, validate_plan};
use crate::plan::Plan;
use crate::{plan_file, wpl};

/// What is wrong with a file's form, before its plan can be judged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormatError {
    #[error("cannot be read: {0}")]
    Io(String),
    #[error("is not UTF-8 text")]
    NotText,
    #[error("is neither a QGroundControl .plan (JSON) nor a QGC WPL 110 file")]
    UnknownFormat,
    #[error("malformed JSON: {0}")]
    Json(String),
    #[error("{path}: missing")]
    Missing { path: String },
    #[error("{path}: expected {expected}")]
    Type {
        path: String,
        expected: &'static str,
    },
    #[error("fileType {0}: expected \"Plan\"")]
    FileType(String),
    #[error("{path} {found} is not supported (version {supported} is)")]
    Version {
        path: String,
        found: String,
        supported: u8,
    },
    /// A complex item that is not flown through items QGroundControl generated for it.
    #[error("{path}: complex item {kind} is not supported: it carries no generated items")]
    Complex { path: String, kind: String },
    #[error("header {0:?}: expected \"QGC WPL 110\"")]
    Header(String),
    #[error("no home line (index 0)")]
    NoHome,
    #[error("truncated line: {0} fields, expected 12")]
    Truncated(usize),
    #[error("{0} fields, expected 12")]
    TooManyFields(usize),
    #[error("{field} {text:?} is not {expected}")]
    Field {
        field: &'static str,
        text: String,
        expected: &'static str,
    },
    #[error("index {found} where {expected} was expected")]
    Index { found: String, expected: usize },
}

/// What a file holds that refuses it.
#[derive(Debug, Clone, PartialEq)]
pub enum FileErrorKind {
    Format(FormatError),
    /// The plan it describes is refused; `within` is where in the file, when the line does
    /// not say (a `.plan`'s JSON path).
    Plan {
        error: PlanError,
        within: Option<String>,
    },
}

/// A file refused, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct FileError {
    /// The name the file was read by.
    pub file: String,
    /// 1-based line (and column), where there is one.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// What is wrong (boxed: an error is rare, and the `Ok` it shares a `Result` with is not).
    pub kind: Box<FileErrorKind>,
    /// The plan's other errors, each located, in the order `validate_plan` finds them (the
    /// first is this one); empty for a file refused by its form.
    pub further: Vec<FileError>,
}

impl std::error::Error for FileError {}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        match &*self.kind {
            FileErrorKind::Format(e) => write!(f, ": {e}"),
            FileErrorKind::Plan { error, within } => {
                write!(f, ": {}", error.at)?;
                if let Some(within) = within {
                    write!(f, " at {within}")?;
                }
                write!(f, ": {}", error.problem)
            }
        }
    }
}

impl FileError {
    pub(crate) fn format(file: &str, line: Option<usize>, e: FormatError) -> Self {
        Self {
            file: file.to_string(),
            line,
            column: None,
            kind: Box::new(FileErrorKind::Format(e)),
            further: Vec::new(),
        }
    }

    pub(crate) fn plan(
        file: &str,
        line: Option<usize>,
        error: PlanError,
        within: Option<String>,
    ) -> Self {
        Self {
            file: file.to_string(),
            line,
            column: None,
            kind: Box::new(FileErrorKind::Plan { error, within }),
            further: Vec::new(),
        }
    }
}

/// A plan read from a file, with its warnings; `locate` says where in the file a refused
/// part of the plan is (its line, or its place in the file). A refused plan's error is its
/// first, with the others in [`FileError::further`].
pub(crate) fn judged(
    file: &str,
    plan: Plan,
    locate: impl Fn(&PlanError) -> (Option<usize>, Option<String>),
) -> Result<(Plan, Vec<Warning>), FileError> {
    let (errors, warnings) = validate_plan(&plan);
    let mut located = errors.into_iter().map(|error| {
        let (line, within) = locate(&error);
        FileError::plan(file, line, error, within)
    });
    match located.next() {
        Some(mut first) => {
            first.further = located.collect();
            Err(first)
        }
        None => Ok((plan, warnings)),
    }
}

/// Reads a `.plan` or a `QGC WPL 110` file's text, telling which by its content; `name`
/// names it in errors. A plan comes back only whole and valid (the first error refuses it),
/// with its warnings.
pub fn read_text(text: &str, name: &str) -> Result<(Plan, Vec<Warning>), FileError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let start = text.trim_start();
    if start.starts_with('{') {
        plan_file::read_plan(text, name)
    } else if start.starts_with("QGC WPL") {
        wpl::read(text, name)
    } else {
        Err(FileError::format(name, None, FormatError::UnknownFormat))
    }
}

/// Reads the file at `path` as [`read_text`] does.
pub fn read_file(path: &Path) -> Result<(Plan, Vec<Warning>), FileError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| FileError::format(&name, None, FormatError::Io(e.to_string())))?;
    let text = String::from_utf8(bytes)
        .map_err(|_| FileError::format(&name, None, FormatError::NotText))?;
    read_text(&text, &name)
}

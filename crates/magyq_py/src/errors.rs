//! The exceptions of the Python package and the conversion of the crates' errors into them.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    magyq,
    MagyqError,
    PyException,
    "Base class of every error magyq raises (besides TypeError/ValueError for bad arguments)."
);
pyo3::create_exception!(
    magyq,
    ConfigError,
    MagyqError,
    "A config could not be read, parsed or built. Attributes: `file`, `line` (or None) and \
     `key_path` (the dotted TOML key, e.g. `filter.process.gyro_noise_rad_s_sqrt_hz`, or None)."
);
pyo3::create_exception!(
    magyq,
    InputError,
    MagyqError,
    "A recording could not be opened or read (names the file and line, as the CLI does)."
);
pyo3::create_exception!(
    magyq,
    RunError,
    MagyqError,
    "The filter refused a sample or a run could not go on. Attribute `index`: the sample index, \
     or None."
);

/// A `magyq.ConfigError` from the filters' config error, with its key path, file and line.
pub(crate) fn config_error(py: Python<'_>, e: &magyq_filters::ConfigError) -> PyErr {
    use magyq_filters::ConfigError as E;
    let (file, line, key_path) = match e {
        E::Read { file, .. } => (file.clone(), None, None),
        E::Parse { file, line, message, .. } => {
            (file.clone(), Some(*line), parse_key_path(message))
        }
        E::Spec { file, line, source } => {
            let p = source.path.as_str();
            (file.clone(), *line, (!p.is_empty()).then(|| p.to_owned()))
        }
    };
    let err = ConfigError::new_err(e.to_string());
    let v = err.value(py);
    // setting attributes on a fresh exception instance cannot fail short of memory exhaustion;
    // the message is the error in any case
    let _ = v.setattr("file", file);
    let _ = v.setattr("line", line);
    let _ = v.setattr("key_path", key_path);
    err
}

/// The key path a parse message starts with (`filter.process: unknown field ...`), if any.
fn parse_key_path(message: &str) -> Option<String> {
    let (head, _) = message.split_once(": ")?;
    let is_path = !head.is_empty()
        && head.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'))
        && head.chars().any(|c| c.is_ascii_alphabetic());
    is_path.then(|| head.to_owned())
}

/// A `magyq.RunError` with the sample index (or None).
pub(crate) fn run_error(py: Python<'_>, message: String, index: Option<u64>) -> PyErr {
    let err = RunError::new_err(message);
    let _ = err.value(py).setattr("index", index);
    err
}

/// A `magyq.InputError` with the reader's message.
pub(crate) fn input_error(e: &magyq_io::IoError) -> PyErr {
    InputError::new_err(e.to_string())
}

/// The message of a caught panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

//! The `mechlab._mechlab` extension module: scenes with the CLI's validation,
//! whole runs with the `--json` summary, step-by-step simulation with numpy
//! state, and the task hierarchy's solver (eq. 8).

mod hierarchy;
mod scene;
mod simulation;

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use mechlab::commands::{RunArgs, RunFailure, run_with_outputs};
use mechlab::error::InputError;
use mechlab::run::Summary;
use mechlab::with_setup;

create_exception!(
    mechlab,
    SceneError,
    PyValueError,
    "A scene (or an override, or an output path) mechlab cannot use: `file: key: reason`."
);

/// The Python exception for an input error, with its file, key and reason as attributes.
pub(crate) fn scene_error(py: Python<'_>, error: &InputError) -> PyErr {
    let err = SceneError::new_err(error.to_string());
    let value = err.value(py);
    let attributes = [("file", &error.file), ("key", &error.key), ("reason", &error.reason)];
    for (name, text) in attributes {
        if let Err(e) = value.setattr(name, text.as_str()) {
            return e;
        }
    }
    err
}

/// A summary as the dict of its `--json` object.
pub(crate) fn summary_dict<'py>(py: Python<'py>, summary: &Summary) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (summary.to_json(),))
}

/// Runs `scene` to its end, as `mechlab run` does, optionally writing a CSV
/// trace and a Rerun recording; returns the `--json` summary as a dict.
#[pyfunction]
#[pyo3(signature = (scene, trace=None, record=None))]
fn run<'py>(
    py: Python<'py>,
    scene: &scene::Scene,
    trace: Option<std::path::PathBuf>,
    record: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let args = RunArgs {
        scene: scene.path().to_path_buf(),
        trace,
        record,
        json: true,
        ..RunArgs::default()
    };
    let setup = scene.setup();
    let result = py.detach(|| with_setup!(setup, s => run_with_outputs(s, &args, None)));
    match result {
        Ok(summary) => summary_dict(py, &summary),
        Err(RunFailure::Input(e)) => Err(scene_error(py, &e)),
        Err(RunFailure::Output(e)) => Err(PyOSError::new_err(e.to_string())),
    }
}

#[pymodule]
fn _mechlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add_function(wrap_pyfunction!(scene::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::generate_scene, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(hierarchy::solve, m)?)?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<simulation::Simulation>()?;
    Ok(())
}

//! `mechlab.load_scene` and `mechlab.generate_scene`: a scene set up with
//! every check `mechlab run` does before it simulates.

use std::path::{Path, PathBuf};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::Value;

use mechlab::commands::{prepare, warn};
use mechlab::error::InputError;
use mechlab::scene::{Override, Scene as SceneFile, apply_overrides, key_parts, parse_toml, strategy_name};
use mechlab::setup::AnySetup;
use mechlab::study::generate::{Class, generated_scene};

use crate::scene_error;

/// A validated scene with its robot loaded and its start pose solved.
#[pyclass(module = "mechlab", frozen)]
pub struct Scene {
    setup: AnySetup,
}

impl Scene {
    pub fn setup(&self) -> &AnySetup {
        &self.setup
    }

    pub fn path(&self) -> &Path {
        &self.setup.scene().path
    }
}

#[pymethods]
impl Scene {
    /// The scene's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.setup.scene().name
    }

    /// The scene file as it was named.
    #[getter(path)]
    fn path_text(&self) -> String {
        self.path().display().to_string()
    }

    /// `controller.strategy`, by its scene name.
    #[getter]
    fn strategy(&self) -> &'static str {
        strategy_name(self.setup.scene().controller.strategy)
    }

    /// The number of actuated joints of the robot.
    #[getter]
    fn joint_count(&self) -> usize {
        self.setup.joint_count()
    }

    /// `sim.dt` [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.setup.scene().sim.dt
    }

    /// `sim.duration` [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.setup.scene().sim.duration
    }

    /// `stop.opening` [m or rad].
    #[getter]
    fn stop_opening(&self) -> f64 {
        self.setup.scene().stop.opening
    }

    /// The start configuration the set-up chose [rad].
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.setup.q0())
    }

    fn __repr__(&self) -> String {
        format!("<mechlab.Scene {:?} from {}>", self.name(), self.path_text())
    }
}

/// Reads, overrides and validates a scene file, solves its start pose; raises
/// `SceneError` with the CLI's `file: key: reason` text.
#[pyfunction]
#[pyo3(signature = (path, overrides=None))]
pub fn load_scene(py: Python<'_>, path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Scene> {
    let overrides = match overrides {
        Some(dict) => to_overrides(&path, dict).map_err(|e| scene_error(py, &e))?,
        None => Vec::new(),
    };
    let setup = py
        .detach(|| prepare(&path, &overrides))
        .map_err(|e| scene_error(py, &e))?;
    Ok(Scene { setup })
}

/// Scene `index` of `mechlab generate --seed seed` (classes `kinds`, default all),
/// with `overrides` applied, set up; named `generated/<index>-<class>.toml`.
#[pyfunction]
#[pyo3(signature = (seed, index=0, kinds=None, overrides=None))]
pub fn generate_scene(
    py: Python<'_>,
    seed: u64,
    index: usize,
    kinds: Option<Vec<String>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scene> {
    // A cabinet's generated URDF is written beside the scene's (virtual) file.
    let folder = std::env::temp_dir().join(format!("mechlab-generated-{}", std::process::id()));
    let generated = folder.as_path();
    let kinds = kinds
        .unwrap_or_default()
        .iter()
        .map(|k| Class::parse(k))
        .collect::<Result<Vec<Class>, String>>()
        .map_err(|reason| scene_error(py, &InputError::new(generated, "kinds", reason)))?;
    let class = kinds.get(index % kinds.len().max(1)).copied();
    let class = class.unwrap_or(Class::ALL[index % Class::ALL.len()]);
    let file = generated.join(format!("{index:04}-{class}.toml"));
    let overrides = match overrides {
        Some(dict) => to_overrides(&file, dict).map_err(|e| scene_error(py, &e))?,
        None => Vec::new(),
    };
    let setup = py
        .detach(|| {
            std::fs::create_dir_all(generated)
                .map_err(|e| InputError::new(generated, "seed", format!("cannot create the folder: {e}")))?;
            let text = generated_scene(seed, index, &kinds, &file)
                .map_err(|e| InputError::new(&file, "seed", format!("cannot write the generated cabinet URDF: {e}")))?
                .ok_or_else(|| InputError::new(&file, "seed", "no placement within the arm's reach"))?;
            let mut table = parse_toml(&file, &text)?;
            apply_overrides(&file, &mut table, &overrides)?;
            AnySetup::new(SceneFile::from_table(&file, &table)?)
        })
        .map_err(|e| scene_error(py, &e))?;
    warn(&file, &setup);
    Ok(Scene { setup })
}

/// `{"controller.kappa": 5.0, ...}` as `--set` overrides.
fn to_overrides(path: &Path, dict: &Bound<'_, PyDict>) -> Result<Vec<Override>, InputError> {
    dict.iter()
        .map(|(key, value)| {
            let key: String = key
                .extract()
                .map_err(|_| InputError::new(path, key.to_string(), "an override's key must be a string"))?;
            key_parts(&key).map_err(|reason| InputError::new(path, &key, format!("override: {reason}")))?;
            let value = to_toml(&value).map_err(|reason| InputError::new(path, &key, format!("override: {reason}")))?;
            Ok(Override { key, value })
        })
        .collect()
}

/// A Python value as the TOML value it stands for.
fn to_toml(value: &Bound<'_, PyAny>) -> Result<Value, String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(value.extract::<bool>().map_err(|e| e.to_string())?));
    }
    if value.is_instance_of::<PyInt>() {
        return value
            .extract::<i64>()
            .map(Value::Integer)
            .map_err(|_| format!("{value} does not fit a 64-bit integer"));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(value.extract::<f64>().map_err(|e| e.to_string())?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Value::String(value.extract::<String>().map_err(|e| e.to_string())?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items = value.try_iter().map_err(|e| e.to_string())?;
        return items
            .map(|item| to_toml(&item.map_err(|e| e.to_string())?))
            .collect::<Result<Vec<Value>, String>>()
            .map(Value::Array);
    }
    // numpy arrays and scalars.
    if value.hasattr("tolist").unwrap_or(false) {
        return to_toml(&value.call_method0("tolist").map_err(|e| e.to_string())?);
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in dict.iter() {
            let k: String = k.extract().map_err(|_| "a table's keys must be strings".to_string())?;
            table.insert(k, to_toml(&v)?);
        }
        return Ok(Value::Table(table));
    }
    let kind = value
        .get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    Err(format!(
        "a {kind} is not a TOML value (give a bool, int, float, str, list or dict)"
    ))
}

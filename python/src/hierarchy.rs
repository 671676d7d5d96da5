//! `mechlab.hierarchy.solve`: strict task priorities by successive null-space
//! projection (eq. 8), the solver the built-in strategies use.

use nalgebra::{DMatrix, SMatrix, SVector};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyArithmeticError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use mechlab::control::hierarchy::{NumericalFailure, PinvSettings, PrioritySolver};
use mechlab::setup::LEVEL_PINV;

/// One level as given: Â (m x n) and the rate it asks for (m).
struct Level {
    jacobian: DMatrix<f64>,
    rate: Vec<f64>,
}

/// Solves the levels `[(A_hat, rate), ...]`, highest priority first: qd_v =
/// sum of each level's (Â_i N_i)^+ (rate_i - Â_i qd_v,i-1). Returns a dict with
/// `qd_v`, and per level `rank` and `residual` (|| rate - Â qd_v ||).
#[pyfunction]
#[pyo3(signature = (levels, truncation=None, damping_onset=None, max_damping=None))]
pub fn solve<'py>(
    py: Python<'py>,
    levels: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray1<'py, f64>)>,
    truncation: Option<f64>,
    damping_onset: Option<f64>,
    max_damping: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let settings = PinvSettings {
        truncation: truncation.unwrap_or(LEVEL_PINV.truncation),
        damping_onset: damping_onset.unwrap_or(LEVEL_PINV.damping_onset),
        max_damping: max_damping.unwrap_or(LEVEL_PINV.max_damping),
    };
    let levels = read_levels(&levels)?;
    let joints = levels.first().map_or(0, |l| l.jacobian.ncols());
    let (velocity, reports) = match joints {
        6 => solve_six(&levels, settings),
        7 => solve_seven(&levels, settings),
        n => {
            return Err(PyValueError::new_err(format!(
                "the levels have {n} columns; 6 or 7 joints are supported"
            )));
        }
    }
    .map_err(|e| PyArithmeticError::new_err(e.to_string()))?;
    let result = PyDict::new(py);
    result.set_item("qd_v", velocity.into_pyarray(py))?;
    let (ranks, residuals): (Vec<usize>, Vec<f64>) = reports.into_iter().unzip();
    result.set_item("rank", ranks)?;
    result.set_item("residual", PyArray1::from_vec(py, residuals))?;
    Ok(result)
}

/// Checks each level's shape: m x n with 1 <= m <= n, the same n for all, rate of m.
fn read_levels(levels: &[(PyReadonlyArray2<'_, f64>, PyReadonlyArray1<'_, f64>)]) -> PyResult<Vec<Level>> {
    let mut joints = None;
    levels
        .iter()
        .enumerate()
        .map(|(i, (a, rate))| {
            let a = a.as_array();
            let (m, n) = a.dim();
            let rate: Vec<f64> = rate.as_array().iter().copied().collect();
            let bad = |reason: String| PyValueError::new_err(format!("level {i}: {reason}"));
            if *joints.get_or_insert(n) != n {
                return Err(bad(format!("has {n} columns, level 0 has {}", joints.unwrap_or(0))));
            }
            if m == 0 || m > n {
                return Err(bad(format!("has {m} rows; a level has 1 to n = {n}")));
            }
            if rate.len() != m {
                return Err(bad(format!("its rate has {} entries for {m} rows", rate.len())));
            }
            Ok(Level {
                jacobian: DMatrix::from_fn(m, n, |r, c| a[(r, c)]),
                rate,
            })
        })
        .collect()
}

type Solved = (Vec<f64>, Vec<(usize, f64)>);

/// A solver of the levels for N joints: one arm per row count 1..=N (the
/// hierarchy's push is sized at compile time).
macro_rules! levels_solver {
    ($name:ident, $n:literal, [$($m:literal),+]) => {
        fn $name(levels: &[Level], settings: PinvSettings) -> Result<Solved, NumericalFailure> {
            let mut solver = PrioritySolver::<$n>::new(settings);
            let mut reports = Vec::with_capacity(levels.len());
            for level in levels {
                let report = match level.rate.len() {
                    $($m => push::<$n, $m>(&mut solver, level),)+
                    m => unreachable!("read_levels keeps {m} rows within 1..=n"),
                }?;
                reports.push(report);
            }
            Ok((solver.velocity().as_slice().to_vec(), reports))
        }
    };
}

levels_solver!(solve_six, 6, [1, 2, 3, 4, 5, 6]);
levels_solver!(solve_seven, 7, [1, 2, 3, 4, 5, 6, 7]);

/// Adds a level of M rows.
fn push<const N: usize, const M: usize>(
    solver: &mut PrioritySolver<N>,
    level: &Level,
) -> Result<(usize, f64), NumericalFailure> {
    let jacobian = SMatrix::<f64, M, N>::from_fn(|r, c| level.jacobian[(r, c)]);
    let rate = SVector::<f64, M>::from_column_slice(&level.rate);
    let report = solver.push(&jacobian, &rate)?;
    Ok((report.rank, report.residual))
}

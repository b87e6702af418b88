//! `bentaxis._bentaxis`: the runtime library, called from Python. Each function takes
//! the command line's flags (the package's `bentaxis/__init__.py` writes them from
//! keyword arguments), so that an argument means what its flag means and is refused
//! with the same message; the runs themselves release the GIL.

use bentaxis::Error;
use bentaxis::io::table::{Table, Values};
use bentaxis::study::Simulation;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::path::PathBuf;

fn refused(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A table as a dict of its columns: numbers as numpy arrays, text as lists.
fn table<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, column) in t.names.iter().zip(&t.columns) {
        match column {
            Values::Float(v) => d.set_item(name, v.clone().into_pyarray(py))?,
            Values::Int(v) => d.set_item(name, v.clone().into_pyarray(py))?,
            Values::Text(v) => d.set_item(name, PyList::new(py, v)?)?,
        }
    }
    Ok(d)
}

/// A simulation as the package's `Run` is built from: the summary as JSON text,
/// the tables as dicts, and what the study chose where it was not told.
fn run_dict<'py>(
    py: Python<'py>,
    sim: &Simulation,
    chosen: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "summary",
        serde_json::to_string(&sim.summary.to_json()).unwrap_or_default(),
    )?;
    d.set_item("timeseries", table(py, &sim.timeseries())?)?;
    d.set_item("harmonics", table(py, &sim.harmonics_table())?)?;
    match sim.contributions_table() {
        Some(t) => d.set_item("contributions", table(py, &t)?)?,
        None => d.set_item("contributions", py.None())?,
    }
    d.set_item("chosen", PyList::new(py, chosen)?)?;
    Ok(d)
}

/// The parameter set of a parameter file (the reference pump if `None`), as the
/// JSON `bentaxis params` prints.
#[pyfunction]
#[pyo3(signature = (path=None))]
fn params(py: Python<'_>, path: Option<PathBuf>) -> PyResult<String> {
    py.detach(|| {
        let p = bentaxis::model::params::load(path.as_deref()).map_err(refused)?;
        let mut out = Vec::new();
        bentaxis::io::params_text::params_json(&p, &mut out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(String::from_utf8_lossy(&out).into_owned())
    })
}

/// The motion `bentaxis kinematics ARGS` samples, as its JSON.
#[pyfunction]
fn kinematics(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    py.detach(|| {
        let mut argv = vec!["kinematics".to_string()];
        argv.extend(args);
        let study = bentaxis::cli::study(&argv).map_err(refused)?;
        bentaxis::study::kinematics_json(&study).map_err(refused)
    })
}

/// One simulation as `bentaxis simulate ARGS` runs it: in memory, or also written
/// into the run directory `out` as the command line writes it.
#[pyfunction]
#[pyo3(signature = (args, out=None))]
fn simulate<'py>(
    py: Python<'py>,
    args: Vec<String>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    // Python hears Ctrl-C on its main thread, which is the one running here while
    // the GIL is released: at each step the run asks it, and stops if it was.
    let main = std::thread::current().id();
    let asked = |_: f64| {
        if std::thread::current().id() == main && Python::attach(|py| py.check_signals()).is_err() {
            bentaxis::run::simulate::interrupt();
        }
    };
    let done = py.detach(|| one(args, out.as_deref(), &asked));
    if bentaxis::run::simulate::resume() {
        return Err(PyKeyboardInterrupt::new_err(
            "the run was interrupted; its directory, if any, was not completed",
        ));
    }
    let (sim, chosen) = done?;
    run_dict(py, &sim, &chosen)
}

fn one(
    args: Vec<String>,
    out: Option<&std::path::Path>,
    progress: &(dyn Fn(f64) + Sync),
) -> PyResult<(Simulation, Vec<String>)> {
    let mut argv = vec!["simulate".to_string()];
    argv.extend(args);
    let study = bentaxis::cli::study(&argv).map_err(refused)?;
    let sim = match out {
        Some(dir) => bentaxis::study::simulate(&study, dir, progress),
        None => bentaxis::study::simulate_in_memory(&study, progress),
    };
    Ok((sim.map_err(refused)?, study.chosen))
}

/// Simulations of several operating points, on every core: each `args` as
/// [`simulate`]'s, the results in their order. A point that fails is its error's
/// message in its place.
#[pyfunction]
fn simulate_many<'py>(py: Python<'py>, points: Vec<Vec<String>>) -> PyResult<Bound<'py, PyList>> {
    // The points run on rayon's pool; this thread, Python's main one, meanwhile asks
    // Python for Ctrl-C, and an interrupt stops every run at its next step.
    let results: Vec<PyResult<(Simulation, Vec<String>)>> = py.detach(|| {
        std::thread::scope(|scope| {
            let work = scope.spawn(|| {
                points
                    .into_par_iter()
                    .map(|args| one(args, None, &|_| {}))
                    .collect()
            });
            while !work.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(20));
                if Python::attach(|py| py.check_signals()).is_err() {
                    bentaxis::run::simulate::interrupt();
                }
            }
            work.join().unwrap_or_else(|_| vec![])
        })
    });
    if bentaxis::run::simulate::resume() {
        return Err(PyKeyboardInterrupt::new_err("the sweep was interrupted"));
    }
    let list = PyList::empty(py);
    for r in results {
        match r {
            Ok((sim, chosen)) => list.append(run_dict(py, &sim, &chosen)?)?,
            Err(e) => list.append(e.value(py).to_string())?,
        }
    }
    Ok(list)
}

#[pymodule]
fn _bentaxis(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(params, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    Ok(())
}

//! Python bindings (`sphjet._core`): the `Simulation` class, scene listing and the CLI entry.
//! Every engine error becomes an ordinary Python exception; nothing panics across the boundary.

use crate::error::Error;
use crate::run::{Control, Driver, Folder, Outcome, RunOptions};
use crate::scene::{builtin_scenes, Scene};
use crate::{with_sim, AnySimulation};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pyo3::create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "The simulation produced a state it cannot continue from."
);

fn to_py(e: Error) -> PyErr {
    match e {
        Error::Input { .. } => PyValueError::new_err(e.to_string()),
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        Error::Numerical { .. } => SimulationError::new_err(e.to_string()),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

/// A Python value as a TOML literal for an override: a bool, number, string, a list of
/// them, or a dict (an inline table). The error says what the value is; the caller names the key.
fn toml_literal(v: &Bound<'_, PyAny>) -> Result<String, String> {
    if let Ok(b) = v.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(if f.is_nan() {
            "nan".into()
        } else if f.is_infinite() {
            if f > 0.0 {
                "inf".into()
            } else {
                "-inf".into()
            }
        } else {
            format!("{f:e}")
        });
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s).to_string());
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut parts = Vec::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| format!("table key {k}: expected a string"))?;
            parts.push(format!("{} = {}", toml::Value::String(k).to_string(), toml_literal(&x)?));
        }
        return Ok(format!("{{ {} }}", parts.join(", ")));
    }
    if let Ok(items) = v.try_iter() {
        let mut parts = Vec::new();
        for item in items {
            parts.push(toml_literal(&item.map_err(|e| e.to_string())?)?);
        }
        return Ok(format!("[{}]", parts.join(", ")));
    }
    Err(format!("expected a bool, number, string, list or dict, got {v}"))
}

fn overrides_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| PyValueError::new_err(format!("override key {k}: expected a string")))?;
            let value = toml_literal(&v).map_err(|e| PyValueError::new_err(format!("{key}: {e}")))?;
            out.push((key, value));
        }
    }
    Ok(out)
}

/// A running SPH simulation (2-D or 3-D), built from a scene.
#[pyclass(module = "sphjet._core", name = "Simulation", subclass)]
pub struct PySimulation {
    inner: AnySimulation,
    /// Inside `run()`: the state is read-only (a callback may read it, not change it).
    running: bool,
    /// This simulation's own thread count (`threads=`); None: `set_threads`'s, else rayon's.
    threads: Option<usize>,
}

/// The thread count of `set_threads` (0: none set, rayon's global pool).
static DEFAULT_THREADS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// One pool per thread count, shared by every simulation that asks for it (a sweep of many
/// simulations must not start threads for each).
fn pool_of(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(p.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("threads: could not start {threads} threads: {e}")))?;
    let pool = Arc::new(pool);
    pools.push((threads, pool.clone()));
    Ok(pool)
}

/// Runs `f` in `pool`, or where it is called (rayon's global pool) when None.
fn in_pool<R: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// `threads` from Python checked (see [`crate::run::thread_count`]).
fn checked_threads(threads: Option<i64>) -> PyResult<Option<usize>> {
    threads.map(|n| crate::run::thread_count("threads", n)).transpose().map_err(to_py)
}

fn vectors<const D: usize>(py: Python<'_>, v: &[crate::math::Vector<D>]) -> Py<PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()).collect();
    Array2::from_shape_vec((v.len(), D), flat).expect("shape").into_pyarray(py).unbind()
}

/// The state at a step boundary, as `Simulation.run(callback=f)` hands it to `f`: copies of
/// the clock and the particle arrays (in the cell order of that step; `ids` follow particles),
/// the gauges' samples so far (as `Simulation.gauges()`) and the diagnostics (as
/// `Simulation.diagnostics()`).
#[pyclass(module = "sphjet._core", name = "StepState", frozen, get_all)]
pub struct StepState {
    time: f64,
    dt: f64,
    n_steps: u64,
    positions: Py<PyArray2<f64>>,
    velocities: Py<PyArray2<f64>>,
    density: Py<PyArray1<f64>>,
    pressure: Py<PyArray1<f64>>,
    mass: Py<PyArray1<f64>>,
    kind: Py<PyArray1<u8>>,
    ids: Py<PyArray1<u64>>,
    gauges: Py<PyDict>,
    diagnostics: Py<PyAny>,
}

impl StepState {
    fn of<const D: usize>(
        py: Python<'_>,
        s: &crate::Simulation<D>,
        pool: Option<&rayon::ThreadPool>,
    ) -> PyResult<Self> {
        let p = &s.particles;
        let dg = py.detach(|| in_pool(pool, || s.diagnostics()));
        Ok(Self {
            time: s.time,
            dt: s.dt,
            n_steps: s.n_steps,
            positions: vectors(py, &p.x),
            velocities: vectors(py, &p.v),
            density: p.rho.clone().into_pyarray(py).unbind(),
            pressure: p.p.clone().into_pyarray(py).unbind(),
            mass: p.m.clone().into_pyarray(py).unbind(),
            kind: p.kind.iter().map(|&k| k as u8).collect::<Vec<u8>>().into_pyarray(py).unbind(),
            ids: p.id.clone().into_pyarray(py).unbind(),
            gauges: gauges_dict(py, s)?.unbind(),
            diagnostics: diagnostics_object(py, &dg)?.unbind(),
        })
    }
}

/// The gauges' samples so far as a dict of columns (`Simulation.gauges()`).
fn gauges_dict<'py, const D: usize>(py: Python<'py>, s: &crate::Simulation<D>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let columns = if s.gauges.is_empty() { Vec::new() } else { s.gauges.columns(s.scene.dim) };
    for (c, name) in columns.iter().enumerate() {
        let col: Vec<f64> = s.gauges.rows.iter().skip(c).step_by(columns.len()).copied().collect();
        d.set_item(name, col.into_pyarray(py))?;
    }
    Ok(d)
}

/// Diagnostics as the dict of `Simulation.diagnostics()`.
fn diagnostics_object<'py>(py: Python<'py>, dg: &crate::Diagnostics) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(&flat_diagnostics(dg)).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// What `Simulation.run` calls between steps: the user's callback every `every` steps, and
/// the progress report.
struct Hooks<'a> {
    callback: Option<(Py<PyAny>, u64)>,
    progress: &'a Progress,
    t_end: f64,
}

/// Drive the simulation inside `slf` (`pick` finds it in its dimension), lending it to the
/// driver for the steps only. Between them, when the callback is due and at most every 100 ms
/// (for Python's signals, Ctrl-C, and the progress report every 500 ms), the driver pauses, the
/// borrow is released and the GIL taken back, so that the callback can read `slf` itself. A
/// pause changes nothing in the steps. A Python exception stops the run at that step boundary:
/// it is returned beside the outcome, once the driver has closed the folder.
fn drive_lent<const D: usize>(
    slf: &Bound<'_, PySimulation>,
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    folder: Option<&mut Folder>,
    opts: &RunOptions,
    hooks: &Hooks<'_>,
    pick: fn(&mut AnySimulation) -> Option<&mut crate::Simulation<D>>,
) -> PyResult<(Outcome, Option<PyErr>)> {
    let lost = || PyRuntimeError::new_err("run: the simulation changed its dimension while running");
    let mut driver = {
        let mut this = slf.borrow_mut();
        let sim = pick(&mut this.inner).ok_or_else(lost)?;
        py.detach(|| in_pool(pool, || Driver::begin(sim, folder, opts))).map_err(to_py)?
    };
    let every = hooks.callback.as_ref().map(|(_, e)| *e);
    let (mut polled, mut reported) = (Instant::now(), Instant::now());
    let mut raised = None;
    loop {
        let more = {
            let mut this = slf.borrow_mut();
            let sim = pick(&mut this.inner).ok_or_else(lost)?;
            let poll_due = polled;
            let mut between = |s: &crate::Simulation<D>| {
                let due = every.is_some_and(|e| s.n_steps % e == 0);
                if due || poll_due.elapsed() >= Duration::from_millis(100) {
                    Control::Pause
                } else {
                    Control::Continue
                }
            };
            py.detach(|| in_pool(pool, || driver.advance(sim, &mut between)))
        };
        if !more {
            break;
        }
        // Paused at a step boundary: Python runs with the simulation free to read.
        let hooked = (|| -> PyResult<()> {
            if let Some((f, e)) = &hooks.callback {
                let state = {
                    let this = slf.borrow();
                    with_sim!(&this.inner, s => (s.n_steps % e == 0).then(|| StepState::of(py, s, pool)))
                };
                if let Some(state) = state {
                    f.call1(py, (Py::new(py, state?)?,))?;
                }
            }
            if polled.elapsed() >= Duration::from_millis(100) {
                polled = Instant::now();
                py.check_signals()?;
                if reported.elapsed() > Duration::from_millis(500) {
                    reported = Instant::now();
                    let time = slf.borrow().time();
                    hooks.progress.report(py, time, hooks.t_end, false)?;
                }
            }
            Ok(())
        })();
        if let Err(e) = hooked {
            driver.stop();
            raised = Some(e);
            break;
        }
    }
    let mut this = slf.borrow_mut();
    let sim = pick(&mut this.inner).ok_or_else(lost)?;
    let outcome = py.detach(|| in_pool(pool, || driver.finish(sim))).map_err(to_py)?;
    Ok((outcome, raised))
}

#[pymethods]
impl StepState {
    fn __repr__(&self) -> String {
        format!("StepState(step {}, t = {:e} s)", self.n_steps, self.time)
    }
}

/// How `Simulation.run` reports progress.
enum Progress {
    Off,
    /// A line on stderr, rewritten in place.
    Line,
    /// A Python callable `f(time, t_end)`.
    Call(Py<PyAny>),
}

impl Progress {
    fn report(&self, py: Python<'_>, time: f64, t_end: f64, done: bool) -> PyResult<()> {
        match self {
            Progress::Off => {}
            Progress::Line => eprint!("\rsphjet: t = {time:.4e} / {t_end:.4e} s{}", if done { "\n" } else { "" }),
            Progress::Call(f) => {
                f.call1(py, (time, t_end))?;
            }
        }
        Ok(())
    }
}

impl PySimulation {
    /// Refuse a change of the state while `run()` is in progress (from its callback).
    fn check_idle(&self, what: &str) -> PyResult<()> {
        if self.running {
            return Err(PyRuntimeError::new_err(format!(
                "{what}: the simulation is inside run(); a callback may read it (time, arrays, gauges(), diagnostics()) but not change it: stop the run (raise) or change it after run() returns"
            )));
        }
        Ok(())
    }

    /// The pool this simulation steps in: its own thread count, else `set_threads`'s, else
    /// None (rayon's global pool: all cores, or RAYON_NUM_THREADS).
    fn pool(&self) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
        Self::pool_for(self.threads)
    }

    fn pool_for(threads: Option<usize>) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
        let n = threads.unwrap_or(DEFAULT_THREADS.load(std::sync::atomic::Ordering::SeqCst));
        (n > 0).then(|| pool_of(n)).transpose()
    }

    /// A real array-like of shape N × dim (`vectors`) or N, converted to float64 and
    /// flattened; a one-line ValueError naming `field` for any other dtype or shape.
    fn real_array(&self, py: Python<'_>, field: &str, v: &Bound<'_, PyAny>, vectors: bool) -> PyResult<Vec<f64>> {
        Ok(real_rows(py, field, v, Some(self.n_particles()), vectors.then_some(self.dim()))?.0)
    }
}

/// `value` as a real float64 array of shape (rows, cols) (cols None: 1-D; rows None: any),
/// flattened; a one-line ValueError naming `field` otherwise.
fn real_rows(
    py: Python<'_>,
    field: &str,
    value: &Bound<'_, PyAny>,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<(Vec<f64>, usize)> {
    let want = match (rows, cols) {
        (Some(n), Some(d)) => format!("({n}, {d})"),
        (None, Some(d)) => format!("(N, {d})"),
        (Some(n), None) => format!("({n},)"),
        (None, None) => "(N,)".to_string(),
    };
    let expected = || format!("{field}: expected a real array of shape {want}");
    let np = py.import("numpy")?;
    let given = np.call_method1("asarray", (value,)).map_err(|_| PyValueError::new_err(expected()))?;
    let kind: String = given.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = given.getattr("shape")?.extract()?;
    if kind.len() != 1 || !"biuf".contains(kind.as_str()) {
        let dtype = given.getattr("dtype")?.str()?.to_string();
        return Err(PyValueError::new_err(format!("{}, got dtype {dtype}", expected())));
    }
    let ok = match cols {
        Some(d) => shape.len() == 2 && shape[1] == d,
        None => shape.len() == 1,
    } && rows.is_none_or(|n| shape.first() == Some(&n));
    if !ok {
        return Err(PyValueError::new_err(format!("{}, got shape {shape:?}", expected())));
    }
    let arr: PyReadonlyArray1<'_, f64> =
        np.call_method1("ascontiguousarray", (given, "float64"))?.call_method0("ravel")?.extract()?;
    let flat = arr.as_slice().map_err(|e| PyValueError::new_err(format!("{field}: {e}")))?.to_vec();
    Ok((flat, shape[0]))
}

/// The `fluid=` and `walls=` dicts of `Simulation(..., fluid=, walls=)` as [`crate::builder::Added`].
fn added_from<const D: usize>(
    py: Python<'_>,
    fluid: Option<&Bound<'_, PyDict>>,
    walls: Option<&Bound<'_, PyDict>>,
) -> PyResult<crate::builder::Added<D>> {
    let mut added = crate::builder::Added::<D>::default();
    for (table, dict, keys) in [
        ("fluid", fluid, &["positions", "velocities", "density", "pressure", "mass"][..]),
        ("walls", walls, &["positions", "velocities"][..]),
    ] {
        let Some(dict) = dict else { continue };
        for key in dict.keys() {
            let k: String = key.str()?.to_string();
            if !keys.contains(&k.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "{table}.{k}: unknown key; expected one of {}",
                    keys.join(", ")
                )));
            }
        }
        let Some(x) = dict.get_item("positions")? else {
            return Err(PyValueError::new_err(format!("{table}.positions: expected an array of shape (N, {D})")));
        };
        let (flat, n) = real_rows(py, &format!("{table}.positions"), &x, None, Some(D))?;
        let vectors = |key: &str| -> PyResult<Option<Vec<crate::math::Vector<D>>>> {
            match dict.get_item(key)? {
                Some(v) => {
                    Ok(Some(to_vectors::<D>(&real_rows(py, &format!("{table}.{key}"), &v, Some(n), Some(D))?.0)))
                }
                None => Ok(None),
            }
        };
        let scalars = |key: &str| -> PyResult<Option<Vec<f64>>> {
            match dict.get_item(key)? {
                Some(v) => Ok(Some(real_rows(py, &format!("{table}.{key}"), &v, Some(n), None)?.0)),
                None => Ok(None),
            }
        };
        if table == "fluid" {
            added.fluid_positions = to_vectors::<D>(&flat);
            added.fluid_velocities = vectors("velocities")?;
            added.fluid_density = scalars("density")?;
            added.fluid_pressure = scalars("pressure")?;
            added.fluid_mass = scalars("mass")?;
        } else {
            added.wall_positions = to_vectors::<D>(&flat);
            added.wall_velocities = vectors("velocities")?;
        }
    }
    Ok(added)
}

/// A flat row-major array of `D`-component rows as vectors (the caller checked the shape).
fn to_vectors<const D: usize>(flat: &[f64]) -> Vec<crate::math::Vector<D>> {
    flat.chunks_exact(D).map(crate::math::Vector::<D>::from_column_slice).collect()
}

#[pymethods]
impl PySimulation {
    /// Simulation(scene=None, overrides=None, *, toml=None, threads=None): `scene` is a
    /// built-in name or a TOML path, or `toml` holds the scene text; `overrides` maps keys (as
    /// for `sphjet run --set`) to values; `threads` the worker threads of this simulation
    /// (default: `sphjet.set_threads`'s, else all cores or RAYON_NUM_THREADS).
    #[new]
    #[pyo3(signature = (scene=None, overrides=None, *, toml=None, checkpoint=None, fluid=None, walls=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: Option<String>,
        overrides: Option<&Bound<'_, PyDict>>,
        toml: Option<String>,
        checkpoint: Option<std::path::PathBuf>,
        fluid: Option<&Bound<'_, PyDict>>,
        walls: Option<&Bound<'_, PyDict>>,
        threads: Option<i64>,
    ) -> PyResult<Self> {
        let threads = checked_threads(threads)?;
        let pool = Self::pool_for(threads)?;
        let pool = pool.as_deref();
        let ov = overrides_from(overrides)?;
        if let Some(path) = checkpoint {
            if scene.is_some() || toml.is_some() || !ov.is_empty() || fluid.is_some() || walls.is_some() {
                return Err(PyValueError::new_err(
                    "checkpoint: a checkpoint holds its own scene and particles; give no scene, toml, overrides, fluid or walls with it",
                ));
            }
            let inner = py
                .detach(move || in_pool(pool, || crate::checkpoint::load(&path).map(|(sim, _)| sim)))
                .map_err(to_py)?;
            return Ok(Self { inner, running: false, threads });
        }
        let scene = py
            .detach(move || match (scene, toml) {
                (Some(name), None) => crate::run::load_scene(&name, &ov),
                (None, Some(text)) => Scene::parse("scene text", &text, &ov),
                (None, None) => Err(Error::input("scene", "expected a scene name or path, or toml= text")),
                (Some(_), Some(_)) => Err(Error::input("scene", "give a scene name or toml= text, not both")),
            })
            .map_err(to_py)?;
        let inner = match scene.dim {
            2 => {
                let added = added_from::<2>(py, fluid, walls)?;
                py.detach(move || in_pool(pool, || crate::Simulation::<2>::with_particles(scene, &added)))
                    .map(AnySimulation::D2)
            }
            3 => {
                let added = added_from::<3>(py, fluid, walls)?;
                py.detach(move || in_pool(pool, || crate::Simulation::<3>::with_particles(scene, &added)))
                    .map(AnySimulation::D3)
            }
            d => Err(Error::input("dim", format!("expected 2 or 3, got {d}"))),
        }
        .map_err(to_py)?;
        Ok(Self { inner, running: false, threads })
    }

    /// The worker threads this simulation steps with (its own `threads=`, else
    /// `sphjet.set_threads`'s, else rayon's: all cores or RAYON_NUM_THREADS).
    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(in_pool(self.pool()?.as_deref(), rayon::current_num_threads))
    }

    /// Save the complete state to `path` (atomically); `Simulation.load(path)` continues it
    /// bit-identically.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let (inner, pool) = (&self.inner, self.pool()?);
        py.detach(|| {
            in_pool(
                pool.as_deref(),
                || with_sim!(inner, s => crate::checkpoint::save(s, &path, &serde_json::json!({}))),
            )
        })
        .map_err(to_py)
    }

    /// Advance `n` steps.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.check_idle("step")?;
        let pool = self.pool()?;
        for _ in 0..n {
            let inner = &mut self.inner;
            py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.step()))).map_err(to_py)?;
            py.check_signals()?;
        }
        Ok(())
    }

    /// Run to `t_end` (default: the scene's) or for `max_steps`. `progress`: True for a line
    /// on stderr, or a callable `f(time, t_end)`. With `out`, the run writes the folder that
    /// `sphjet run` writes (frames, run.pvd, scene.toml, summary.json, crossings.npy, and
    /// `out/checkpoint.sphjet` every `checkpoint_every` simulated seconds: default at every
    /// frame, 0 only at the end), through the same driver (`run::drive`). Ctrl-C stops at a
    /// step boundary with KeyboardInterrupt, the state consistent; with `out`, after the
    /// closing frame, the checkpoint and the summary are written.
    /// A folder `out` that holds another run is refused unless `force=True`, which removes
    /// that run's files first (as `sphjet run --force`).
    #[pyo3(signature = (t_end=None, max_steps=None, out=None, progress=None, checkpoint_every=None, force=false, callback=None, every=1))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        t_end: Option<f64>,
        max_steps: Option<u64>,
        out: Option<std::path::PathBuf>,
        progress: Option<Py<PyAny>>,
        checkpoint_every: Option<f64>,
        force: bool,
        callback: Option<Py<PyAny>>,
        every: i64,
    ) -> PyResult<()> {
        slf.borrow().check_idle("run")?;
        if every < 1 {
            return Err(PyValueError::new_err(format!("every: expected a step count >= 1, got {every}")));
        }
        let every = every as u64;
        if let Some(f) = &callback {
            if !f.bind(py).is_callable() {
                return Err(PyValueError::new_err(
                    "callback: expected a callable f(state), called after every `every` steps",
                ));
            }
        }
        let (scene, pool) = {
            let this = slf.borrow();
            (this.inner.scene().clone(), this.pool()?)
        };
        let t_end = t_end.unwrap_or(scene.time.t_end);
        if !(t_end.is_finite()) {
            return Err(PyValueError::new_err(format!("t_end: expected a finite number, got {t_end}")));
        }
        if let Some(c) = checkpoint_every {
            if !(c.is_finite() && c >= 0.0) {
                return Err(PyValueError::new_err(format!("checkpoint_every: expected a time >= 0 s, got {c}")));
            }
        }
        let progress = match progress {
            Some(p) if p.bind(py).is_callable() => Progress::Call(p),
            Some(p) if p.bind(py).is_truthy()? => Progress::Line,
            _ => Progress::Off,
        };
        let opts = RunOptions {
            t_end,
            max_steps,
            threads: in_pool(pool.as_deref(), rayon::current_num_threads),
            checkpoint_every,
            progress_bar: false,
        };
        let mut folder = match &out {
            Some(dir) => {
                let mut scene = scene;
                scene.time.t_end = t_end;
                let mut folder = py.detach(|| Folder::create(dir, &scene, force)).map_err(to_py)?;
                // A Python simulation may have been changed since it was built (the
                // `velocities` setter): its start is checkpointed as the replay origin.
                folder.start_is_scene = false;
                Some(folder)
            }
            None => None,
        };
        // While writing a folder the scene carries this run's end time, so that scene.toml
        // and the checkpoints (which `sphjet run --resume` continues) repeat this run; the
        // simulation's own scene is restored afterwards. While running, the simulation refuses
        // every change (`check_idle`), so that a callback can read it but not alter the run.
        let scene_t_end = {
            let mut this = slf.borrow_mut();
            this.running = true;
            let before = this.inner.scene().time.t_end;
            if folder.is_some() {
                with_sim!(&mut this.inner, s => s.scene.time.t_end = t_end);
            }
            before
        };
        let hooks = Hooks { callback: callback.map(|f| (f, every)), progress: &progress, t_end };
        let dim = slf.borrow().dim();
        let outcome = match dim {
            2 => drive_lent::<2>(slf, py, pool.as_deref(), folder.as_mut(), &opts, &hooks, |a| match a {
                AnySimulation::D2(s) => Some(s),
                _ => None,
            }),
            _ => drive_lent::<3>(slf, py, pool.as_deref(), folder.as_mut(), &opts, &hooks, |a| match a {
                AnySimulation::D3(s) => Some(s),
                _ => None,
            }),
        };
        {
            let mut this = slf.borrow_mut();
            this.running = false;
            with_sim!(&mut this.inner, s => s.scene.time.t_end = scene_t_end);
        }
        let (outcome, raised) = outcome?;
        if let Some(e) = raised {
            return Err(e);
        }
        if outcome == Outcome::Stopped {
            return Err(PyKeyboardInterrupt::new_err("interrupted"));
        }
        let time = slf.borrow().time();
        progress.report(py, time, t_end, true)
    }

    /// Write the particles to `path` as a VTU file (atomically), the same file as a frame of
    /// `run(out=...)`: velocity, density, pressure, mass, kind, id, origin, flags.
    fn write_vtu(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let (inner, pool) = (&self.inner, self.pool()?);
        py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => crate::io::write_vtu(&path, s)))).map_err(to_py)
    }

    #[getter]
    fn time(&self) -> f64 {
        with_sim!(&self.inner, s => s.time)
    }
    #[getter]
    fn dt(&self) -> f64 {
        with_sim!(&self.inner, s => s.dt)
    }
    #[getter]
    fn n_steps(&self) -> u64 {
        with_sim!(&self.inner, s => s.n_steps)
    }
    #[getter]
    fn n_particles(&self) -> usize {
        with_sim!(&self.inner, s => s.n_particles())
    }
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    /// Positions, N × dim (a copy; particles are kept in cell order, see `ids`).
    #[getter]
    fn positions(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        with_sim!(&self.inner, s => vectors(py, &s.particles.x))
    }
    /// Velocities, N × dim (a copy).
    #[getter]
    fn velocities(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        with_sim!(&self.inner, s => vectors(py, &s.particles.v))
    }
    /// Replace the fluid velocities (wall and nozzle rows are ignored) and re-evaluate the
    /// rates. Any real array-like of shape N × dim is taken (converted to float64).
    #[setter]
    fn set_velocities(&mut self, py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.check_idle("velocities")?;
        let rows = self.real_array(py, "velocities", v, true)?;
        let pool = self.pool()?;
        let inner = &mut self.inner;
        py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.set_fluid_velocities(&to_vectors(&rows)))))
            .map_err(to_py)
    }
    /// Replace the fluid positions (N × dim, in the current row order; wall and nozzle rows
    /// must be unchanged) and re-evaluate the rates. The particles are then re-sorted into
    /// cell order: read `ids` again to follow them.
    #[setter]
    fn set_positions(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<()> {
        self.check_idle("positions")?;
        let rows = self.real_array(py, "positions", x, true)?;
        let pool = self.pool()?;
        let inner = &mut self.inner;
        py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.set_fluid_positions(&to_vectors(&rows)))))
            .map_err(to_py)
    }
    /// Replace the fluid densities (N values; wall and nozzle rows are ignored): the pressure
    /// follows from the equation of state. Rates are re-evaluated.
    #[setter]
    fn set_density(&mut self, py: Python<'_>, rho: &Bound<'_, PyAny>) -> PyResult<()> {
        self.check_idle("density")?;
        let values = self.real_array(py, "density", rho, false)?;
        let pool = self.pool()?;
        let inner = &mut self.inner;
        py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.set_fluid_density(&values)))).map_err(to_py)
    }
    /// Replace the fluid pressures (N values; wall and nozzle rows are ignored) through the
    /// inverse equation of state (the density is what is stored). Rates are re-evaluated.
    #[setter]
    fn set_pressure(&mut self, py: Python<'_>, p: &Bound<'_, PyAny>) -> PyResult<()> {
        self.check_idle("pressure")?;
        let values = self.real_array(py, "pressure", p, false)?;
        let pool = self.pool()?;
        let inner = &mut self.inner;
        py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.set_fluid_pressure(&values)))).map_err(to_py)
    }
    #[getter]
    fn density(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        with_sim!(&self.inner, s => s.particles.rho.clone().into_pyarray(py).unbind())
    }
    #[getter]
    fn pressure(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        with_sim!(&self.inner, s => s.particles.p.clone().into_pyarray(py).unbind())
    }
    #[getter]
    fn mass(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        with_sim!(&self.inner, s => s.particles.m.clone().into_pyarray(py).unbind())
    }
    /// 0 = fluid, 1 = wall, 2 = nozzle buffer (not yet released).
    #[getter]
    fn kind(&self, py: Python<'_>) -> Py<PyArray1<u8>> {
        with_sim!(&self.inner, s => s.particles.kind.iter().map(|&k| k as u8).collect::<Vec<u8>>().into_pyarray(py).unbind())
    }
    /// Stable particle identities (the arrays are reordered by cell every step).
    #[getter]
    fn ids(&self, py: Python<'_>) -> Py<PyArray1<u64>> {
        with_sim!(&self.inner, s => s.particles.id.clone().into_pyarray(py).unbind())
    }
    /// The resolved physical settings: the model (`sphjet::model::Model`) through serde, with
    /// `h_over_dx`, `viscosity` (the largest η, for the viscous Δt limit) and `terms` (the
    /// active terms' names) added. A term that is off is None.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = with_sim!(&self.inner, s => serde_json::to_string(&Parameters::of(&s.model)))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
    /// The scene as a complete TOML template (every key; unset ones commented).
    #[getter]
    fn scene_toml(&self) -> String {
        self.inner.scene().to_toml()
    }
    /// Kinetic energy, momentum, max |ρ/ρ0 − 1|, particle counts, time, step, Δt and the mass
    /// balance: `Diagnostics` through serde, its `mass_balance` flattened (`mass_initial`,
    /// `mass_in`, `mass_out`, `particles_initial`, `particles_in`, `particles_out`).
    /// Non-finite values come out as None, as they do in summary.json.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (inner, pool) = (&self.inner, self.pool()?);
        let dg = py.detach(|| in_pool(pool.as_deref(), || with_sim!(inner, s => s.diagnostics())));
        diagnostics_object(py, &dg)
    }
    /// Outward probe crossings so far, one row each: time, radius, x, y, z, vx, vy, vz, mass, origin.
    fn crossings(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        let rows = with_sim!(&self.inner, s => crate::io::crossing_rows(&s.sources.crossings));
        let n = rows.len() / crate::io::CROSSING_COLUMNS.len();
        Array2::from_shape_vec((n, crate::io::CROSSING_COLUMNS.len()), rows).expect("shape").into_pyarray(py).unbind()
    }
    /// The gauges' samples so far, as gauges.csv holds them: a dict of 1-D arrays keyed by
    /// column (`time`, `NAME.pressure`, ..., `NAME.elevation`); NaN where a gauge was dry.
    fn gauges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        with_sim!(&self.inner, s => gauges_dict(py, s))
    }
    /// Per nozzle: diameter, speed, number of lattice columns, particle mass, mass flux, released count.
    fn nozzles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        with_sim!(&self.inner, s => {
            for n in &s.sources.nozzles {
                let d = PyDict::new(py);
                d.set_item("diameter", n.diameter)?;
                d.set_item("speed", n.speed)?;
                d.set_item("columns", n.columns.len())?;
                d.set_item("particle_mass", n.mass)?;
                d.set_item("mass_flux", n.mass_flux())?;
                d.set_item("released", n.released)?;
                list.append(d)?;
            }
        });
        Ok(list)
    }
    fn __repr__(&self) -> String {
        with_sim!(&self.inner, s => format!(
            "Simulation(scene={:?}, dim={}, n_particles={}, time={:.6e}, n_steps={})",
            s.scene.name, s.scene.dim, s.n_particles(), s.time, s.n_steps
        ))
    }
}

/// What `Simulation.parameters` returns: the model and three values derived from it.
#[derive(serde::Serialize)]
struct Parameters<'a> {
    #[serde(flatten)]
    model: &'a crate::model::Model,
    h_over_dx: f64,
    viscosity: f64,
    terms: Vec<&'static str>,
}

impl<'a> Parameters<'a> {
    fn of(m: &'a crate::model::Model) -> Self {
        Self { model: m, h_over_dx: m.h / m.dx, viscosity: m.eta_max(), terms: m.active_terms() }
    }
}

/// `Diagnostics` as JSON with `mass_balance` flattened into the top level, its `initial`
/// named `mass_initial` (the keys `Simulation.diagnostics()` has always had).
fn flat_diagnostics(dg: &crate::Diagnostics) -> serde_json::Value {
    let mut v = serde_json::to_value(dg).unwrap_or_default();
    if let Some(obj) = v.as_object_mut() {
        if let Some(serde_json::Value::Object(balance)) = obj.remove("mass_balance") {
            for (k, x) in balance {
                obj.insert(if k == "initial" { "mass_initial".into() } else { k }, x);
            }
        }
    }
    v
}

/// set_threads(n): the worker threads of every simulation not given its own `threads=`, from
/// its next call on; None: back to rayon's default (all cores, or RAYON_NUM_THREADS).
#[pyfunction]
#[pyo3(signature = (n))]
fn set_threads(n: Option<i64>) -> PyResult<()> {
    let n = checked_threads(n)?.unwrap_or(0);
    DEFAULT_THREADS.store(n, std::sync::atomic::Ordering::SeqCst);
    Ok(())
}

/// Names of the built-in scenes.
#[pyfunction]
fn scenes() -> Vec<String> {
    builtin_scenes().into_iter().map(|(n, _)| n).collect()
}

/// {name: one-line description} of the built-in scenes.
#[pyfunction]
fn scene_descriptions() -> Vec<(String, String)> {
    builtin_scenes()
}

/// The full TOML of a scene with overrides applied: every key, unset ones commented.
#[pyfunction]
#[pyo3(signature = (scene, overrides=None))]
fn show_scene(scene: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    Ok(Scene::load(scene, &overrides_from(overrides)?).map_err(to_py)?.to_toml())
}

/// The particle lattice's shear moduli under a uniform pressure P, over P: `(c44, c_prime)` for
/// `kernel` ("cubic" or "wendland2") at `h_over_dx` on the square (`dim` = 2) or cubic (3)
/// lattice (`sphjet::lattice`). A liquid has none; the lattice's are not zero.
#[pyfunction]
fn lattice_shear_moduli(kernel: &str, h_over_dx: f64, dim: usize) -> PyResult<(f64, f64)> {
    use crate::kernel::KernelKind;
    let Some(kind) = KernelKind::from_name(kernel) else {
        let names: Vec<String> = KernelKind::ALL.iter().map(|k| format!("{:?}", k.name())).collect();
        return Err(PyValueError::new_err(format!("kernel: expected {}, got {kernel:?}", names.join(" or "))));
    };
    if dim != 2 && dim != 3 {
        return Err(PyValueError::new_err(format!("dim: expected 2 or 3, got {dim}")));
    }
    if !(h_over_dx.is_finite() && h_over_dx > 0.0 && h_over_dx <= 10.0) {
        return Err(PyValueError::new_err(format!("h_over_dx: expected a number in (0, 10], got {h_over_dx}")));
    }
    let g = crate::lattice::shear_moduli_of(kind, h_over_dx, dim);
    Ok((g.c44, g.c_prime))
}

/// Run the command-line interface on `argv` (argv[0] is the program name): (exit status, the
/// output folder of `sphjet run` once it was created or resumed, else None).
#[pyfunction]
fn cli_main(py: Python<'_>, argv: Vec<String>) -> (i32, Option<std::path::PathBuf>) {
    let exit = py.detach(|| crate::cli::main(argv));
    (exit.code, exit.output_dir)
}

/// The mesh reader behind `[[block]] mesh` and `[[wall]] mesh`: `sphjet.geometry`'s `fill`
/// and `wall_layers`, called with the GIL taken back.
fn read_mesh(
    path: &str,
    dim: usize,
    dx: f64,
    origin: &[f64],
    fill: crate::builder::MeshFill,
) -> Result<Vec<f64>, String> {
    Python::attach(|py| -> PyResult<Vec<f64>> {
        let geometry = py.import("sphjet.geometry")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("dim", dim)?;
        let points = match fill {
            crate::builder::MeshFill::Fluid => {
                geometry.getattr("fill")?.call((path, dx, origin.to_vec()), Some(&kwargs))?
            }
            crate::builder::MeshFill::Wall { layers, solid } => {
                kwargs.set_item("side", if solid == crate::scene::MeshSide::Inside { "inside" } else { "outside" })?;
                geometry.getattr("wall_layers")?.call((path, dx, origin.to_vec(), layers), Some(&kwargs))?
            }
        };
        let np = py.import("numpy")?;
        let flat: PyReadonlyArray1<'_, f64> =
            np.call_method1("ascontiguousarray", (points, "float64"))?.call_method0("ravel")?.extract()?;
        Ok(flat.as_slice()?.to_vec())
    })
    .map_err(|e| Python::attach(|py| e.value(py).to_string()))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::builder::set_mesh_reader(read_mesh);
    m.add_class::<PySimulation>()?;
    m.add_class::<StepState>()?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(scenes, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(scene_descriptions, m)?)?;
    m.add_function(wrap_pyfunction!(show_scene, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(lattice_shear_moduli, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // Defined once in Rust; python/sphjet/analysis/jets.py reads them from here.
    m.add("CROSSING_COLUMNS", PyTuple::new(m.py(), crate::io::CROSSING_COLUMNS)?)?;
    m.add("POST_IMPINGEMENT", crate::particles::POST_IMPINGEMENT)?;
    // The particle kinds' byte values, for the test that `sphjet.Kind` has the engine's.
    use crate::particles::Kind;
    let kinds = PyDict::new(m.py());
    for (name, k) in [("FLUID", Kind::Fluid), ("WALL", Kind::Wall), ("INLET", Kind::Inlet)] {
        kinds.set_item(name, k as u8)?;
    }
    m.add("KINDS", kinds)?;
    Ok(())
}

//! `uam.Sim` (the `_uam.Sim` class) and Python controllers behind the runner's controller
//! boundary.

use crate::ControllerError;
use crate::core::{Command, Core};
use crate::run::{RunSpec, load_setup, summary_and_log};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use uam_control::{
    AttitudeMeasurement, AttitudeOutput, Controller, FlightController, PositionMeasurement,
    PositionOutput,
};
use uam_run::Outcome;
use uam_run::sim::Status;
use uam_sim::world::ExternalWrench;

/// `n` finite numbers from a Python sequence or array; the error names `what`.
pub fn floats<const N: usize>(what: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    // A contiguous float64 array (what a NumPy controller returns): read in place.
    if let Ok(a) = v.cast::<PyArray1<f64>>()
        && let Ok(ro) = a.try_readonly()
        && let Ok(xs) = ro.as_slice()
        && let Ok(arr) = <[f64; N]>::try_from(xs)
    {
        return finite(what, arr);
    }
    let xs: Vec<f64> = v.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: got a {}, expected a sequence of {N} numbers",
            v.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    let arr: [f64; N] = xs.as_slice().try_into().map_err(|_| {
        PyValueError::new_err(format!("{what}: got {} numbers, expected {N}", xs.len()))
    })?;
    finite(what, arr)
}

/// `arr` if every entry is finite; the error names `what` and the entry.
fn finite<const N: usize>(what: &str, arr: [f64; N]) -> PyResult<[f64; N]> {
    if let Some(i) = arr.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is {} (every command must be finite)",
            arr[i]
        )));
    }
    Ok(arr)
}

/// One finite number; the error names `what`.
pub fn float(what: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let x: f64 = v.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: got a {}, expected a number",
            v.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    if !x.is_finite() {
        return Err(PyValueError::new_err(format!("{what} is {x} (every command must be finite)")));
    }
    Ok(x)
}

fn arr<'py, const N: usize>(py: Python<'py>, x: &[f64; N]) -> Bound<'py, PyArray1<f64>> {
    x.to_vec().into_pyarray(py)
}

fn v3<'py>(py: Python<'py>, x: &nalgebra::Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    arr(py, &[x.x, x.y, x.z])
}

/// The position loop's measurement as a dict of arrays.
pub fn position_dict<'py>(
    py: Python<'py>,
    m: &PositionMeasurement,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t_s", m.t_s)?;
    d.set_item("p_WC", arr(py, &m.p_WC))?;
    d.set_item("p_WE", arr(py, &m.p_WE))?;
    d.set_item("euler_rad", arr(py, &m.euler_rad))?;
    match &m.surface {
        Some(s) => {
            let sd = PyDict::new(py);
            sd.set_item("p_WS", arr(py, &s.p_WS))?;
            sd.set_item("yaw_s_rad", s.yaw_s_rad)?;
            d.set_item("surface", sd)?;
        }
        None => d.set_item("surface", py.None())?,
    }
    Ok(d)
}

/// The attitude loop's measurement as a dict of arrays.
pub fn attitude_dict<'py>(
    py: Python<'py>,
    m: &AttitudeMeasurement,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("euler_rad", arr(py, &m.euler_rad))?;
    d.set_item("omega_B_rad_s", arr(py, &m.omega_B_rad_s))?;
    d.set_item("joint_rad", arr(py, &m.joint_rad))?;
    Ok(d)
}

/// Entries of [`measurement_vector`] (`uam.Sim.MEASUREMENT_FIELDS`), in order: the position
/// loop's measurement, the contact surface, the attitude loop's, and `R_WB` (row-major) of the
/// attitude loop's Euler angles.
pub const MEASUREMENT_FIELDS: [&str; 31] = [
    "t_s",
    "p_WC_x",
    "p_WC_y",
    "p_WC_z",
    "p_WE_x",
    "p_WE_y",
    "p_WE_z",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "p_WS_x",
    "p_WS_y",
    "p_WS_z",
    "yaw_s_rad",
    "att_roll_rad",
    "att_pitch_rad",
    "att_yaw_rad",
    "omega_B_x_rad_s",
    "omega_B_y_rad_s",
    "omega_B_z_rad_s",
    "joint1_rad",
    "joint2_rad",
    "R_WB_00",
    "R_WB_01",
    "R_WB_02",
    "R_WB_10",
    "R_WB_11",
    "R_WB_12",
    "R_WB_20",
    "R_WB_21",
    "R_WB_22",
];

/// The measurements as one flat vector (the layout of [`MEASUREMENT_FIELDS`]): NaN where a loop has no measurement yet (or no surface is tracked).
/// Returns whether both loops have one.
pub fn measurement_vector(
    pos: Option<&PositionMeasurement>,
    att: Option<&AttitudeMeasurement>,
    out: &mut [f64; MEASUREMENT_LEN],
) -> bool {
    out.fill(f64::NAN);
    if let Some(m) = pos {
        out[0] = m.t_s;
        out[1..4].copy_from_slice(&m.p_WC);
        out[4..7].copy_from_slice(&m.p_WE);
        out[7..10].copy_from_slice(&m.euler_rad);
        if let Some(s) = &m.surface {
            out[10..13].copy_from_slice(&s.p_WS);
            out[13] = s.yaw_s_rad;
        }
    }
    if let Some(m) = att {
        out[14..17].copy_from_slice(&m.euler_rad);
        out[17..20].copy_from_slice(&m.omega_B_rad_s);
        out[20..22].copy_from_slice(&m.joint_rad);
        let [r, p, y] = m.euler_rad;
        let (sr, cr) = r.sin_cos();
        let (sp, cp) = p.sin_cos();
        let (sy, cy) = y.sin_cos();
        // R_WB = Rz(yaw) Ry(pitch) Rx(roll) (docs/MODEL.md, "Conventions").
        out[22..31].copy_from_slice(&[
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        ]);
    }
    pos.is_some() && att.is_some()
}

/// Length of [`measurement_vector`]'s output.
pub const MEASUREMENT_LEN: usize = MEASUREMENT_FIELDS.len();

/// A mapping's item `key` (the error names the method that returned it).
fn item<'py>(d: &Bound<'py, PyAny>, key: &str, method: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key).map_err(|_| {
        PyValueError::new_err(format!(
            "{method} returned no \"{key}\" (a dict with \"{key}\" is expected)"
        ))
    })
}

/// A Python object behind the runner's controller boundary: the whole controller
/// (`position_tick(m) -> {"attitude_ref_rad", "thrust_n", "joint_ref_rad"[, "p_WE_ref"]}`,
/// `attitude_tick(m) -> {"rotor_thrust_n", "joint_ref_rad"}`), or an outer loop
/// (`reference(m) -> (p_WE_ref, yaw_ref) or None`) on top of the paper's controller. The first
/// Python error is kept (the run is then ended by the caller) and the last commands are held.
pub struct PyController<'py> {
    py: Python<'py>,
    obj: Bound<'py, PyAny>,
    name: String,
    /// The paper's controller under an outer loop (`None`: the whole controller is Python's).
    inner: Option<Controller>,
    last_position: PositionOutput,
    last_attitude: AttitudeOutput,
    pub error: Option<PyErr>,
}

impl<'py> PyController<'py> {
    /// Wraps `obj`; `paper` is the scenario's controller (its hover command is the held command
    /// before the first tick, and the inner loops of an outer-loop controller).
    pub fn new(py: Python<'py>, obj: Bound<'py, PyAny>, paper: Controller) -> PyResult<Self> {
        let whole = obj.hasattr("position_tick")? && obj.hasattr("attitude_tick")?;
        let outer = obj.hasattr("reference")?;
        if !whole && !outer {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "controller: expected a variant name, an object with position_tick(m) and attitude_tick(m) (the whole controller), or one with reference(m) (the end-effector reference on top of the paper's loops)",
            ));
        }
        let name = match obj.getattr("name") {
            Ok(n) => n.extract::<String>().unwrap_or_else(|_| "python".into()),
            Err(_) => {
                obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "python".into())
            }
        };
        Ok(Self {
            py,
            name,
            last_position: *paper.last_position_output(),
            last_attitude: *paper.last_attitude_output(),
            inner: if whole { None } else { Some(paper) },
            obj,
            error: None,
        })
    }

    fn keep(&mut self, e: PyErr) {
        if self.error.is_none() {
            self.error = Some(e);
        }
    }

    fn python_position(&mut self, m: &PositionMeasurement) -> PyResult<PositionOutput> {
        let d = position_dict(self.py, m)?;
        let out = self.obj.call_method1("position_tick", (d,))?;
        let mth = "position_tick";
        let mut o = PositionOutput {
            attitude_ref_rad: floats::<3>(
                "position_tick()[\"attitude_ref_rad\"]",
                &item(&out, "attitude_ref_rad", mth)?,
            )?,
            thrust_n: float("position_tick()[\"thrust_n\"]", &item(&out, "thrust_n", mth)?)?,
            joint_ref_rad: floats::<2>(
                "position_tick()[\"joint_ref_rad\"]",
                &item(&out, "joint_ref_rad", mth)?,
            )?,
            ..PositionOutput::default()
        };
        o.internals.p_WE_ref = match out.get_item("p_WE_ref") {
            Ok(v) if !v.is_none() => floats::<3>("position_tick()[\"p_WE_ref\"]", &v)?,
            _ => m.p_WE,
        };
        Ok(o)
    }

    fn python_attitude(&mut self, m: &AttitudeMeasurement) -> PyResult<AttitudeOutput> {
        let d = attitude_dict(self.py, m)?;
        let out = self.obj.call_method1("attitude_tick", (d,))?;
        let mth = "attitude_tick";
        let rotor = floats::<4>(
            "attitude_tick()[\"rotor_thrust_n\"]",
            &item(&out, "rotor_thrust_n", mth)?,
        )?;
        let joints =
            floats::<2>("attitude_tick()[\"joint_ref_rad\"]", &item(&out, "joint_ref_rad", mth)?)?;
        let mut o = AttitudeOutput {
            rotor_thrust_n: rotor,
            joint_ref_rad: joints,
            ..AttitudeOutput::default()
        };
        // The thrust-saturation rule compares the delivered collective with the command: the
        // rotors' sum is what a Python allocation delivers.
        o.internals.achieved_thrust_n = rotor.iter().sum();
        o.internals.yaw_scale = 1.0;
        Ok(o)
    }

    fn python_reference(&mut self, m: &PositionMeasurement) -> PyResult<Option<([f64; 3], f64)>> {
        let d = position_dict(self.py, m)?;
        let out = self.obj.call_method1("reference", (d,))?;
        if out.is_none() {
            return Ok(None);
        }
        let (p, yaw): (Bound<'py, PyAny>, Bound<'py, PyAny>) = out.extract().map_err(|_| {
            PyValueError::new_err("reference() must return (p_WE_ref, yaw_ref) or None")
        })?;
        let p = floats::<3>("reference()[0] (p_WE_ref)", &p)?;
        let yaw = float("reference()[1] (yaw_ref)", &yaw)?;
        Ok(Some((p, yaw)))
    }
}

impl FlightController for PyController<'_> {
    fn name(&self) -> &str {
        &self.name
    }
    fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput {
        if self.error.is_some() {
            return self.last_position;
        }
        if self.inner.is_some() {
            match self.python_reference(m) {
                Ok(t) => {
                    let inner = self.inner.as_mut().expect("checked");
                    inner.set_end_effector_target(t);
                    self.last_position = inner.position_tick(m);
                }
                Err(e) => self.keep(e),
            }
        } else {
            match self.python_position(m) {
                Ok(o) => {
                    // Thrust clamped to the vehicle's range is the saturation rule's business.
                    self.last_position = o;
                }
                Err(e) => self.keep(e),
            }
        }
        self.last_position
    }
    fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput {
        if self.error.is_some() {
            return self.last_attitude;
        }
        if let Some(inner) = self.inner.as_mut() {
            self.last_attitude = inner.attitude_tick(m);
        } else {
            match self.python_attitude(m) {
                Ok(o) => self.last_attitude = o,
                Err(e) => self.keep(e),
            }
        }
        self.last_attitude
    }
    fn last_position_output(&self) -> &PositionOutput {
        &self.last_position
    }
    fn last_attitude_output(&self) -> &AttitudeOutput {
        &self.last_attitude
    }
    fn set_structure_pose(&mut self, pose: [f64; 3]) {
        if let Some(i) = self.inner.as_mut() {
            i.set_structure_pose(pose);
        }
    }
}

/// The Python exception for a controller error at `t_s`: `uam.ControllerError` with the
/// original exception as its cause.
fn controller_error(py: Python<'_>, e: PyErr, t_s: f64) -> (PyErr, String) {
    let text = format!(
        "{}: {}",
        e.get_type(py).name().map(|n| n.to_string()).unwrap_or_default(),
        e.value(py)
    );
    let err = ControllerError::new_err(format!("the controller failed at t = {t_s:.3} s: {text}"));
    err.set_cause(py, Some(e));
    (err, text)
}

/// Runs a scenario with a Python controller; returns `(summary JSON, log)` or raises
/// `uam.ControllerError` (with `.summary_json` and `.log` of the run up to the failure).
#[pyfunction]
#[pyo3(signature = (scenario, controller, seed=None, overrides=None, duration_s=None))]
pub fn run_python<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    controller: Bound<'py, PyAny>,
    seed: Option<u64>,
    overrides: Option<&Bound<'py, PyDict>>,
    duration_s: Option<f64>,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let ov = crate::convert::overrides(overrides)?;
    let setup = load_setup(&RunSpec {
        scenario: &scenario,
        controller: None,
        seed,
        overrides: &ov,
        duration_s,
    })?;
    let mut core = Core::new(setup);
    let mut pc = PyController::new(py, controller, core.ctrl)?;
    let has_dob = pc.inner.is_some() && core.ctrl.params().variant.has_horizontal_dob();
    let clock = std::time::Instant::now();
    loop {
        let st = core.sim.step(&mut pc);
        if let Some(e) = pc.error.take() {
            let t = core.sim.t_s();
            let (err, text) = controller_error(py, e, t);
            core.sim.fail(Outcome::ControllerFailed { t_s: t, error: text });
            let r = core.sim.finish(pc.name(), has_dob, clock.elapsed().as_secs_f64());
            let (json, log) = summary_and_log(py, &r)?;
            let v = err.value(py);
            v.setattr("summary_json", json)?;
            v.setattr("log", log)?;
            return Err(err);
        }
        if st == Status::Ended {
            break;
        }
    }
    let r = core.sim.finish(pc.name(), has_dob, clock.elapsed().as_secs_f64());
    summary_and_log(py, &r)
}

/// One world stepped from Python at the controller's loop rate (`uam.Sim` wraps it).
#[pyclass(name = "Sim", module = "uam._uam")]
pub struct PySim {
    core: Core,
}

#[pymethods]
impl PySim {
    /// Builds the world of a scenario (as `uam.run` would run it).
    #[new]
    #[pyo3(signature = (scenario, seed=None, controller=None, overrides=None, duration_s=None))]
    fn new(
        scenario: PathBuf,
        seed: Option<u64>,
        controller: Option<String>,
        overrides: Option<&Bound<'_, PyDict>>,
        duration_s: Option<f64>,
    ) -> PyResult<Self> {
        let ov = crate::convert::overrides(overrides)?;
        let setup = load_setup(&RunSpec {
            scenario: &scenario,
            controller: controller.as_deref(),
            seed,
            overrides: &ov,
            duration_s,
        })?;
        Ok(Self { core: Core::new(setup) })
    }

    /// Back to the start (with a new noise seed if given).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) {
        self.core.reset(seed);
    }

    /// Runs `periods` control periods under one command: nothing (the paper's controller),
    /// `reference=(p_WE_ref, yaw_ref)`, or `rotor_thrust_n=[4]` with `joint_ref_rad=[2]`.
    /// With `out` (a float64 array of `len(MEASUREMENT_FIELDS)`), the measurements after the step
    /// are written into it, as [`PySim::measure`]. Returns whether the run goes on.
    #[pyo3(signature = (reference=None, rotor_thrust_n=None, joint_ref_rad=None, periods=1, out=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        reference: Option<Bound<'_, PyAny>>,
        rotor_thrust_n: Option<Bound<'_, PyAny>>,
        joint_ref_rad: Option<Bound<'_, PyAny>>,
        periods: u32,
        out: Option<Bound<'_, PyArray1<f64>>>,
    ) -> PyResult<bool> {
        if let Some(o) = &out
            && (o.len() != MEASUREMENT_LEN || !o.is_contiguous())
        {
            return Err(PyValueError::new_err(format!(
                "out: expected a contiguous float64 array of {MEASUREMENT_LEN} entries (len(Sim.MEASUREMENT_FIELDS)), got {} entries",
                o.len()
            )));
        }
        let going = self.step_command(py, reference, rotor_thrust_n, joint_ref_rad, periods)?;
        if let Some(o) = out {
            self.measure(o)?;
        }
        Ok(going)
    }

    /// Writes the measurements now into `out`, a float64 array of `len(MEASUREMENT_FIELDS)`
    /// (no allocation: the lean form of [`PySim::measurements`] for a loop in Python): the
    /// position loop's, the surface's, the attitude loop's and `R_WB` of its Euler angles, NaN
    /// where there is none yet. Returns whether both loops have a measurement.
    fn measure(&mut self, out: Bound<'_, PyArray1<f64>>) -> PyResult<bool> {
        let mut rw = out.try_readwrite().map_err(|_| {
            PyValueError::new_err("out: the array is borrowed elsewhere (pass a writable array)")
        })?;
        let buf = rw
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("out: expected a contiguous float64 array"))?;
        let n = buf.len();
        let buf: &mut [f64; MEASUREMENT_LEN] = buf.try_into().map_err(|_| {
            PyValueError::new_err(format!(
                "out: got {n} entries, expected {MEASUREMENT_LEN} (len(Sim.MEASUREMENT_FIELDS))"
            ))
        })?;
        let pos = self.core.sim.position_measurement();
        let att = self.core.sim.attitude_measurement();
        Ok(measurement_vector(pos.as_ref(), att.as_ref(), buf))
    }

    /// The names of [`PySim::measure`]'s entries, in order.
    #[classattr]
    #[allow(non_snake_case)]
    fn MEASUREMENT_FIELDS() -> Vec<&'static str> {
        MEASUREMENT_FIELDS.to_vec()
    }

    /// Whether the run has ended.
    #[getter]
    fn done(&self) -> bool {
        self.core.ended()
    }
    /// Simulated time \[s\].
    #[getter]
    fn t_s(&self) -> f64 {
        self.core.sim.t_s()
    }
    /// The physics step \[s\].
    #[getter]
    fn dt_s(&self) -> f64 {
        self.core.sim.dt_s()
    }
    /// The control period (the position loop's) \[s\].
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.core.setup.scenario.timing.position_period_s
    }
    /// The scenario's duration \[s\].
    #[getter]
    fn duration_s(&self) -> f64 {
        self.core.setup.n_steps as f64 * self.core.sim.dt_s()
    }
    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.core.setup.scenario.seed
    }
    /// The structure kind (`wall`, `cart`, `door`, `box`).
    #[getter]
    fn structure(&self) -> String {
        self.core.setup.scenario.structure.kind().to_string()
    }
    /// `"completed"` so far, or why the run ended.
    #[getter]
    fn outcome(&self) -> String {
        self.core.sim.outcome().reason()
    }
    /// The outcome's kind (`completed`, `tilt_exceeded`, ...).
    #[getter]
    fn outcome_kind(&self) -> String {
        serde_json::to_value(self.core.sim.outcome())
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string))
            .unwrap_or_default()
    }

    /// What the controller's loops see now: `{"position": {...} or None, "attitude": {...} or
    /// None}` (None before the first motion-capture delivery / gyro sample).
    fn measurements<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match self.core.sim.position_measurement() {
            Some(m) => d.set_item("position", position_dict(py, &m)?)?,
            None => d.set_item("position", py.None())?,
        }
        match self.core.sim.attitude_measurement() {
            Some(m) => d.set_item("attitude", attitude_dict(py, &m)?)?,
            None => d.set_item("attitude", py.None())?,
        }
        Ok(d)
    }

    /// The ground truth now (never seen by the controller).
    fn truth<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (pad, target) = self.core.truth_points();
        let c = self.core.sim.contact();
        let x = *self.core.sim.state();
        let setup = &self.core.setup;
        let (p_s, q_s) = setup.structure.pose_W(&x.structure);
        let speed = setup.structure.point_velocity(&x.structure, &target).norm();
        let v = &x.vehicle;
        let q = v.attitude();
        let d = PyDict::new(py);
        d.set_item("t_s", self.core.sim.t_s())?;
        d.set_item("p_WB", v3(py, &v.position_W()))?;
        d.set_item("q_WB_wxyz", arr(py, &[q.w, q.i, q.j, q.k]))?;
        d.set_item("euler_rad", arr(py, &uam_run::estimator::euler_zyx(&q)))?;
        d.set_item("v_B", arr(py, &[v.v[0], v.v[1], v.v[2]]))?;
        d.set_item("omega_B_rad_s", arr(py, &[v.v[3], v.v[4], v.v[5]]))?;
        d.set_item("joint_rad", arr(py, &[v.q[7], v.q[8]]))?;
        d.set_item("p_WE", v3(py, &pad))?;
        let cd = PyDict::new(py);
        cd.set_item("active", c.active)?;
        cd.set_item("force_on_pad_W_n", v3(py, &c.force_on_pad_W))?;
        cd.set_item("point_W_m", v3(py, &c.contact_point_W))?;
        cd.set_item("normal_force_n", c.normal_force_n)?;
        cd.set_item("penetration_m", c.penetration_m)?;
        d.set_item("contact", cd)?;
        let sd = PyDict::new(py);
        sd.set_item("q", x.structure.q.to_vec().into_pyarray(py))?;
        sd.set_item("v", x.structure.v.to_vec().into_pyarray(py))?;
        sd.set_item("p_W", v3(py, &p_s))?;
        sd.set_item("yaw_rad", uam_run::estimator::euler_zyx(&q_s)[2])?;
        sd.set_item("push_target_W", v3(py, &target))?;
        sd.set_item("speed_m_s", speed)?;
        d.set_item("structure", sd)?;
        d.set_item("first_contact_s", self.core.sim.first_contact_s())?;
        Ok(d)
    }

    /// Holds an external wrench from now on (W frame, N and N m): on the vehicle's base at its
    /// origin, and on the structure at `structure_point_W`; zeros remove it.
    #[allow(non_snake_case)]
    #[pyo3(signature = (vehicle_force_W=None, vehicle_torque_W=None, structure_force_W=None, structure_point_W=None))]
    fn set_external_wrench(
        &mut self,
        vehicle_force_W: Option<Bound<'_, PyAny>>,
        vehicle_torque_W: Option<Bound<'_, PyAny>>,
        structure_force_W: Option<Bound<'_, PyAny>>,
        structure_point_W: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let get = |name: &str, v: Option<Bound<'_, PyAny>>| -> PyResult<nalgebra::Vector3<f64>> {
            Ok(match v {
                Some(v) => nalgebra::Vector3::from(floats::<3>(name, &v)?),
                None => nalgebra::Vector3::zeros(),
            })
        };
        let sf = get("structure_force_W", structure_force_W)?;
        let sp = match structure_point_W {
            Some(p) => nalgebra::Vector3::from(floats::<3>("structure_point_W", &p)?),
            None if sf != nalgebra::Vector3::zeros() => {
                let (_, target) = self.core.truth_points();
                target
            }
            None => nalgebra::Vector3::zeros(),
        };
        self.core.set_external(ExternalWrench {
            vehicle_force_W_n: get("vehicle_force_W", vehicle_force_W)?,
            vehicle_torque_W_n_m: get("vehicle_torque_W", vehicle_torque_W)?,
            structure_force_W_n: sf,
            structure_point_W_m: sp,
        });
        Ok(())
    }

    /// The hover thrust per rotor \[N\] and the nominal mass \[kg\] (for a controller of one's own).
    fn vehicle_nominal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.core.setup.controller;
        let d = PyDict::new(py);
        d.set_item("mass_kg", p.nominal.mass_kg)?;
        d.set_item("inertia_kg_m2", arr(py, &p.nominal.inertia_kg_m2))?;
        d.set_item("hover_thrust_n", p.hover_thrust_n)?;
        let r = &p.nominal.rotors;
        let xs: Vec<[f64; 6]> = r
            .iter()
            .map(|r| [r.x_m, r.y_m, r.yaw_m, r.thrust_min_n, r.thrust_max_n, r.time_constant_s])
            .collect();
        d.set_item("rotors_x_y_yaw_min_max_tau", xs)?;
        Ok(d)
    }

    /// `(summary JSON, log)` of the run so far (`uam.Sim.result()` makes it a `RunResult`).
    #[pyo3(signature = (name=None))]
    fn result<'py>(
        &self,
        py: Python<'py>,
        name: Option<String>,
    ) -> PyResult<(String, Bound<'py, PyDict>)> {
        summary_and_log(py, &self.core.result(name.as_deref()))
    }
}

impl PySim {
    /// [`PySim::step`]'s command and stepping.
    fn step_command(
        &mut self,
        py: Python<'_>,
        reference: Option<Bound<'_, PyAny>>,
        rotor_thrust_n: Option<Bound<'_, PyAny>>,
        joint_ref_rad: Option<Bound<'_, PyAny>>,
        periods: u32,
    ) -> PyResult<bool> {
        let cmd = match (reference, rotor_thrust_n, joint_ref_rad) {
            (None, None, None) => Command::Paper,
            (Some(r), None, None) => {
                let (p, yaw): (Bound<'_, PyAny>, f64) = r.extract().map_err(|_| {
                    PyValueError::new_err("reference: expected (p_WE_ref [x, y, z], yaw_ref)")
                })?;
                let p = floats::<3>("reference[0] (p_WE_ref)", &p)?;
                if !yaw.is_finite() {
                    return Err(PyValueError::new_err(format!("reference[1] (yaw_ref) is {yaw}")));
                }
                Command::Reference(p, yaw)
            }
            (None, Some(t), j) => {
                let rotor = floats::<4>("rotor_thrust_n", &t)?;
                let joints = match j {
                    Some(j) => floats::<2>("joint_ref_rad", &j)?,
                    None => [0.0; 2],
                };
                Command::Direct { rotor_thrust_n: rotor, joint_ref_rad: joints }
            }
            _ => {
                return Err(PyValueError::new_err(
                    "step: give reference, or rotor_thrust_n (with joint_ref_rad), not both",
                ));
            }
        };
        let core = &mut self.core;
        Ok(py.detach(|| core.step(cmd, periods)))
    }
}

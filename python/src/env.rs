//! The Gymnasium environments' worlds (`uam/CartPush-v0`, `uam/DoorOpen-v0`) in Rust, so that a
//! vector environment steps N of them in threads with the GIL released. docs/PYTHON.md
//! ("Gymnasium environments") documents the spaces and the reward; python/uam/gym.py wraps these.

use crate::core::{Command, Core};
use crate::run::{RunSpec, load_setup};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use uam_control::math::wrap_angle;

/// Observation size.
pub const OBS_DIM: usize = 13;
/// Action size.
pub const ACT_DIM: usize = 2;
/// Control periods per environment step (0.1 s at the default 10 ms position loop).
pub const DEFAULT_FRAME_SKIP: u32 = 10;
/// Reward per metre (cart) or radian (door) of progress.
const PROGRESS_GAIN: f64 = 10.0;
/// Penalty per rad^2 of tilt per environment step.
const TILT_COST: f64 = 0.1;
/// Penalty per unit of action squared per environment step.
const ACTION_COST: f64 = 0.01;
/// Penalty on a loss of control.
const FAIL_COST: f64 = 10.0;

/// One environment's world: the paper's controller under an end-effector reference.
pub struct EnvWorld {
    core: Core,
    frame_skip: u32,
    rotates: bool,
    /// Measured surface target and normal yaw at the first measurement (progress measured from it).
    surface0: Option<([f64; 3], f64)>,
    /// True progress (m along the first normal, or rad of rotation) at the last step.
    progress: f64,
    /// True structure pose at reset.
    pose0: ([f64; 2], f64),
    n0: [f64; 2],
    pub last_obs: [f32; OBS_DIM],
}

impl EnvWorld {
    pub fn new(core: Core, frame_skip: u32) -> Self {
        let rotates = core.setup.structure.is_hinged();
        let mut w = Self {
            core,
            frame_skip: frame_skip.max(1),
            rotates,
            surface0: None,
            progress: 0.0,
            pose0: ([0.0; 2], 0.0),
            n0: [1.0, 0.0],
            last_obs: [0.0; OBS_DIM],
        };
        w.reset(None);
        w
    }

    /// Truth: the structure's pose `([x, y], yaw)`.
    fn pose(&self) -> ([f64; 2], f64) {
        let x = self.core.sim.state();
        let (p, q) = self.core.setup.structure.pose_W(&x.structure);
        ([p.x, p.y], uam_run::estimator::euler_zyx(&q)[2])
    }

    fn true_progress(&self) -> f64 {
        let (p, yaw) = self.pose();
        if self.rotates {
            wrap_angle(yaw - self.pose0.1).abs()
        } else {
            (p[0] - self.pose0.0[0]) * self.n0[0] + (p[1] - self.pose0.0[1]) * self.n0[1]
        }
    }

    /// Back to the start (a new seed if given); the first observation is taken after the first
    /// control period under the paper's controller (the first motion-capture delivery).
    pub fn reset(&mut self, seed: Option<u64>) -> [f32; OBS_DIM] {
        self.core.reset(seed);
        self.surface0 = None;
        self.pose0 = self.pose();
        // The push direction: into the face (its normal points out, toward the vehicle).
        let n = self.core.setup.structure.face(&self.core.sim.state().structure).normal_W;
        let h = (n.x * n.x + n.y * n.y).sqrt().max(1e-12);
        self.n0 = [-n.x / h, -n.y / h];
        self.progress = 0.0;
        // Until motion capture delivers there is nothing to observe: one period of the paper's
        // hover.
        while self.core.sim.position_measurement().is_none_or(|m| m.surface.is_none())
            && !self.core.ended()
        {
            self.core.step(Command::Paper, 1);
        }
        self.progress = self.true_progress();
        self.last_obs = self.observe();
        self.last_obs
    }

    /// The observation now (measurements only, docs/PYTHON.md).
    fn observe(&mut self) -> [f32; OBS_DIM] {
        let mut o = [0f32; OBS_DIM];
        let Some(m) = self.core.sim.position_measurement() else { return o };
        let Some(s) = m.surface else { return o };
        let s0 = *self.surface0.get_or_insert((s.p_WS, s.yaw_s_rad));
        for i in 0..3 {
            o[i] = (m.p_WE[i] - s.p_WS[i]) as f32;
        }
        o[3] = wrap_angle(m.euler_rad[2] - s.yaw_s_rad) as f32;
        o[4] = m.euler_rad[0] as f32;
        o[5] = m.euler_rad[1] as f32;
        if let Some(a) = self.core.sim.attitude_measurement() {
            for i in 0..3 {
                o[6 + i] = a.omega_B_rad_s[i] as f32;
            }
        }
        o[9] = if self.rotates {
            wrap_angle(s.yaw_s_rad - s0.1).abs() as f32
        } else {
            let n = [s0.1.cos(), s0.1.sin()];
            ((s.p_WS[0] - s0.0[0]) * n[0] + (s.p_WS[1] - s0.0[1]) * n[1]) as f32
        };
        let d = self.core.ctrl.last_position_output().internals.d_u_hat_m_s2;
        o[10] = d[0] as f32;
        o[11] = d[1] as f32;
        o[12] =
            (self.core.sim.t_s() / (self.core.setup.n_steps as f64 * self.core.sim.dt_s())) as f32;
        o
    }

    /// The end-effector reference of an action (clipped to [-1, 1]): `a[0]` the depth behind
    /// the measured face, 0.15 + 0.25 a0 in [-0.10, 0.40] m, `a[1]` the offset along the face,
    /// 0.15 a1 m; at the face's contact height, the yaw the face's normal.
    fn command(&mut self, a: [f64; ACT_DIM]) -> Command {
        let Some(s) = self.core.sim.position_measurement().and_then(|m| m.surface) else {
            return Command::Paper;
        };
        let a0 = a[0].clamp(-1.0, 1.0);
        let a1 = a[1].clamp(-1.0, 1.0);
        let depth = 0.15 + 0.25 * a0;
        let side = 0.15 * a1;
        let (sn, cs) = s.yaw_s_rad.sin_cos();
        let p = [s.p_WS[0] + depth * cs - side * sn, s.p_WS[1] + depth * sn + side * cs, s.p_WS[2]];
        Command::Reference(p, s.yaw_s_rad)
    }

    /// One environment step: `frame_skip` control periods under the action's reference. Returns
    /// `(reward, terminated, truncated)`; the observation is in `last_obs`.
    pub fn step(&mut self, a: [f64; ACT_DIM]) -> (f64, bool, bool) {
        if self.core.ended() {
            return (
                0.0,
                !self.core.sim.outcome().is_completed(),
                self.core.sim.outcome().is_completed(),
            );
        }
        let cmd = self.command(a);
        self.core.step(cmd, self.frame_skip);
        let p = self.true_progress();
        let e = uam_run::estimator::euler_zyx(&self.core.sim.vehicle().attitude());
        let a2 = a[0].clamp(-1.0, 1.0).powi(2) + a[1].clamp(-1.0, 1.0).powi(2);
        let mut r = PROGRESS_GAIN * (p - self.progress)
            - TILT_COST * (e[0] * e[0] + e[1] * e[1])
            - ACTION_COST * a2;
        self.progress = p;
        let ended = self.core.ended();
        let failed = ended && !self.core.sim.outcome().is_completed();
        if failed {
            r -= FAIL_COST;
        }
        self.last_obs = self.observe();
        (r, failed, ended && !failed)
    }

    pub fn outcome(&self) -> String {
        self.core.sim.outcome().reason()
    }
}

fn check_action(a: &[f64], which: usize) -> PyResult<[f64; ACT_DIM]> {
    let arr: [f64; ACT_DIM] = a.try_into().map_err(|_| {
        PyValueError::new_err(format!(
            "action {which}: got {} numbers, expected {ACT_DIM}",
            a.len()
        ))
    })?;
    if let Some(i) = arr.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "action {which}[{i}] is {} (actions must be finite)",
            arr[i]
        )));
    }
    Ok(arr)
}

fn build(
    scenario: &PathBuf,
    seed: Option<u64>,
    duration_s: Option<f64>,
    frame_skip: u32,
) -> PyResult<EnvWorld> {
    let setup =
        load_setup(&RunSpec { scenario, controller: None, seed, overrides: &[], duration_s })?;
    Ok(EnvWorld::new(Core::new(setup), frame_skip))
}

/// One environment's world (`uam.gym` wraps it as a `gymnasium.Env`).
#[pyclass(name = "PushEnv", module = "uam._uam")]
pub struct PyPushEnv {
    world: EnvWorld,
    title: String,
}

#[pymethods]
impl PyPushEnv {
    #[new]
    #[pyo3(signature = (scenario, duration_s=None, frame_skip=DEFAULT_FRAME_SKIP, seed=None))]
    fn new(
        scenario: PathBuf,
        duration_s: Option<f64>,
        frame_skip: u32,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let world = build(&scenario, seed, duration_s, frame_skip)?;
        let title = world.core.setup.scenario.name.clone();
        Ok(Self { world, title })
    }

    /// Back to the start; returns the first observation.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f32>> {
        let w = &mut self.world;
        let o = py.detach(|| w.reset(seed));
        o.to_vec().into_pyarray(py)
    }

    /// One step; returns `(obs, reward, terminated, truncated)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: Vec<f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool)> {
        let a = check_action(&action, 0)?;
        let w = &mut self.world;
        let (r, term, trunc) = py.detach(|| w.step(a));
        Ok((self.world.last_obs.to_vec().into_pyarray(py), r, term, trunc))
    }

    /// Why the run ended (or `completed`).
    #[getter]
    fn outcome(&self) -> String {
        self.world.outcome()
    }

    /// Simulated time \[s\].
    #[getter]
    fn t_s(&self) -> f64 {
        self.world.core.sim.t_s()
    }

    /// The scene now as an `(H, W, 3)` uint8 image (the animation's top and side views).
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let setup = &self.world.core.setup;
        let p = uam_viz::scene::SceneParams::new(setup.robot.clone(), setup.structure.clone());
        let rows = &self.world.core.sim.log().rows;
        let (w, h) = uam_viz::animate::GIF_SIZE;
        let rgb = if rows.is_empty() {
            vec![255u8; (3 * w * h) as usize]
        } else {
            let title = format!("{} t = {:.2} s", self.title, self.world.core.sim.t_s());
            uam_viz::animate::render_rgb(&p, rows, &title)
                .map_err(pyo3::exceptions::PyRuntimeError::new_err)?
        };
        let a = numpy::ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), rgb)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }
}

/// What a vector step returns: observations, rewards, terminated, truncated.
type VecStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// Runs `f` on every world, on `1 + pool's` threads: the calling thread and the pool's workers
/// each take the next world from a shared counter until none is left (the caller works from the
/// start instead of handing the batch to the pool and sleeping until it is done; a worker that
/// wakes late takes fewer worlds). Each world is stepped by exactly one thread, so the results do
/// not depend on the threads.
fn for_each_world<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    worlds: &mut [EnvWorld],
    out: &mut [T],
    f: impl Fn(usize, &mut EnvWorld) -> T + Sync,
) {
    let cells: Vec<Mutex<(&mut EnvWorld, &mut T)>> =
        worlds.iter_mut().zip(out.iter_mut()).map(Mutex::new).collect();
    let next = AtomicUsize::new(0);
    let work = || {
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(cell) = cells.get(i) else { break };
            // Never contended: each index is taken once.
            let mut guard = cell.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let (w, o) = &mut *guard;
            **o = f(i, w);
        }
    };
    match pool {
        None => work(),
        // No more workers than worlds beside the caller's first.
        Some(p) => p.in_place_scope(|s| {
            for _ in 0..p.current_num_threads().min(cells.len().saturating_sub(1)) {
                s.spawn(|_| work());
            }
            work();
        }),
    }
}

/// N worlds stepped together in Rust threads (the caller's and a rayon pool's: `num_threads` in
/// all), the GIL released. Autoreset is the caller's (Gymnasium's next-step mode:
/// `step(actions, reset_mask)` resets the worlds of the mask instead of stepping them).
#[pyclass(name = "VecPushEnv", module = "uam._uam")]
pub struct PyVecPushEnv {
    worlds: Vec<EnvWorld>,
    /// The workers beside the calling thread (none for one thread).
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    seeds: Vec<u64>,
    episode: Vec<u64>,
}

#[pymethods]
impl PyVecPushEnv {
    #[new]
    #[pyo3(signature = (scenario, num_envs, duration_s=None, frame_skip=DEFAULT_FRAME_SKIP, num_threads=None))]
    fn new(
        scenario: PathBuf,
        num_envs: usize,
        duration_s: Option<f64>,
        frame_skip: u32,
        num_threads: Option<usize>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs: got 0, expected at least 1"));
        }
        let first = build(&scenario, None, duration_s, frame_skip)?;
        let setup = first.core.setup.clone();
        let mut worlds = vec![first];
        for _ in 1..num_envs {
            worlds.push(EnvWorld::new(Core::new(setup.clone()), frame_skip));
        }
        let threads = match num_threads {
            Some(0) => {
                return Err(PyValueError::new_err("num_threads: got 0, expected at least 1"));
            }
            Some(t) => t,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .build()
                    .map_err(|e| PyValueError::new_err(format!("num_threads: {e}")))?,
            )
        } else {
            None
        };
        Ok(Self {
            seeds: vec![setup.scenario.seed; num_envs],
            episode: vec![0; num_envs],
            worlds,
            pool,
            threads,
        })
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.worlds.len()
    }

    /// Threads that step the worlds (the caller's and the pool's).
    #[getter]
    fn num_threads(&self) -> usize {
        self.threads
    }

    /// Resets every world; world `i` gets seed `seed + i` (or its scenario's seed + i);
    /// returns the observations `(N, 13)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray2<f32>> {
        let base = seed.unwrap_or(self.seeds[0]);
        for (i, s) in self.seeds.iter_mut().enumerate() {
            *s = base.wrapping_add(i as u64);
        }
        self.episode.iter_mut().for_each(|e| *e = 0);
        let (worlds, seeds, pool) = (&mut self.worlds, &self.seeds, self.pool.as_ref());
        let mut out = vec![(); worlds.len()];
        py.detach(|| {
            for_each_world(pool, worlds, &mut out, |i, w| {
                w.reset(Some(seeds[i]));
            })
        });
        self.obs(py)
    }

    /// Steps every world with its action row (the worlds of `reset_mask` are reset instead, with
    /// the next seed of their sequence, reward 0); returns `(obs (N, 13), reward (N,),
    /// terminated (N,), truncated (N,))`.
    #[pyo3(signature = (actions, reset_mask=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        reset_mask: Option<Vec<bool>>,
    ) -> PyResult<VecStep<'py>> {
        let n = self.worlds.len();
        let shape = actions.shape();
        if shape != [n, ACT_DIM] {
            return Err(PyValueError::new_err(format!(
                "actions: got shape {shape:?}, expected ({n}, {ACT_DIM})"
            )));
        }
        let a = actions.as_array();
        let mut acts = Vec::with_capacity(n);
        for i in 0..n {
            acts.push(check_action(&[a[(i, 0)], a[(i, 1)]], i)?);
        }
        let mask = reset_mask.unwrap_or_else(|| vec![false; n]);
        if mask.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset_mask: got {} entries, expected {n}",
                mask.len()
            )));
        }
        for i in 0..n {
            if mask[i] {
                self.episode[i] += 1;
            }
        }
        let seeds: Vec<u64> = (0..n)
            .map(|i| self.seeds[i].wrapping_add(self.episode[i].wrapping_mul(n as u64)))
            .collect();
        let mut out = vec![(0.0, false, false); n];
        let (worlds, pool) = (&mut self.worlds, self.pool.as_ref());
        py.detach(|| {
            for_each_world(pool, worlds, &mut out, |i, w| {
                if mask[i] {
                    w.reset(Some(seeds[i]));
                    (0.0, false, false)
                } else {
                    w.step(acts[i])
                }
            })
        });
        let r: Vec<f64> = out.iter().map(|o| o.0).collect();
        let term: Vec<bool> = out.iter().map(|o| o.1).collect();
        let trunc: Vec<bool> = out.iter().map(|o| o.2).collect();
        Ok((self.obs(py), r.into_pyarray(py), term.into_pyarray(py), trunc.into_pyarray(py)))
    }

    /// Simulated time of each world \[s\].
    fn t_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.worlds.iter().map(|w| w.core.sim.t_s()).collect::<Vec<_>>().into_pyarray(py)
    }
}

impl PyVecPushEnv {
    fn obs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let n = self.worlds.len();
        let flat: Vec<f32> = self.worlds.iter().flat_map(|w| w.last_obs).collect();
        numpy::ndarray::Array2::from_shape_vec((n, OBS_DIM), flat)
            .expect("n x OBS_DIM")
            .into_pyarray(py)
    }
}

//! Fixed-step Runge-Kutta 4 on a product of vector spaces and rotation groups (Runge-Kutta-Munthe-
//! Kaas, RKMK4): the plant gives derivatives, this module integrates them.
//!
//! A state `x` implements [`LieState`]: it moves along a tangent `delta` by [`LieState::retract`]
//! (`x (+) delta`; for a vector part `x + delta`, for an attitude `R exp([delta]x)` with `delta` in
//! the body frame), and [`LieState::dexp_inv`] maps a derivative evaluated at `x (+) theta` back to
//! the tangent coordinates at `x` (the inverse right Jacobian of SO(3) for an attitude, the identity
//! for a vector part). With that correction RK4 keeps its 4th order on the manifold; the quaternion
//! is renormalized after each retraction.
//!
//! Combined states (vehicle + structure) are tuples `(A, B)`: both parts step together.
// Frame-annotated names (p_WB, w_B, R_WB) follow the project's convention.
#![allow(non_snake_case)]

use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};

/// A tangent vector: a derivative or an increment of a [`LieState`].
pub trait Tangent: Copy {
    /// The zero tangent.
    fn zero() -> Self;
    /// `self += a * x`.
    fn axpy(&mut self, a: f64, x: &Self);
    /// `self = a * x` (the same bits as `zero()` then `axpy(a, x)`, up to the sign of zeros).
    #[inline]
    fn set_scaled(&mut self, a: f64, x: &Self) {
        *self = Self::zero();
        self.axpy(a, x);
    }
    /// `self = a_0 x_0 + a_1 x_1 + ...` over `terms` (zero for none), summed left to right: the
    /// bits of `set_scaled(a_0, x_0)` then `axpy(a_i, x_i)` for the others (large tangents
    /// override it to write each entry once instead of once per term).
    #[inline]
    fn set_lincomb(&mut self, terms: &[(f64, &Self)]) {
        match terms.split_first() {
            Some(((a, x), rest)) => {
                self.set_scaled(*a, x);
                for (a, x) in rest {
                    self.axpy(*a, x);
                }
            }
            None => *self = Self::zero(),
        }
    }
}

/// `out[i] = a_0 x_0[i] + a_1 x_1[i] + ...` over the `M` terms, summed left to right
/// ([`Tangent::set_lincomb`] for tangents made of arrays: each entry written once).
#[inline(always)]
pub(crate) fn lincomb_array<const N: usize, const M: usize>(
    out: &mut [f64; N],
    terms: [(f64, &[f64; N]); M],
) {
    // Summed into a local array (which nothing else can alias: the sums vectorize), then stored.
    let mut sum = terms[0].1.map(|x| terms[0].0 * x);
    for (a, x) in &terms[1..] {
        for (s, x) in sum.iter_mut().zip(x.iter()) {
            *s += a * x;
        }
    }
    *out = sum;
}

/// The body of [`Tangent::set_lincomb`] for a tangent whose `set_combination::<M>` writes each
/// entry once: up to four terms (RK4's and the three-stage methods' stage sums) through it, more
/// in the trait's order (`set_scaled` then `axpy`); the same bits either way.
macro_rules! lincomb_up_to_four {
    ($self:ident, $terms:ident) => {
        match *$terms {
            [] => *$self = Self::zero(),
            [a] => $self.set_combination([a]),
            [a, b] => $self.set_combination([a, b]),
            [a, b, c] => $self.set_combination([a, b, c]),
            [a, b, c, d] => $self.set_combination([a, b, c, d]),
            [(a, x), ref rest @ ..] => {
                $self.set_scaled(a, x);
                for (a, x) in rest {
                    $self.axpy(*a, x);
                }
            }
        }
    };
}
pub(crate) use lincomb_up_to_four;

/// A state that the integrator can advance.
pub trait LieState: Clone {
    /// Its tangent (derivative) type.
    type Tangent: Tangent;
    /// `self (+) delta`.
    fn retract(&self, delta: &Self::Tangent) -> Self;
    /// `*out = self (+) delta`, written in place (large states override it to skip the copy).
    #[inline]
    fn retract_into(&self, delta: &Self::Tangent, out: &mut Self) {
        *out = self.retract(delta);
    }
    /// Maps a derivative `rate` evaluated at `self (+) theta` into tangent coordinates at `self`
    /// (`d theta/dt`). Identity for vector spaces.
    fn dexp_inv(theta: &Self::Tangent, rate: &Self::Tangent) -> Self::Tangent {
        let _ = theta;
        *rate
    }
    /// `*rate = dexp_inv(theta, rate)`, in place.
    #[inline]
    fn dexp_inv_in_place(theta: &Self::Tangent, rate: &mut Self::Tangent) {
        *rate = Self::dexp_inv(theta, rate);
    }
}

impl Tangent for f64 {
    fn zero() -> Self {
        0.0
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self += a * x;
    }
}

impl LieState for f64 {
    type Tangent = f64;
    fn retract(&self, delta: &f64) -> f64 {
        self + delta
    }
}

impl<const N: usize> Tangent for SVector<f64, N> {
    fn zero() -> Self {
        SVector::zeros()
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self += x * a;
    }
}

impl<const N: usize> LieState for SVector<f64, N> {
    type Tangent = SVector<f64, N>;
    fn retract(&self, delta: &Self) -> Self {
        self + delta
    }
}

impl<const N: usize> Tangent for [f64; N] {
    fn zero() -> Self {
        [0.0; N]
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        for (s, x) in self.iter_mut().zip(x) {
            *s += a * x;
        }
    }
}

impl<const N: usize> LieState for [f64; N] {
    type Tangent = [f64; N];
    fn retract(&self, delta: &Self) -> Self {
        let mut out = *self;
        out.axpy(1.0, delta);
        out
    }
}

impl<A: Tangent, B: Tangent> Tangent for (A, B) {
    fn zero() -> Self {
        (A::zero(), B::zero())
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.0.axpy(a, &x.0);
        self.1.axpy(a, &x.1);
    }
}

impl<A: LieState, B: LieState> LieState for (A, B) {
    type Tangent = (A::Tangent, B::Tangent);
    fn retract(&self, d: &Self::Tangent) -> Self {
        (self.0.retract(&d.0), self.1.retract(&d.1))
    }
    fn dexp_inv(theta: &Self::Tangent, rate: &Self::Tangent) -> Self::Tangent {
        (A::dexp_inv(&theta.0, &rate.0), B::dexp_inv(&theta.1, &rate.1))
    }
}

/// Below this squared angle \[rad^2\] (|theta| < 0.05 rad) the exponential map and its inverse
/// Jacobian use their Taylor series (error below 1e-18, no trigonometric calls); RK4 increments at
/// 1 ms are far smaller unless the body spins faster than 50 rad/s.
const SERIES_ANGLE_SQ_RAD2: f64 = 0.05 * 0.05;

/// `exp(theta)` as a unit quaternion: a body-frame rotation vector \[rad\] to the rotation it
/// generates, `(cos(t/2), sin(t/2) theta / t)` with `t = |theta|`. Small angles use the Taylor
/// series of `cos(t/2)` and `sin(t/2) / t` in `t^2` (truncation below 1e-18), larger ones
/// nalgebra's `from_scaled_axis`.
#[inline]
pub fn so3_exp(theta_B: &Vector3<f64>) -> UnitQuaternion<f64> {
    let x = theta_B.norm_squared();
    if x < SERIES_ANGLE_SQ_RAD2 {
        // cos(t/2) = 1 - x/8 + x^2/384 - x^3/46080; sin(t/2)/t = 1/2 - x/48 + x^2/3840 - x^3/645120.
        let w = 1.0 + x * (-1.0 / 8.0 + x * (1.0 / 384.0 - x * (1.0 / 46080.0)));
        let s = 0.5 + x * (-1.0 / 48.0 + x * (1.0 / 3840.0 - x * (1.0 / 645_120.0)));
        UnitQuaternion::new_unchecked(Quaternion::new(
            w,
            s * theta_B.x,
            s * theta_B.y,
            s * theta_B.z,
        ))
    } else {
        UnitQuaternion::from_scaled_axis(*theta_B)
    }
}

/// `q exp(theta)`: an attitude advanced by a body-frame rotation vector \[rad\], renormalized
/// ([`uam_model::normalize_quaternion`]: one Newton step, as the product is unit to round-off).
#[inline]
pub fn so3_retract(q: &UnitQuaternion<f64>, theta_B: &Vector3<f64>) -> UnitQuaternion<f64> {
    uam_model::normalize_quaternion((q * so3_exp(theta_B)).into_inner())
}

/// Inverse right Jacobian of SO(3): `d theta/dt = J_r^-1(theta) w_B` for `R = R0 exp(theta)`.
///
/// `J_r^-1 w = w + theta x w / 2 + c(t) theta x (theta x w)` with
/// `c(t) = 1/t^2 - (1 + cos t) / (2 t sin t) = 1/12 + t^2/720 + t^4/30240 + t^6/1209600 + ...`
/// (the series below |theta| = 0.05 rad, truncation below 1e-19).
#[inline]
pub fn so3_dexp_inv(theta: &Vector3<f64>, w_B: &Vector3<f64>) -> Vector3<f64> {
    let t2 = theta.norm_squared();
    let c = if t2 < SERIES_ANGLE_SQ_RAD2 {
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 * (1.0 / 1_209_600.0)))
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let tw = theta.cross(w_B);
    w_B + tw * 0.5 + theta.cross(&tw) * c
}

/// One RK4 (RKMK4) step of length `dt_s` from `x` into `out`, with a fallible derivative `f` that
/// writes the rate at a state into its second argument (every entry; an error aborts the step and
/// leaves `out` unspecified). Allocation-free and copy-free: one stage state (`out` itself) and
/// three tangents, reused across the stages.
///
/// Stages `k1 = f(x)`, `k2 = dexp^-1(h k1 / 2, f(x (+) h k1 / 2))`, `k3` likewise from `h k2 / 2`,
/// `k4` from `h k3`; `out = x (+) h (k1 + 2 k2 + 2 k3 + k4) / 6`, summed in that order.
#[inline]
pub fn try_rk4_step_into<S, E, F>(x: &S, dt_s: f64, out: &mut S, f: F) -> Result<(), E>
where
    S: LieState,
    F: FnMut(&S, &mut S::Tangent) -> Result<(), E>,
{
    let mut scratch = [S::Tangent::zero(); 3];
    try_rk4_step_with(x, dt_s, out, &mut scratch, f)
}

/// [`try_rk4_step_into`] on the caller's three tangents `scratch` (any values on entry; every entry
/// written before it is read), so that a stepper that keeps them does not clear them per step.
#[inline]
pub fn try_rk4_step_with<S, E, F>(
    x: &S,
    dt_s: f64,
    out: &mut S,
    scratch: &mut [S::Tangent; 3],
    mut f: F,
) -> Result<(), E>
where
    S: LieState,
    F: FnMut(&S, &mut S::Tangent) -> Result<(), E>,
{
    let h = dt_s;
    let [k, th, d] = scratch;
    f(x, k)?;
    d.set_scaled(h / 6.0, k);
    th.set_scaled(0.5 * h, k);
    x.retract_into(th, out);
    f(out, k)?;
    S::dexp_inv_in_place(th, k);
    d.axpy(h / 3.0, k);
    th.set_scaled(0.5 * h, k);
    x.retract_into(th, out);
    f(out, k)?;
    S::dexp_inv_in_place(th, k);
    d.axpy(h / 3.0, k);
    th.set_scaled(h, k);
    x.retract_into(th, out);
    f(out, k)?;
    S::dexp_inv_in_place(th, k);
    d.axpy(h / 6.0, k);
    x.retract_into(d, out);
    Ok(())
}

/// An explicit Runge-Kutta method given by its Butcher tableau (`a` strictly lower triangular,
/// weights `b`; the nodes `c_i = sum_j a_ij` are implied: the derivative here does not depend on
/// time), run as RKMK on a [`LieState`] by [`try_erk_step_into`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau<const S: usize> {
    /// Stage coefficients (row `i` uses columns `0..i`).
    pub a: [[f64; S]; S],
    /// Weights of the stage derivatives in the step.
    pub b: [f64; S],
}

/// Heun's second-order method (explicit trapezoid): `k2` at `x (+) h k1`, weights 1/2, 1/2.
pub const HEUN2: Tableau<2> = Tableau { a: [[0.0, 0.0], [1.0, 0.0]], b: [0.5, 0.5] };
/// The explicit midpoint rule: `k2` at `x (+) h k1 / 2`, the step `h k2`.
pub const MIDPOINT2: Tableau<2> = Tableau { a: [[0.0, 0.0], [0.5, 0.0]], b: [0.0, 1.0] };
/// Ralston's second-order method (smallest truncation-error bound): `k2` at `x (+) 2 h k1 / 3`,
/// weights 1/4, 3/4.
pub const RALSTON2: Tableau<2> = Tableau { a: [[0.0, 0.0], [2.0 / 3.0, 0.0]], b: [0.25, 0.75] };
/// Kutta's third-order method: nodes 0, 1/2, 1, weights 1/6, 2/3, 1/6.
pub const KUTTA3: Tableau<3> = Tableau {
    a: [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [-1.0, 2.0, 0.0]],
    b: [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
};
/// Ralston's third-order method (the third-order solution of the Bogacki-Shampine 3(2) pair):
/// nodes 0, 1/2, 3/4, weights 2/9, 1/3, 4/9.
pub const RALSTON3: Tableau<3> = Tableau {
    a: [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.75, 0.0]],
    b: [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
};

/// A three-stage second-order method for steps whose stiff law is past the two-stage methods'
/// interval, its stability polynomial chosen for damping there: `k1 = f(x)`, `k2 = f(x + h k1 /
/// 6)`, `k3 = f(x + h k2 / 2)`, `x + h k3` (order 2: `sum b = 1`, `sum b c = c3 = 1/2`), so
/// `R(z) = 1 + z + z^2/2 + z^3/12` and on the negative real axis `R(-x) = (4 - (x - 2)^3) / 12`:
/// inside the unit disc up to `x = 2 + 16^(1/3)` = 4.52 ([`Method::real_stability_limit`]) and
/// at most 0.41 in magnitude on `[1.8, 4.07]`, the stretch it takes (past Heun's 1.8 up to its own
/// [`Method::h_lambda_max`]), where Heun's two halves damp by up to 1 and the Runge-Kutta-
/// Chebyshev polynomial of three stages (the classical stabilized method, tuned for the longest
/// interval, not for damping) by up to 0.93. The `z^3` coefficient is the one free choice of a
/// three-stage second-order polynomial (a minimax of `|R|` on that stretch, as Ketcheson and
/// Ahmadia's optimal stability polynomials are found for a given spectrum); each stage's own
/// polynomial (`1 - x / 6`, `1 - x / 2 + x^2 / 12`) is within 1 there too.
pub const DAMPED3: Tableau<3> =
    Tableau { a: [[0.0, 0.0, 0.0], [1.0 / 6.0, 0.0, 0.0], [0.0, 0.5, 0.0]], b: [0.0, 0.0, 1.0] };

/// The explicit method the world's step uses ([`crate::world::World`]). Every one is run as RKMK
/// (the attitude's stage derivatives mapped back by [`so3_dexp_inv`]), with the same located
/// events and friction splits; they differ in order, stages per step and stability interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Classical RK4: four stages, fourth order, real stability interval 2.785.
    Rk4,
    /// [`KUTTA3`]: three stages, third order, real stability interval 2.513 (the default before
    /// Heun's RK2; docs/ACCURACY.md).
    Kutta3,
    /// [`RALSTON3`]: three stages, third order, real stability interval 2.513.
    Ralston3,
    /// [`HEUN2`]: two stages, second order, real stability interval 2. The default: the cheapest
    /// method that keeps every shipped scenario, and 400 seeded runs of five, within 1 mm and
    /// 0.2 deg of its 1/16 ms run at the 2 ms step (docs/ACCURACY.md, the work-precision study).
    #[default]
    Heun2,
    /// [`MIDPOINT2`]: two stages, second order, real stability interval 2.
    Midpoint2,
    /// [`RALSTON2`]: two stages, second order, real stability interval 2.
    Ralston2,
    /// [`DAMPED3`]: three stages, second order, real stability interval 4.52, damped: the
    /// second-order methods' step where a stiff friction law's slope is past their own interval
    /// ([`Method::stabilized`]).
    Damped3,
}

impl Method {
    /// Every method, for studies.
    pub const ALL: [Method; 7] = [
        Method::Rk4,
        Method::Kutta3,
        Method::Ralston3,
        Method::Heun2,
        Method::Midpoint2,
        Method::Ralston2,
        Method::Damped3,
    ];

    /// Its name (`rk4`, `kutta3`, `ralston3`, `heun2`, `midpoint2`, `ralston2`, `damped3`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Kutta3 => "kutta3",
            Method::Ralston3 => "ralston3",
            Method::Heun2 => "heun2",
            Method::Midpoint2 => "midpoint2",
            Method::Ralston2 => "ralston2",
            Method::Damped3 => "damped3",
        }
    }

    /// The method of that name ([`Method::name`]), if any.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Derivative evaluations per step.
    pub fn stages(self) -> usize {
        match self {
            Method::Rk4 => 4,
            Method::Kutta3 | Method::Ralston3 | Method::Damped3 => 3,
            Method::Heun2 | Method::Midpoint2 | Method::Ralston2 => 2,
        }
    }

    /// The order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            Method::Rk4 => 4,
            Method::Kutta3 | Method::Ralston3 => 3,
            Method::Heun2 | Method::Midpoint2 | Method::Ralston2 | Method::Damped3 => 2,
        }
    }

    /// The real stability limit: the step is stable on `y' = -lambda y` for `h lambda` up to it
    /// (the real root of `|R(-z)| = 1` of the method's stability polynomial `R`: the truncated
    /// exponential of its order for every explicit method with as many stages as its order;
    /// [`DAMPED3`]'s `1 + z + z^2/2 + z^3/12`, whose interval a third stage stretches).
    pub fn real_stability_limit(self) -> f64 {
        match self {
            Method::Rk4 => 2.785,
            Method::Kutta3 | Method::Ralston3 => 2.512,
            Method::Heun2 | Method::Midpoint2 | Method::Ralston2 => 2.0,
            Method::Damped3 => 4.520,
        }
    }

    /// The largest `h lambda` of a stiff law's slope a step may take unsplit: 90 % of
    /// [`Method::real_stability_limit`] (2.5 for RK4), leaving room for the slope growing inside
    /// the step.
    pub fn h_lambda_max(self) -> f64 {
        match self {
            Method::Rk4 => 2.5,
            m => 0.9 * m.real_stability_limit(),
        }
    }

    /// The method that takes, unsplit, a step whose stiff law is past this method's
    /// [`Method::h_lambda_max`], at the same order: [`Method::Damped3`] for the second-order
    /// methods (three evaluations where two halves take four, and damping the stiff law more),
    /// none for the others (a stabilized method of their order needs more stages than halving
    /// costs).
    pub fn stabilized(self) -> Option<Method> {
        match self {
            Method::Heun2 | Method::Midpoint2 | Method::Ralston2 => Some(Method::Damped3),
            _ => None,
        }
    }
}

/// One step of the explicit method `tab` (RKMK) of length `dt_s` from `x` into `out`, with a
/// fallible derivative `f` as in [`try_rk4_step_into`]: stage `i` at `x (+) theta_i`,
/// `theta_i = h sum_j a_ij k_j`, its derivative mapped back by `dexp_inv(theta_i, .)`; the step
/// `x (+) h sum_i b_i k_i`. Zero coefficients are skipped. Allocation-free.
#[inline]
pub fn try_erk_step_into<St, E, F, const S: usize>(
    x: &St,
    dt_s: f64,
    tab: &Tableau<S>,
    out: &mut St,
    f: F,
) -> Result<(), E>
where
    St: LieState,
    F: FnMut(&St, &mut St::Tangent) -> Result<(), E>,
{
    let mut k = [St::Tangent::zero(); S];
    let mut th = St::Tangent::zero();
    try_erk_step_with(x, dt_s, tab, out, &mut k, &mut th, f)
}

/// [`try_erk_step_into`] on the caller's stage tangents `k` and increment `th` (any values on
/// entry; every entry written before it is read), so that a stepper that keeps them does not
/// clear them per step.
#[inline]
pub fn try_erk_step_with<St, E, F, const S: usize>(
    x: &St,
    dt_s: f64,
    tab: &Tableau<S>,
    out: &mut St,
    k: &mut [St::Tangent; S],
    th: &mut St::Tangent,
    mut f: F,
) -> Result<(), E>
where
    St: LieState,
    F: FnMut(&St, &mut St::Tangent) -> Result<(), E>,
{
    let h = dt_s;
    f(x, &mut k[0])?;
    for i in 1..S {
        {
            let (done, _) = k.split_at(i);
            let mut terms = [(0.0, &done[0]); S];
            let mut n = 0;
            for (a, kj) in tab.a[i].iter().zip(done) {
                if *a != 0.0 {
                    terms[n] = (h * a, kj);
                    n += 1;
                }
            }
            th.set_lincomb(&terms[..n]);
        }
        x.retract_into(th, out);
        f(out, &mut k[i])?;
        St::dexp_inv_in_place(th, &mut k[i]);
    }
    let mut terms = [(0.0, &k[0]); S];
    let mut n = 0;
    for (b, ki) in tab.b.iter().zip(k.iter()) {
        if *b != 0.0 {
            terms[n] = (h * b, ki);
            n += 1;
        }
    }
    th.set_lincomb(&terms[..n]);
    x.retract_into(th, out);
    Ok(())
}

/// One step of `method` ([`try_rk4_step_into`] for RK4, [`try_erk_step_into`] on the method's
/// tableau otherwise).
#[inline]
pub fn try_step_into<S, E, F>(method: Method, x: &S, dt_s: f64, out: &mut S, f: F) -> Result<(), E>
where
    S: LieState,
    F: FnMut(&S, &mut S::Tangent) -> Result<(), E>,
{
    match method {
        Method::Rk4 => try_rk4_step_into(x, dt_s, out, f),
        Method::Kutta3 => try_erk_step_into(x, dt_s, &KUTTA3, out, f),
        Method::Ralston3 => try_erk_step_into(x, dt_s, &RALSTON3, out, f),
        Method::Heun2 => try_erk_step_into(x, dt_s, &HEUN2, out, f),
        Method::Midpoint2 => try_erk_step_into(x, dt_s, &MIDPOINT2, out, f),
        Method::Ralston2 => try_erk_step_into(x, dt_s, &RALSTON2, out, f),
        Method::Damped3 => try_erk_step_into(x, dt_s, &DAMPED3, out, f),
    }
}

/// [`try_step_into`] on the caller's four tangents `scratch` (any values on entry; every entry
/// written before it is read): a stepper that keeps them across its steps does not clear them per
/// step. The same bits as [`try_step_into`].
#[inline]
pub fn try_step_with<S, E, F>(
    method: Method,
    x: &S,
    dt_s: f64,
    out: &mut S,
    scratch: &mut [S::Tangent; 4],
    f: F,
) -> Result<(), E>
where
    S: LieState,
    F: FnMut(&S, &mut S::Tangent) -> Result<(), E>,
{
    let (k3, rest) = scratch.split_first_chunk_mut::<3>().expect("four tangents");
    let (k2, _) = k3.split_first_chunk_mut::<2>().expect("three tangents");
    let th = &mut rest[0];
    match method {
        Method::Rk4 => try_rk4_step_with(x, dt_s, out, k3, f),
        Method::Kutta3 => try_erk_step_with(x, dt_s, &KUTTA3, out, k3, th, f),
        Method::Ralston3 => try_erk_step_with(x, dt_s, &RALSTON3, out, k3, th, f),
        Method::Heun2 => try_erk_step_with(x, dt_s, &HEUN2, out, k2, th, f),
        Method::Midpoint2 => try_erk_step_with(x, dt_s, &MIDPOINT2, out, k2, th, f),
        Method::Ralston2 => try_erk_step_with(x, dt_s, &RALSTON2, out, k2, th, f),
        Method::Damped3 => try_erk_step_with(x, dt_s, &DAMPED3, out, k3, th, f),
    }
}

/// One step of `method` with derivative `f` returned by value.
pub fn method_step<S, F>(method: Method, x: &S, dt_s: f64, mut f: F) -> S
where
    S: LieState,
    F: FnMut(&S) -> S::Tangent,
{
    let mut out = x.clone();
    let r = try_step_into::<S, core::convert::Infallible, _>(method, x, dt_s, &mut out, |s, k| {
        *k = f(s);
        Ok(())
    });
    match r {
        Ok(()) => out,
        Err(e) => match e {},
    }
}

/// One RK4 (RKMK4) step of length `dt_s` with a fallible derivative `f` (an error aborts the step):
/// [`try_rk4_step_into`] for derivatives returned by value.
#[inline]
pub fn try_rk4_step<S, E, F>(x: &S, dt_s: f64, mut f: F) -> Result<S, E>
where
    S: LieState,
    F: FnMut(&S) -> Result<S::Tangent, E>,
{
    let mut out = x.clone();
    try_rk4_step_into(x, dt_s, &mut out, |s, k| {
        *k = f(s)?;
        Ok(())
    })?;
    Ok(out)
}

/// One RK4 (RKMK4) step of length `dt_s` with derivative `f`.
pub fn rk4_step<S, F>(x: &S, dt_s: f64, mut f: F) -> S
where
    S: LieState,
    F: FnMut(&S) -> S::Tangent,
{
    match try_rk4_step::<S, core::convert::Infallible, _>(x, dt_s, |s| Ok(f(s))) {
        Ok(s) => s,
        Err(e) => match e {},
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An attitude alone, for the order tests.
    #[derive(Clone)]
    struct Att(UnitQuaternion<f64>);
    impl LieState for Att {
        type Tangent = SVector<f64, 3>;
        fn retract(&self, d: &Self::Tangent) -> Self {
            Att(so3_retract(&self.0, d))
        }
        fn dexp_inv(theta: &Self::Tangent, rate: &Self::Tangent) -> Self::Tangent {
            so3_dexp_inv(theta, rate)
        }
    }

    /// A step on kept tangents (`try_step_with`, whatever they hold on entry: NaN and huge values
    /// first, then what the previous step of another method left) equals the step that makes
    /// its own (`try_step_into`), bit for bit, for every method and over many steps.
    #[test]
    fn steps_on_kept_tangents_equal_fresh_steps() {
        type S = (Att, f64);
        let f = |(_, t): &S, d: &mut <S as LieState>::Tangent| -> Result<(), ()> {
            *d = (Vector3::new((2.0 * t).sin(), (3.0 * t).cos(), 0.5 + t), 1.0 - 0.3 * t);
            Ok(())
        };
        let mut scratch = [(Vector3::repeat(f64::NAN), 1e300); 4];
        let bits = |s: &S| (s.0.0.coords.map(f64::to_bits), s.1.to_bits());
        for method in Method::ALL {
            let start: S = (Att(UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1)), 0.0);
            let (mut a, mut b) = (start.clone(), start);
            for h in [1e-3, 0.01, 0.1, 0.3] {
                for _ in 0..20 {
                    let (xa, xb) = (a.clone(), b.clone());
                    try_step_into(method, &xa, h, &mut a, f).unwrap();
                    try_step_with(method, &xb, h, &mut b, &mut scratch, f).unwrap();
                    assert_eq!(bits(&a), bits(&b), "{}", method.name());
                }
            }
            assert!(a.1 > 0.0, "{}: the steps moved", method.name());
        }
    }

    /// The in-place step equals a textbook by-value RKMK4 step, bit for bit, on a rotation with
    /// a time-varying body rate (the attitude part exercises retract and dexp^-1).
    #[test]
    fn in_place_step_equals_the_textbook_step() {
        type S = (Att, f64);
        let f = |(_, t): &S| (Vector3::new((2.0 * t).sin(), (3.0 * t).cos(), 0.5 + t), 1.0);
        let textbook = |x: &S, h: f64| -> S {
            let k1 = f(x);
            let mut th = <S as LieState>::Tangent::zero();
            th.axpy(0.5 * h, &k1);
            let k2 = S::dexp_inv(&th, &f(&x.retract(&th)));
            let mut th = <S as LieState>::Tangent::zero();
            th.axpy(0.5 * h, &k2);
            let k3 = S::dexp_inv(&th, &f(&x.retract(&th)));
            let mut th = <S as LieState>::Tangent::zero();
            th.axpy(h, &k3);
            let k4 = S::dexp_inv(&th, &f(&x.retract(&th)));
            let mut d = <S as LieState>::Tangent::zero();
            d.axpy(h / 6.0, &k1);
            d.axpy(h / 3.0, &k2);
            d.axpy(h / 3.0, &k3);
            d.axpy(h / 6.0, &k4);
            x.retract(&d)
        };
        let (mut a, mut b): (S, S) =
            ((Att(UnitQuaternion::identity()), 0.0), (Att(UnitQuaternion::identity()), 0.0));
        for h in [1e-3, 0.01, 0.1, 0.3] {
            for _ in 0..20 {
                a = rk4_step(&a, h, f);
                b = textbook(&b, h);
                assert_eq!(a.0.0.coords.map(f64::to_bits), b.0.0.coords.map(f64::to_bits));
                assert_eq!(a.1.to_bits(), b.1.to_bits());
            }
        }
    }

    /// Every method converges at its order: on `x' = -x` and on a rotation with a time-varying
    /// body rate (RKMK: the attitude's stages mapped back by dexp^-1), the error falls by about
    /// `2^order` per halving of the step; a tableau with a wrong weight falls to first order.
    #[test]
    fn every_method_converges_at_its_order() {
        for m in Method::ALL {
            let p = 2.0_f64.powi(m.order() as i32);
            let decay = |n: usize| {
                let mut x = 1.0_f64;
                for _ in 0..n {
                    x = method_step(m, &x, 1.0 / n as f64, |x| -x);
                }
                (x - (-1.0_f64).exp()).abs()
            };
            let r = decay(20) / decay(40);
            assert!((0.85 * p..1.15 * p).contains(&r), "{}: decay ratio {r}", m.name());
            let rot = |n: usize| {
                let mut x = (Att(UnitQuaternion::identity()), 0.0_f64);
                for _ in 0..n {
                    x = method_step(m, &x, 2.0 / n as f64, |(_, t)| {
                        (Vector3::new((2.0 * t).sin(), (3.0 * t).cos(), 0.5 + t), 1.0)
                    });
                }
                x.0.0
            };
            let reference = rot(20_000);
            let r = rot(80).angle_to(&reference) / rot(160).angle_to(&reference);
            assert!((0.8 * p..1.2 * p).contains(&r), "{}: rotation ratio {r}", m.name());
        }
        // A wrong weight (Heun with 0.6 / 0.4) is first order: the test can tell.
        let bad = Tableau { a: [[0.0, 0.0], [1.0, 0.0]], b: [0.6, 0.4] };
        let decay = |n: usize| {
            let mut x = 1.0_f64;
            for _ in 0..n {
                let from = x;
                try_erk_step_into::<f64, core::convert::Infallible, _, 2>(
                    &from,
                    1.0 / n as f64,
                    &bad,
                    &mut x,
                    |s, k| {
                        *k = -s;
                        Ok(())
                    },
                )
                .unwrap();
            }
            (x - (-1.0_f64).exp()).abs()
        };
        let r = decay(20) / decay(40);
        assert!(r < 2.5, "ratio {r}");
    }

    /// Each method's stability limit is where its amplification on `y' = -lambda y` reaches
    /// magnitude 1: inside below it, outside above it (one step from y = 1).
    #[test]
    fn real_stability_limits_are_the_amplification_boundary() {
        for m in Method::ALL {
            let amp = |z: f64| method_step(m, &1.0_f64, z, |y| -y).abs();
            let lim = m.real_stability_limit();
            assert!(amp(lim - 0.01) < 1.0, "{}: {}", m.name(), amp(lim - 0.01));
            assert!(amp(lim + 0.01) > 1.0, "{}: {}", m.name(), amp(lim + 0.01));
            assert!(m.h_lambda_max() < lim && m.h_lambda_max() >= 0.89 * lim);
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
    }

    /// [`DAMPED3`]'s polynomial on `y' = -lambda y`: `R(-x) = (4 - (x - 2)^3) / 12` (one step
    /// from 1, to rounding), within 1 up to `2 + 16^(1/3)`, at most 0.41 in magnitude over the
    /// stretch it takes (`(1.8, 4.07]`, Heun's bound to its own) where Heun's two halves reach
    /// 0.66; each stage within 1 over its whole interval.
    #[test]
    fn damped3_damps_the_stretch_past_heun() {
        let (lo, hi) = (Method::Heun2.h_lambda_max(), Method::Damped3.h_lambda_max());
        assert!((lo, hi) == (1.8, 0.9 * 4.52), "{lo} {hi}");
        assert!((Method::Damped3.real_stability_limit() - (2.0 + 16f64.cbrt())).abs() < 1e-3);
        let mut worst = (0.0_f64, 0.0_f64);
        for n in 0..=4000 {
            let x = 4.519 * n as f64 / 4000.0;
            let y1 = 1.0 - x * DAMPED3.a[1][0];
            let y2 = 1.0 - x * DAMPED3.a[2][1] * y1;
            let y3 = 1.0 - x * DAMPED3.b[2] * y2;
            assert!((y3 - (4.0 - (x - 2.0).powi(3)) / 12.0).abs() < 1e-12, "{x}");
            assert_eq!(y3, method_step(Method::Damped3, &1.0_f64, x, |y| -y), "{x}");
            assert!(y1.abs() <= 1.0 && y2.abs() <= 1.0 && y3.abs() <= 1.0, "{x}");
            if x > lo && x <= hi {
                let heun_halves = method_step(Method::Heun2, &1.0_f64, x / 2.0, |y| -y).powi(2);
                worst = (worst.0.max(y3.abs()), worst.1.max(heun_halves));
            }
        }
        assert!(worst.0 < 0.41 && worst.1 > 0.66, "{worst:?}");
    }

    #[test]
    fn exponential_decay_is_fourth_order() {
        // x' = -x, x(0) = 1: x(1) = e^-1.
        let err = |n: usize| {
            let mut x = 1.0_f64;
            for _ in 0..n {
                x = rk4_step(&x, 1.0 / n as f64, |x| -x);
            }
            (x - (-1.0_f64).exp()).abs()
        };
        let r = err(10) / err(20);
        assert!((14.0..18.0).contains(&r), "ratio {r}");
    }

    #[test]
    fn rotation_with_time_varying_body_rate_is_fourth_order() {
        // R' = R [w_B(t)]x with w_B(t) = (sin 2t, cos 3t, 0.5 + t): time rides along as a state
        // (a tuple), and the error against a fine reference must fall ~16x per halving.
        let run = |n: usize| {
            let mut x = (Att(UnitQuaternion::identity()), 0.0_f64);
            let h = 2.0 / n as f64;
            for _ in 0..n {
                x = rk4_step(&x, h, |(_, t)| {
                    (Vector3::new((2.0 * t).sin(), (3.0 * t).cos(), 0.5 + t), 1.0)
                });
            }
            x.0.0
        };
        let reference = run(20_000);
        let (e1, e2) = (run(40).angle_to(&reference), run(80).angle_to(&reference));
        assert!(e1 < 1e-4, "{e1}");
        let r = e1 / e2;
        assert!((13.0..19.5).contains(&r), "ratio {r} ({e1}, {e2})");
        // Without the dexp^-1 correction the method drops to 2nd order: check the test can tell.
        #[derive(Clone)]
        struct Naive(UnitQuaternion<f64>);
        impl LieState for Naive {
            type Tangent = SVector<f64, 3>;
            fn retract(&self, d: &Self::Tangent) -> Self {
                Naive(so3_retract(&self.0, d))
            }
        }
        let naive = |n: usize| {
            let mut x = (Naive(UnitQuaternion::identity()), 0.0_f64);
            for _ in 0..n {
                x = rk4_step(&x, 2.0 / n as f64, |(_, t)| {
                    (Vector3::new((2.0 * t).sin(), (3.0 * t).cos(), 0.5 + t), 1.0)
                });
            }
            x.0.0.angle_to(&reference)
        };
        let rn = naive(40) / naive(80);
        assert!(rn < 9.0, "naive ratio {rn}");
    }

    /// The series exponential equals nalgebra's closed form (sin/cos) to round-off on both sides
    /// of the switch, and stays unit; for large angles it is the closed form itself.
    #[test]
    fn so3_exp_matches_closed_form_across_the_series_switch() {
        let axis = Vector3::new(0.3, -0.8, 0.52).normalize();
        for t in [0.0, 1e-12, 1e-6, 1e-3, 0.01, 0.03, 0.0499, 0.049_999_999, 0.05, 0.2, 2.0, 3.1] {
            let th = axis * t;
            let q = so3_exp(&th);
            let want = UnitQuaternion::from_scaled_axis(th);
            assert!((q.coords - want.coords).norm() < 4e-16, "t = {t}: {q:?} vs {want:?}");
            assert!((q.coords.norm() - 1.0).abs() < 4e-16, "t = {t}");
        }
        // An error in a series coefficient shows: x^3 / 46080 alone is 3e-13 at t = 0.049.
        let th = axis * 0.049;
        let x = th.norm_squared();
        assert!(x * x * x / 46080.0 > 100.0 * 4e-16);
    }

    /// The inverse right Jacobian's series and its closed form agree at the switch (to the
    /// closed form's cancellation error), and the series inverts the closed-form J_r below it.
    #[test]
    fn dexp_inv_series_agrees_with_closed_form_and_inverts_j_r() {
        let w = Vector3::new(1.0, 0.5, -2.0);
        let dir = Vector3::new(0.4, -0.7, 0.2).normalize();
        for t in [1e-3, 0.01, 0.03, 0.0499] {
            let th = dir * t;
            let x = so3_dexp_inv(&th, &w);
            let tx = th.cross(&x);
            let jr_x = x - tx * ((1.0 - t.cos()) / (t * t))
                + th.cross(&tx) * ((t - t.sin()) / (t * t * t));
            assert!((jr_x - w).norm() < 1e-13, "t = {t}: {}", (jr_x - w).norm());
        }
        // Just below the switch, against the closed form the other side uses.
        let th = dir * 0.049_999_999;
        let t = th.norm();
        let c = 1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin());
        let tw = th.cross(&w);
        let closed = w + tw * 0.5 + th.cross(&tw) * c;
        assert!((so3_dexp_inv(&th, &w) - closed).norm() < 1e-14);
    }

    #[test]
    fn dexp_inv_matches_series_and_inverts_right_jacobian() {
        let th = Vector3::new(0.4, -0.7, 0.2);
        let w = Vector3::new(1.0, 0.5, -2.0);
        // J_r(theta) x = x - (1-cos t)/t^2 theta x x + (t - sin t)/t^3 theta x (theta x x).
        let t = th.norm();
        let x = so3_dexp_inv(&th, &w);
        let tx = th.cross(&x);
        let jr_x =
            x - tx * ((1.0 - t.cos()) / (t * t)) + th.cross(&tx) * ((t - t.sin()) / (t * t * t));
        assert!((jr_x - w).norm() < 1e-13);
        let small = th * 1e-5;
        let xs = so3_dexp_inv(&small, &w);
        let tw = small.cross(&w);
        assert!((xs - (w + tw * 0.5 + small.cross(&tw) / 12.0)).norm() < 1e-15);
    }
}

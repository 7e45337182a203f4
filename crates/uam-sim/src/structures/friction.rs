//! Karnopp stick-slip friction, shared by the cart's floor resistance and the door's hinge.
//!
//! Karnopp's model (D. Karnopp, "Computer simulation of stick-slip friction in mechanical dynamic
//! systems", J. Dyn. Sys. Meas. Control, 1985) is memoryless, so the derivative it gives is a plain
//! function of the state and the RK4 step of the runner can evaluate it at every stage:
//!
//! - **Slip** (`|v| >= v_stick`): `f = -(F_k + b |v|) v / |v|`, kinetic (rolling) resistance plus a
//!   viscous term, opposing the motion.
//! - **Stick band** (`|v| < v_stick`): the friction takes whatever value holds the body,
//!   `f_req = -F_applied - m v / tau`, which cancels the applied force and lets the residual
//!   velocity decay with time constant `tau` (so nothing creeps and nothing chatters at v = 0),
//!   limited to the break-away force `F_s`: `f = f_req` if `|f_req| <= F_s`, else
//!   `f = F_s f_req / |f_req|` (break-away, the body accelerates out of the band).
//!
//! One refinement keeps the friction dissipative in the band: when `f_req` would push along the
//! residual velocity (an applied force already braking the body), its component along the velocity
//! is removed, so `f . v <= 0` everywhere. RK4 with step `dt` is stable in the band for
//! `dt < 2.7 tau`; the defaults (`tau = 0.02 s`) suit steps up to 5 ms.

use nalgebra::Vector2;

/// Mode of the law: slipping (`|v| >= v_stick`).
pub const MODE_SLIP: u32 = 0;
/// Mode of the law: in the stick band, holding the body.
pub const MODE_STICK: u32 = 1;
/// Mode of the law: in the stick band, limited to the break-away force (a flag).
pub const MODE_BREAKAWAY: u32 = 2;
/// Mode of the law: in the stick band, the holding force's part along the velocity removed (an
/// applied force already brakes the body; the force jumps where this starts).
pub const MODE_STICK_BRAKED: u32 = 5;

/// Levels of a stick-slip friction law, in consistent units (N, N s/m, m/s, s, kg; or the
/// rotational counterparts N m, N m s/rad, rad/s, s, kg m^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickSlip {
    /// Break-away (static) friction F_s >= 0.
    pub breakaway: f64,
    /// Kinetic (Coulomb or rolling) friction F_k >= 0 while slipping.
    pub kinetic: f64,
    /// Viscous coefficient b >= 0 while slipping.
    pub viscous: f64,
    /// Half width of the stick band v_stick > 0.
    pub v_stick: f64,
    /// Decay time constant of the residual velocity in the stick band, tau > 0.
    pub tau: f64,
    /// Mass or moment of inertia of the body the friction acts on, > 0.
    pub inertia: f64,
}

impl StickSlip {
    /// Friction force on a body moving in a plane with velocity `v` under the applied force
    /// `applied` (both 2-D vectors in the same frame).
    pub fn force_2d(&self, applied: &Vector2<f64>, v: &Vector2<f64>) -> Vector2<f64> {
        self.force_2d_with_mode(applied, v).0
    }

    /// [`Self::force_2d`] and which branch of the law gave it: [`MODE_SLIP`], [`MODE_STICK`] or
    /// [`MODE_STICK_BRAKED`], with the flag [`MODE_BREAKAWAY`] (the stick band's force limited to
    /// the break-away force). The force jumps
    /// between slip and the band and has a kink at the break-away limit, so a step that sees two
    /// modes contains an event (docs/ACCURACY.md).
    #[inline]
    pub fn force_2d_with_mode(
        &self,
        applied: &Vector2<f64>,
        v: &Vector2<f64>,
    ) -> (Vector2<f64>, u32) {
        let speed = v.norm();
        if speed >= self.v_stick {
            return (v * (-(self.kinetic + self.viscous * speed) / speed), MODE_SLIP);
        }
        let mut f = -applied - v * (self.inertia / self.tau);
        let along = f.dot(v);
        let mut mode = MODE_STICK;
        if along > 0.0 {
            // `along > 0` implies `v != 0`.
            f -= v * (along / v.norm_squared());
            mode = MODE_STICK_BRAKED;
        }
        let magnitude = f.norm();
        if magnitude > self.breakaway {
            f *= self.breakaway / magnitude;
            return (f, mode | MODE_BREAKAWAY);
        }
        (f, mode)
    }

    /// Friction force (or torque) on a body moving along one axis: the 1-D case of [`Self::force_2d`].
    pub fn force_1d(&self, applied: f64, v: f64) -> f64 {
        self.force_1d_with_mode(applied, v).0
    }

    /// [`Self::force_1d`] and its mode ([`Self::force_2d_with_mode`]).
    #[inline]
    pub fn force_1d_with_mode(&self, applied: f64, v: f64) -> (f64, u32) {
        let (f, m) = self.force_2d_with_mode(&Vector2::new(applied, 0.0), &Vector2::new(v, 0.0));
        (f.x, m)
    }
}

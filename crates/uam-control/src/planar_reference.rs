//! Pushing a box to a goal pose in the plane: the choice of the side to push and of the contact
//! point on it, on top of Algorithm 1 ([`crate::push_reference`], unchanged), and the moves that
//! leave a side and go around the box to another (no_std, no heap).
//!
//! The box (footprint `2 a x 2 b`, pose `(x, y, psi)` from motion capture) is pushed on side `k`
//! (0 rear, 1 right, 2 front, 3 left, as `uam_sim::structures::box_sliding`) along its inward
//! normal, the push heading `phi_k = psi + k pi / 2`. Algorithm 1 regulates the push along that
//! normal as for the cart; this module sets, every position tick, the contact point it pushes:
//!
//! - **Steering by the contact offset.** A push along the normal at the lateral offset `e` (left
//!   of the push heading positive) turns the box away from the pushing side, about a centre of
//!   rotation at about `rho^2 / e` on the other side (the limit surface of the footprint's
//!   friction: M. T. Mason, "Mechanics and planning of manipulator pushing operations", IJRR 1986;
//!   K. M. Lynch, H. Maekawa, K. Tanie, "Manipulation and active sensing by pushing using tactile
//!   feedback", IROS 1992): the box's heading then turns at about `v e / rho^2`, `v` its speed.
//!   The box is steered like a unicycle whose turn rate is set by `e`: `e = -k_e alpha + k_w w`,
//!   `alpha` the error of the push heading to the desired one, `w` the box's yaw rate (damping),
//!   limited to `max_offset_m` and to the side's half width less a margin, and moved at a limited
//!   rate (the pad slides along the side).
//! - **Legs along the box's axes.** The box is held at the desired yaw `psi_d` (the goal yaw, else
//!   its yaw at the start): the desired push heading of side `k` is `psi_d + k pi / 2`, and the
//!   side pushed is the one with the longest way to go along it (the goal's largest component in
//!   the frame of `psi_d`, from behind). A goal off the box's axes is reached in straight legs
//!   (a goal 1 m to the side: forward, then sideways), each steered to the desired yaw by the
//!   contact offset; a goal yaw is taken on the first leg.
//! - **Release.** Once the goal is within the distance the box goes on after the push stops
//!   along the leg (`release_m + v t_latency + v^2 / (2 a_coast)`), or once the heading error
//!   exceeds `max_heading_error`, the pad leaves the side (steps `release_step_m` back, then backs
//!   off to `clearance_m`). With the box at rest it selects again: done if the goal is within
//!   `goal_tolerance_m` (and `goal_yaw_tolerance`), else the next leg's side.
//! - **Transit.** To push another side the end-effector reference goes around the box at
//!   `clearance_m` from its sides (through the corners of the footprint grown by the clearance,
//!   the shorter way round) at `transit_speed_m_s`, its yaw turning toward the box at most at
//!   `yaw_rate_rad_s`, to the point in front of the new contact point; Algorithm 1 then approaches
//!   and pushes. Each new approach after the first is a contact switch.
//!
//! A box too heavy to move is pushed as Algorithm 1 and its safety envelope push an immovable
//! structure: the push budget holds the force below the tilt limit (a safe hold).

#![allow(non_snake_case)] // frame-annotated names (docs/ARCHITECTURE.md, "Conventions in code")

use crate::math::{Vec3, wrap_angle};
use crate::push_reference::{Phase, ReferenceOutput, ReferenceParams};
use core::f64::consts::{FRAC_PI_2, PI};

/// Tuning of the planar pushing (every field with its unit; defaults in [`PlanarParams::DEFAULT`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarParams {
    /// Goal reached: the box's centre within this of the goal \[m\].
    pub goal_tolerance_m: f64,
    /// Goal reached: the box's yaw within this of the goal yaw (if any) \[rad\].
    pub goal_yaw_tolerance_rad: f64,
    /// The push stops this far before the goal plus the coasting distance \[m\].
    pub release_m: f64,
    /// Deceleration assumed for the coasting box once the push stops \[m/s^2\].
    pub coast_decel_m_s2: f64,
    /// Time the push goes on after the release (the vehicle backing off) \[s\].
    pub release_latency_s: f64,
    /// At the release the end-effector reference steps this far out of the side \[m\].
    pub release_step_m: f64,
    /// Largest contact offset from the side's centre \[m\] (also within the side less the margin).
    pub max_offset_m: f64,
    /// Steering gain `k_e` \[m/rad\].
    pub steer_gain_m_per_rad: f64,
    /// Yaw-rate damping `k_w` \[m s/rad\].
    pub steer_damping_m_s_per_rad: f64,
    /// The contact point stays this far inside the side's edges \[m\].
    pub edge_margin_m: f64,
    /// Rate at which the contact offset moves along the side \[m/s\].
    pub offset_rate_m_s: f64,
    /// A heading error beyond this releases the side \[rad\].
    pub max_heading_error_rad: f64,
    /// Distance of the pad's centre from the sides while it leaves and goes around \[m\].
    pub clearance_m: f64,
    /// Speed of the end-effector reference while it leaves and goes around \[m/s\].
    pub transit_speed_m_s: f64,
    /// Largest yaw rate of the yaw reference while it goes around \[rad/s\].
    pub yaw_rate_rad_s: f64,
    /// The box counts as at rest below this speed \[m/s\].
    pub rest_speed_m_s: f64,
    /// Time constant of the box's speed and yaw-rate estimates \[s\].
    pub rate_filter_s: f64,
    /// Approaches after which the task stops (holds where it is) \[1\].
    pub max_approaches: u32,
    /// Within this of the goal along the leg the push becomes the finish: the pad follows a
    /// position reference to the contact point of the box at the goal \[m\].
    pub finish_m: f64,
    /// Speed of the finish's position reference \[m/s\].
    pub finish_speed_m_s: f64,
    /// The finish's reference leads the measured pad by at most this along the normal \[m\].
    pub finish_lead_m: f64,
    /// The finish's reference ends this far past the contact point of the box at the goal (the
    /// pad's indentation carrying the sliding friction) \[m\].
    pub finish_overshoot_m: f64,
    /// The steering offset fades to zero as the vehicle's heading error to the pushed side's
    /// normal grows to this \[rad\].
    pub steer_fade_rad: f64,
    /// A vehicle heading error to the pushed side's normal beyond this releases the side \[rad\].
    pub max_vehicle_heading_error_rad: f64,
}

impl PlanarParams {
    /// The defaults: goal tolerances 4 cm and 4 deg, steering 0.1 m/rad with 0.05 m s/rad damping,
    /// clearance 0.35 m, transit at 0.25 m/s.
    pub const DEFAULT: PlanarParams = PlanarParams {
        goal_tolerance_m: 0.05,
        goal_yaw_tolerance_rad: 4.0 * PI / 180.0,
        release_m: 0.01,
        coast_decel_m_s2: 1.5,
        release_latency_s: 0.6,
        release_step_m: 0.08,
        max_offset_m: 0.05,
        steer_gain_m_per_rad: 0.12,
        steer_damping_m_s_per_rad: 0.05,
        edge_margin_m: 0.05,
        offset_rate_m_s: 0.08,
        max_heading_error_rad: 75.0 * PI / 180.0,
        clearance_m: 0.35,
        transit_speed_m_s: 0.25,
        yaw_rate_rad_s: 1.0,
        rest_speed_m_s: 0.02,
        rate_filter_s: 0.1,
        max_approaches: 8,
        finish_m: 0.3,
        finish_speed_m_s: 0.05,
        finish_lead_m: 0.05,
        finish_overshoot_m: 0.01,
        steer_fade_rad: 6.0 * PI / 180.0,
        max_vehicle_heading_error_rad: 25.0 * PI / 180.0,
    };
}

impl Default for PlanarParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The task: the box's geometry and the goal pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarTask {
    /// Half the footprint's length along the box's x axis \[m\].
    pub half_length_m: f64,
    /// Half the footprint's width along the box's y axis \[m\].
    pub half_width_m: f64,
    /// Height of the contact point above the floor \[m\].
    pub push_height_m: f64,
    /// Radius of the pad \[m\] (the pad's centre is this far in front of the side at contact).
    pub pad_radius_m: f64,
    /// Goal position of the box's centre `[x, y]` in W \[m\].
    pub goal_m: [f64; 2],
    /// Goal yaw of the box's x axis \[rad\], if any.
    pub goal_yaw_rad: Option<f64>,
    /// Tuning.
    pub params: PlanarParams,
}

/// Phase of the planar pushing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanarPhase {
    /// Choose a side (the box at rest).
    #[default]
    Select,
    /// Going around the box to the chosen side.
    Transit,
    /// Algorithm 1 approaches and pushes the chosen side.
    Push,
    /// Near the goal: the pad follows a position reference to where it is with the box at the
    /// goal (the disturbance observer carries the floor's friction; no stick-slip lurch past it).
    Finish,
    /// Leaving the side.
    Release,
    /// The goal is reached (or the attempts are spent): hold.
    Done,
}

/// What the planar layer asks of the reference on this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanarCommand {
    /// Algorithm 1 on this target: the pad's centre at contact `p_s` \[m, W\] and the yaw of the
    /// side's inward normal \[rad\] (as a `SurfaceMeasurement`).
    Push {
        /// Pad centre at contact \[m\] in W.
        p_s: Vec3,
        /// Yaw of the inward normal \[rad\].
        yaw_s: f64,
    },
    /// The end-effector reference \[m, W\] and the yaw reference \[rad\] (away from the box).
    Move {
        /// End-effector reference \[m\] in W.
        p_e_r: Vec3,
        /// Yaw reference \[rad\].
        yaw_r: f64,
    },
}

const MAX_WAYPOINTS: usize = 6;

/// State of the planar pushing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarReference {
    phase: PlanarPhase,
    side: usize,
    /// The yaw the box is held at (the goal yaw, else its yaw at the start) \[rad\].
    yaw_d: f64,
    offset_m: f64,
    approaches: u32,
    last_pose: Option<[f64; 3]>,
    /// The low-passed pose (motion capture's noise filtered before differencing).
    pose_lp: [f64; 3],
    speed_m_s: f64,
    yaw_rate_rad_s: f64,
    /// The moving reference point (Release, Transit, Done) \[m, W\] and its yaw.
    ref_w: [f64; 2],
    yaw_r: f64,
    /// Transit waypoints in the box frame, and the next one.
    waypoints: [[f64; 2]; MAX_WAYPOINTS],
    n_waypoints: usize,
    next: usize,
    /// The finish's reference along the pushed side's normal \[m\].
    finish_along_m: f64,
}

/// Push heading of side `k` of a box at yaw `psi` \[rad\].
fn push_heading(psi: f64, k: usize) -> f64 {
    psi + (k % 4) as f64 * FRAC_PI_2
}

fn rot(yaw: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = libm::sincos(yaw);
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

impl PlanarReference {
    /// Starts selecting a side.
    pub const fn new() -> Self {
        Self {
            phase: PlanarPhase::Select,
            side: 0,
            yaw_d: 0.0,
            offset_m: 0.0,
            approaches: 0,
            last_pose: None,
            pose_lp: [0.0; 3],
            speed_m_s: 0.0,
            yaw_rate_rad_s: 0.0,
            ref_w: [0.0; 2],
            yaw_r: 0.0,
            waypoints: [[0.0; 2]; MAX_WAYPOINTS],
            n_waypoints: 0,
            next: 0,
            finish_along_m: 0.0,
        }
    }

    /// The phase.
    pub fn phase(&self) -> PlanarPhase {
        self.phase
    }

    /// The side pushed or chosen (0 rear, 1 right, 2 front, 3 left).
    pub fn side(&self) -> usize {
        self.side
    }

    /// The transit waypoint the reference goes to next (0 outside a transit).
    pub fn next_waypoint(&self) -> usize {
        self.next
    }

    /// Contact switches: approaches after the first.
    pub fn contact_switches(&self) -> u32 {
        self.approaches.saturating_sub(1)
    }

    /// Depth of side `k` from the centre and its half width \[m\].
    fn side_dims(t: &PlanarTask, k: usize) -> (f64, f64) {
        if k.is_multiple_of(2) {
            (t.half_length_m, t.half_width_m)
        } else {
            (t.half_width_m, t.half_length_m)
        }
    }

    /// The desired push heading for side `k` and the distance to go along it \[rad, m\]: the
    /// side's push heading with the box at the desired yaw `yaw_d`, and the goal's distance along it.
    fn desired(&self, t: &PlanarTask, pose: &[f64; 3], k: usize) -> (f64, f64) {
        let d = [t.goal_m[0] - pose[0], t.goal_m[1] - pose[1]];
        let phi_d = push_heading(self.yaw_d, k);
        let (s, c) = libm::sincos(phi_d);
        (phi_d, c * d[0] + s * d[1])
    }

    /// One position tick: the box's measured pose `[x, y, yaw]` \[m, rad\], the measured pad
    /// centre `p_e` \[m, W\], the vehicle's measured yaw \[rad\], the tick period `h` \[s\].
    pub fn update(
        &mut self,
        t: &PlanarTask,
        pose: &[f64; 3],
        p_e: &Vec3,
        yaw_rad: f64,
        h: f64,
    ) -> PlanarCommand {
        let p = &t.params;
        // Box speed and yaw rate, first-order filtered differences.
        // (Differences of the low-passed pose, low-passed again: the noise of motion capture
        // divided by the period would swamp the rest test.)
        let a = h / (p.rate_filter_s + h);
        if self.last_pose.is_some() {
            let last = self.pose_lp;
            self.pose_lp[0] += a * (pose[0] - last[0]);
            self.pose_lp[1] += a * (pose[1] - last[1]);
            self.pose_lp[2] = wrap_angle(last[2] + a * wrap_angle(pose[2] - last[2]));
            let v = libm::hypot(self.pose_lp[0] - last[0], self.pose_lp[1] - last[1]) / h;
            let w = wrap_angle(self.pose_lp[2] - last[2]) / h;
            self.speed_m_s += a * (v - self.speed_m_s);
            self.yaw_rate_rad_s += a * (w - self.yaw_rate_rad_s);
        } else {
            self.pose_lp = *pose;
            self.yaw_d = t.goal_yaw_rad.unwrap_or(pose[2]);
        }
        self.last_pose = Some(*pose);
        self.step(t, pose, p_e, yaw_rad, h)
    }

    /// [`Self::update`] after the rate estimates.
    fn step(
        &mut self,
        t: &PlanarTask,
        pose: &[f64; 3],
        p_e: &Vec3,
        yaw_rad: f64,
        h: f64,
    ) -> PlanarCommand {
        let p = &t.params;
        let at_rest = self.speed_m_s < p.rest_speed_m_s;
        let z = t.push_height_m;
        match self.phase {
            PlanarPhase::Select => {
                if !at_rest {
                    return self.hold(z);
                }
                let reached = self.reached(t, pose);
                if reached || self.approaches >= p.max_approaches {
                    self.phase = PlanarPhase::Done;
                    self.ref_w = [p_e[0], p_e[1]];
                    return self.hold(z);
                }
                self.side = self.choose_side(t, pose);
                self.offset_m = 0.0;
                self.plan_transit(t, pose, p_e);
                self.phase = PlanarPhase::Transit;
                self.ref_w = [p_e[0], p_e[1]];
                self.step(t, pose, p_e, yaw_rad, h)
            }
            PlanarPhase::Transit => {
                let target = self.waypoints[self.next];
                let tw = self.box_to_world(pose, target);
                let d = [tw[0] - self.ref_w[0], tw[1] - self.ref_w[1]];
                let dist = libm::hypot(d[0], d[1]);
                let step = p.transit_speed_m_s * h;
                if dist <= step {
                    self.ref_w = tw;
                    let pad_there = libm::hypot(p_e[0] - tw[0], p_e[1] - tw[1]) < 0.08;
                    if self.next + 1 < self.n_waypoints {
                        self.next += 1;
                    } else if pad_there {
                        self.phase = PlanarPhase::Push;
                        self.approaches += 1;
                        return self.push_command(t, pose, yaw_rad, h);
                    }
                } else {
                    self.ref_w =
                        [self.ref_w[0] + d[0] * step / dist, self.ref_w[1] + d[1] * step / dist];
                }
                let last = self.next + 1 == self.n_waypoints;
                let want = if last {
                    push_heading(pose[2], self.side)
                } else {
                    libm::atan2(pose[1] - self.ref_w[1], pose[0] - self.ref_w[0])
                };
                self.turn_yaw(want, h, p);
                PlanarCommand::Move { p_e_r: [self.ref_w[0], self.ref_w[1], z], yaw_r: self.yaw_r }
            }
            PlanarPhase::Push => {
                let (phi_d, to_go) = self.desired(t, pose, self.side);
                let phi = push_heading(pose[2], self.side);
                let (s, c) = libm::sincos(phi);
                let alpha = wrap_angle(phi_d - phi);
                let v = self.speed_m_s;
                let coast =
                    p.release_m + v * p.release_latency_s + v * v / (2.0 * p.coast_decel_m_s2);
                let vehicle_off = wrap_angle(yaw_rad - phi).abs() > p.max_vehicle_heading_error_rad;
                if to_go <= coast || alpha.abs() > p.max_heading_error_rad || vehicle_off {
                    self.phase = PlanarPhase::Release;
                    self.ref_w = [p_e[0] - c * p.release_step_m, p_e[1] - s * p.release_step_m];
                    self.yaw_r = phi;
                    return self.step(t, pose, p_e, yaw_rad, h);
                }
                if to_go <= p.finish_m {
                    self.phase = PlanarPhase::Finish;
                    self.finish_along_m = c * p_e[0] + s * p_e[1];
                    return self.step(t, pose, p_e, yaw_rad, h);
                }
                self.push_command(t, pose, yaw_rad, h)
            }
            PlanarPhase::Finish => {
                let (_, to_go) = self.desired(t, pose, self.side);
                let phi = push_heading(pose[2], self.side);
                let (s, c) = libm::sincos(phi);
                let vehicle_off = wrap_angle(yaw_rad - phi).abs() > p.max_vehicle_heading_error_rad;
                let (p_s, _) = self.contact_point(t, pose, yaw_rad, h);
                // Along the normal: the contact point now, and where it is with the box at the goal.
                let contact_along = c * p_s[0] + s * p_s[1];
                let end_along = contact_along + to_go + p.finish_overshoot_m;
                let pad_along = c * p_e[0] + s * p_e[1];
                self.finish_along_m = (self.finish_along_m + p.finish_speed_m_s * h)
                    .min(pad_along + p.finish_lead_m)
                    .min(end_along);
                let done = to_go <= p.release_m || (at_rest && self.finish_along_m >= end_along);
                if done || vehicle_off {
                    self.phase = PlanarPhase::Release;
                    self.ref_w = [p_e[0] - c * p.release_step_m, p_e[1] - s * p.release_step_m];
                    self.yaw_r = phi;
                    return self.step(t, pose, p_e, yaw_rad, h);
                }
                let d = self.finish_along_m - contact_along;
                self.yaw_r = phi;
                PlanarCommand::Move { p_e_r: [p_s[0] + c * d, p_s[1] + s * d, p_s[2]], yaw_r: phi }
            }
            PlanarPhase::Release => {
                let phi = push_heading(pose[2], self.side);
                let (s, c) = libm::sincos(phi);
                let (depth, _) = Self::side_dims(t, self.side);
                // Pad centre's distance in front of the side.
                let gap = -(c * (p_e[0] - pose[0]) + s * (p_e[1] - pose[1])) - depth;
                let ref_gap =
                    -(c * (self.ref_w[0] - pose[0]) + s * (self.ref_w[1] - pose[1])) - depth;
                if ref_gap < p.clearance_m {
                    let step = (p.transit_speed_m_s * h).min(p.clearance_m - ref_gap);
                    self.ref_w = [self.ref_w[0] - c * step, self.ref_w[1] - s * step];
                } else if gap > p.clearance_m - 0.05 && at_rest {
                    self.phase = PlanarPhase::Select;
                }
                PlanarCommand::Move { p_e_r: [self.ref_w[0], self.ref_w[1], z], yaw_r: self.yaw_r }
            }
            PlanarPhase::Done => self.hold(z),
        }
    }

    /// Holds the reference point (Done, or waiting in Select for the box to stop).
    fn hold(&self, z: f64) -> PlanarCommand {
        PlanarCommand::Move { p_e_r: [self.ref_w[0], self.ref_w[1], z], yaw_r: self.yaw_r }
    }

    fn reached(&self, t: &PlanarTask, pose: &[f64; 3]) -> bool {
        let p = &t.params;
        let d = libm::hypot(t.goal_m[0] - pose[0], t.goal_m[1] - pose[1]);
        let yaw_ok = t
            .goal_yaw_rad
            .is_none_or(|g| wrap_angle(pose[2] - g).abs() <= p.goal_yaw_tolerance_rad);
        d <= p.goal_tolerance_m && yaw_ok
    }

    /// The side with the longest way to go along its push heading (the goal's largest component
    /// in the frame of the desired yaw, pushed from behind).
    fn choose_side(&self, t: &PlanarTask, pose: &[f64; 3]) -> usize {
        let mut best = (f64::NEG_INFINITY, 0);
        for k in 0..4 {
            let (_, along) = self.desired(t, pose, k);
            if along > best.0 {
                best = (along, k);
            }
        }
        best.1
    }

    fn box_to_world(&self, pose: &[f64; 3], b: [f64; 2]) -> [f64; 2] {
        let r = rot(pose[2], b);
        [pose[0] + r[0], pose[1] + r[1]]
    }

    /// Waypoints from the pad's position around the box (corners of the footprint grown by the
    /// clearance, the shorter way) to the point at the clearance in front of the contact point.
    fn plan_transit(&mut self, t: &PlanarTask, pose: &[f64; 3], p_e: &Vec3) {
        let c = t.params.clearance_m;
        let (depth, _) = Self::side_dims(t, self.side);
        let phi_b = self.side as f64 * FRAC_PI_2; // push heading in the box frame
        let u = rot(phi_b, [1.0, 0.0]);
        let l = rot(phi_b, [0.0, 1.0]);
        let goal_b = [
            -(depth + c) * u[0] + self.offset_m * l[0],
            -(depth + c) * u[1] + self.offset_m * l[1],
        ];
        let rel = rot(-pose[2], [p_e[0] - pose[0], p_e[1] - pose[1]]);
        let a0 = libm::atan2(rel[1], rel[0]);
        let a1 = libm::atan2(goal_b[1], goal_b[0]);
        let delta = wrap_angle(a1 - a0);
        let (ax, ay) = (t.half_length_m + c, t.half_width_m + c);
        let corners = [[ax, ay], [-ax, ay], [-ax, -ay], [ax, -ay]];
        let mut list = [(0.0, [0.0; 2]); 4];
        let mut n = 0;
        for k in corners {
            let a = wrap_angle(libm::atan2(k[1], k[0]) - a0) * delta.signum();
            if a > 0.0 && a < delta.abs() {
                list[n] = (a, k);
                n += 1;
            }
        }
        // Sort the few corners by their angle along the way (insertion sort, no heap).
        for i in 1..n {
            let mut j = i;
            while j > 0 && list[j - 1].0 > list[j].0 {
                list.swap(j - 1, j);
                j -= 1;
            }
        }
        for (i, item) in list.iter().take(n).enumerate() {
            self.waypoints[i] = item.1;
        }
        self.waypoints[n] = goal_b;
        self.n_waypoints = n + 1;
        self.next = 0;
    }

    fn turn_yaw(&mut self, want: f64, h: f64, p: &PlanarParams) {
        let step = p.yaw_rate_rad_s * h;
        let e = wrap_angle(want - self.yaw_r);
        self.yaw_r = wrap_angle(self.yaw_r + e.clamp(-step, step));
    }

    /// Algorithm 1's target on the chosen side at the steered offset.
    ///
    /// The steering fades out as the vehicle's heading falls behind the side's normal: the pad
    /// sits ahead of the vehicle's centre of mass, so a push at a heading error `Delta` turns the
    /// vehicle further off by `l F sin(Delta)` against the rotors' small yaw authority; the box
    /// turns only as fast as the vehicle follows.
    fn push_command(
        &mut self,
        t: &PlanarTask,
        pose: &[f64; 3],
        yaw_rad: f64,
        h: f64,
    ) -> PlanarCommand {
        let (p_s, yaw_s) = self.contact_point(t, pose, yaw_rad, h);
        PlanarCommand::Push { p_s, yaw_s }
    }

    /// The steered contact point (the pad's centre at contact) \[m, W\] and the side's push
    /// heading \[rad\]; moves the offset one tick.
    fn contact_point(
        &mut self,
        t: &PlanarTask,
        pose: &[f64; 3],
        yaw_rad: f64,
        h: f64,
    ) -> (Vec3, f64) {
        let p = &t.params;
        let (phi_d, _) = self.desired(t, pose, self.side);
        let phi = push_heading(pose[2], self.side);
        let alpha = wrap_angle(phi_d - phi);
        let (depth, half) = Self::side_dims(t, self.side);
        let lim = (half - p.edge_margin_m).clamp(0.0, p.max_offset_m);
        let fade = if p.steer_fade_rad > 0.0 {
            (1.0 - wrap_angle(yaw_rad - phi).abs() / p.steer_fade_rad).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let want = ((-p.steer_gain_m_per_rad * alpha
            + p.steer_damping_m_s_per_rad * self.yaw_rate_rad_s)
            * fade)
            .clamp(-lim, lim);
        let step = p.offset_rate_m_s * h;
        self.offset_m += (want - self.offset_m).clamp(-step, step);
        let (s, c) = libm::sincos(phi);
        let back = depth + t.pad_radius_m;
        let p_s = [
            pose[0] - c * back - s * self.offset_m,
            pose[1] - s * back + c * self.offset_m,
            t.push_height_m,
        ];
        self.yaw_r = phi;
        (p_s, phi)
    }
}

/// The reference for a [`PlanarCommand::Move`], as Algorithm 1's line 8 makes it: the CoM
/// reference is the end-effector reference `p_e_r` less the measured end-effector-to-CoM offset
/// (`p_e - p_c`, turned to the yaw reference `yaw_r` with `offset_at_yaw_reference`); phase
/// `Approach` (the pad off the box).
pub fn move_output(
    p_e_r: &Vec3,
    yaw_r: f64,
    p_e: &Vec3,
    p_c: &Vec3,
    yaw: f64,
    rp: &ReferenceParams,
) -> ReferenceOutput {
    let mut offset = [p_e[0] - p_c[0], p_e[1] - p_c[1], p_e[2] - p_c[2]];
    if rp.offset_at_yaw_reference {
        let r = rot(wrap_angle(yaw_r - yaw), [offset[0], offset[1]]);
        offset = [r[0], r[1], offset[2]];
    }
    ReferenceOutput {
        phase: Phase::Approach,
        delta_m: 0.0,
        p_e_r_w: *p_e_r,
        q_u_r_m: [p_e_r[0] - offset[0], p_e_r[1] - offset[1]],
        z_r_m: p_e_r[2] - offset[2],
        yaw_r_rad: wrap_angle(yaw_r),
        structure_at_rest: true,
        ..ReferenceOutput::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(goal: [f64; 2], yaw: Option<f64>) -> PlanarTask {
        PlanarTask {
            half_length_m: 0.4,
            half_width_m: 0.3,
            push_height_m: 0.9,
            pad_radius_m: 0.03,
            goal_m: goal,
            goal_yaw_rad: yaw,
            params: PlanarParams::DEFAULT,
        }
    }

    /// The side nearest the goal's bearing is chosen, and the contact point is on it, the pad's
    /// radius in front; a goal to the left moves the contact point right of centre (a left turn).
    #[test]
    fn side_choice_and_steering_sense() {
        let pose = [2.0, 0.0, 0.0];
        let mut r = PlanarReference::new();
        let t = task([3.5, 0.0], None);
        r.yaw_d = 0.0;
        assert_eq!(r.choose_side(&t, &pose), 0);
        assert_eq!(
            r.choose_side(&task([2.0, 2.0], None), &pose),
            1,
            "push the right side to go +y"
        );
        assert_eq!(r.choose_side(&task([0.0, 0.0], None), &pose), 2);
        assert_eq!(r.choose_side(&task([2.0, -2.0], None), &pose), 3);
        // Straight: the contact at the rear side's centre.
        r.side = 0;
        r.phase = PlanarPhase::Push;
        let PlanarCommand::Push { p_s, yaw_s } = r.push_command(&t, &pose, 0.0, 0.01) else {
            panic!()
        };
        assert!((p_s[0] - (2.0 - 0.43)).abs() < 1e-12 && p_s[1].abs() < 1e-12 && yaw_s == 0.0);
        // Box turned right of the desired yaw: the offset goes right (negative, a left turn), at
        // the offset rate.
        let turned = [2.0, 0.0, -0.3];
        for _ in 0..100 {
            r.push_command(&t, &turned, -0.3, 0.01);
        }
        assert!(r.offset_m < -0.03 && r.offset_m >= -0.10, "{}", r.offset_m);
    }

    /// The finish: within `finish_m` of the goal the pad follows a position reference that
    /// advances at most `finish_speed_m_s`, leads the pad by at most `finish_lead_m` and ends
    /// `finish_overshoot_m` past the contact point of the box at the goal. A box that follows the
    /// pad (perfect tracking, the pad's radius in front of the rear side) stops at the goal.
    #[test]
    fn the_finish_follows_a_bounded_ramp_to_the_goal() {
        let t = task([2.5, 0.0], None);
        let p = t.params;
        let h = 0.01;
        let mut r = PlanarReference::new();
        let back = t.half_length_m + t.pad_radius_m;
        let mut pose = [2.3, 0.0, 0.0];
        let mut p_e = [pose[0] - back, 0.0, t.push_height_m];
        r.update(&t, &pose, &p_e, 0.0, h); // first tick: the filters start at the pose
        r.phase = PlanarPhase::Push;
        r.side = 0;
        let mut last_ref = p_e[0];
        let mut finished = false;
        for _ in 0..3000 {
            match r.update(&t, &pose, &p_e, 0.0, h) {
                PlanarCommand::Move { p_e_r, yaw_r } if r.phase == PlanarPhase::Finish => {
                    assert!(p_e_r[0] - last_ref <= p.finish_speed_m_s * h + 1e-12, "ramp rate");
                    assert!(p_e_r[0] - p_e[0] <= p.finish_lead_m + 1e-12, "lead");
                    assert!(p_e_r[1].abs() < 1e-12 && yaw_r == 0.0);
                    last_ref = p_e_r[0];
                    // The pad tracks its reference; the box is pushed ahead of it.
                    p_e[0] = p_e_r[0];
                    pose[0] = pose[0].max(p_e[0] + back - p.finish_overshoot_m);
                }
                _ => {
                    if r.phase == PlanarPhase::Release || r.phase == PlanarPhase::Select {
                        finished = true;
                        break;
                    }
                }
            }
        }
        assert!(finished, "the finish ends");
        assert!((pose[0] - 2.5).abs() < p.release_m + 1e-9, "box at {} for the goal 2.5", pose[0]);
    }

    /// The steering fades out as the vehicle's heading falls behind the side's normal, and a
    /// vehicle heading error beyond `max_vehicle_heading_error_rad` releases the side.
    #[test]
    fn steering_waits_for_the_vehicle_heading() {
        let t = task([4.0, 0.0], Some(0.5));
        let pose = [2.0, 0.0, 0.0];
        let run = |vehicle_yaw: f64| {
            let mut r = PlanarReference::new();
            r.yaw_d = 0.5;
            r.side = 0;
            for _ in 0..200 {
                r.contact_point(&t, &pose, vehicle_yaw, 0.01);
            }
            r.offset_m
        };
        // The goal yaw 0.5 rad left of the box: the offset goes right to its limit.
        let aligned = run(0.0);
        assert!((aligned + t.params.max_offset_m).abs() < 1e-12, "the goal yaw steers: {aligned}");
        let behind = run(-t.params.steer_fade_rad * 0.5);
        let half = -0.5 * t.params.steer_gain_m_per_rad * 0.5;
        assert!((behind - half).abs() < 1e-9, "half faded: {behind} vs {half}");
        assert_eq!(run(-t.params.steer_fade_rad), 0.0, "no steering at the fade angle");
        let mut r = PlanarReference::new();
        let p_e = [2.0 - 0.43, 0.0, 0.9];
        r.update(&t, &pose, &p_e, 0.0, 0.01);
        r.phase = PlanarPhase::Push;
        r.update(&t, &pose, &p_e, -0.9 * t.params.max_vehicle_heading_error_rad, 0.01);
        assert_eq!(r.phase, PlanarPhase::Push);
        r.update(&t, &pose, &p_e, -1.1 * t.params.max_vehicle_heading_error_rad, 0.01);
        assert_eq!(r.phase, PlanarPhase::Release);
    }

    /// The transit goes around the box the shorter way, through the grown corners, and ends at
    /// the clearance in front of the chosen side.
    #[test]
    fn transit_goes_around_through_the_corners() {
        let pose = [2.0, 0.0, 0.0];
        let mut r = PlanarReference::new();
        let t = task([2.0, 2.0], None);
        r.side = 1; // right side (-y), pushing along +y
        // Pad behind the rear side.
        r.plan_transit(&t, &pose, &[1.5, 0.0, 0.9]);
        assert_eq!(r.n_waypoints, 2, "{:?}", r.waypoints);
        assert!(
            (r.waypoints[0][0] + 0.75).abs() < 1e-12 && (r.waypoints[0][1] + 0.65).abs() < 1e-12,
            "{:?}",
            r.waypoints
        );
        assert!((r.waypoints[1][1] + 0.65).abs() < 1e-12 && r.waypoints[1][0].abs() < 1e-12);
        // From the rear to the front: two corners.
        r.side = 2;
        r.plan_transit(&t, &pose, &[1.5, 0.01, 0.9]);
        assert_eq!(r.n_waypoints, 3);
    }
}

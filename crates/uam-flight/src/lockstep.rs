//! PX4 SITL's lockstep with its external simulator (`uam sitl --px4`), as a state machine
//! without I/O on a clock its caller gives.
//!
//! In lockstep PX4's clock is the `time_usec` of the simulator's HIL_SENSOR, and it answers each
//! one with a HIL_ACTUATOR_CONTROLS stamped with that time. Each step the simulator sends the
//! sensors at the step's time ([`Lockstep::sent`]), hands every actuator frame it reads to
//! [`Lockstep::receive`] and asks [`Lockstep::next`] what to do:
//! - a frame stamped with the step's time (or later) is the answer: the newest one is applied
//!   (a second answer to the same step replaces the first, counted);
//! - a frame stamped before the step's time answers an earlier step (a surplus frame, or one that
//!   came after its step timed out): dropped and counted, never applied one step late;
//! - a frame stamped 0 carries no time: taken as this step's answer;
//! - no answer within `timeout_s`: the step goes ahead on the held controls (counted), so a lost
//!   frame (either way) does not deadlock the pair: the next sensors restart PX4's loop; after
//!   `max_timeouts` steps in a row without an answer the lockstep gives up.

/// One HIL_ACTUATOR_CONTROLS, as the lockstep needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// PX4's time stamp \[us\] (0: none).
    pub time_usec: u64,
    /// The outputs (motors in \[0, 1\], others in \[-1, 1\]).
    pub controls: [f32; 16],
    /// Whether PX4 is armed (`mode` bit 128).
    pub armed: bool,
}

/// What the lockstep counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LockstepCounters {
    /// Frames applied (one per answered step).
    pub applied: u64,
    /// Frames for an earlier step, dropped.
    pub stale: u64,
    /// Frames for this step replaced by a newer one before the step.
    pub replaced: u64,
    /// Steps that went ahead on the held controls (no answer within the timeout).
    pub timeouts: u64,
}

/// What to do now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// Keep reading.
    Wait,
    /// Advance the step: apply the frame, or hold the last controls (`None`: timed out).
    Step(Option<Frame>),
    /// `max_timeouts` steps in a row without an answer: PX4 stopped answering.
    GiveUp,
}

/// The lockstep (see the module documentation).
#[derive(Debug, Clone)]
pub struct Lockstep {
    timeout_s: f64,
    max_timeouts: u32,
    step_t_us: u64,
    sent_s: Option<f64>,
    answer: Option<Frame>,
    in_a_row: u32,
    /// What was counted.
    pub counters: LockstepCounters,
}

impl Lockstep {
    /// A lockstep that waits `timeout_s` for each answer and gives up after `max_timeouts`
    /// unanswered steps in a row.
    pub fn new(timeout_s: f64, max_timeouts: u32) -> Self {
        Self {
            timeout_s,
            max_timeouts,
            step_t_us: 0,
            sent_s: None,
            answer: None,
            in_a_row: 0,
            counters: LockstepCounters::default(),
        }
    }

    /// The sensors of the step at PX4 time `t_us` went out at `now_s`.
    pub fn sent(&mut self, t_us: u64, now_s: f64) {
        self.step_t_us = t_us;
        self.sent_s = Some(now_s);
        self.answer = None;
    }

    /// A frame read from PX4.
    pub fn receive(&mut self, f: Frame) {
        if f.time_usec != 0 && f.time_usec < self.step_t_us {
            self.counters.stale += 1;
            return;
        }
        if self.answer.replace(f).is_some() {
            self.counters.replaced += 1;
        }
    }

    /// What to do at `now_s`.
    pub fn next(&mut self, now_s: f64) -> Next {
        if let Some(f) = self.answer.take() {
            self.counters.applied += 1;
            self.in_a_row = 0;
            self.sent_s = None;
            return Next::Step(Some(f));
        }
        let Some(t0) = self.sent_s else { return Next::Wait };
        // Not yet timed out, or a NaN clock: wait.
        if matches!(
            (now_s - t0).partial_cmp(&self.timeout_s),
            None | Some(core::cmp::Ordering::Less)
        ) {
            return Next::Wait;
        }
        self.in_a_row += 1;
        self.sent_s = None;
        if self.in_a_row > self.max_timeouts {
            return Next::GiveUp;
        }
        self.counters.timeouts += 1;
        Next::Step(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(t_us: u64, u: f32) -> Frame {
        Frame { time_usec: t_us, controls: [u; 16], armed: true }
    }

    /// The old lockstep took exactly one frame per step, oldest first: one surplus frame made
    /// every later step apply the answer to the step before. Here the stale one is dropped and
    /// each step applies its own answer.
    #[test]
    fn a_surplus_frame_does_not_lag_the_following_steps() {
        let mut l = Lockstep::new(0.5, 3);
        l.sent(4000, 0.0);
        l.receive(frame(4000, 0.1));
        l.receive(frame(4000, 0.2)); // PX4 answered twice
        assert_eq!(l.next(0.001), Next::Step(Some(frame(4000, 0.2))));
        l.sent(8000, 0.002);
        // A third answer to the first step, read during the second: stale.
        l.receive(frame(4000, 0.3));
        assert_eq!(l.next(0.003), Next::Wait);
        l.receive(frame(8000, 0.4));
        assert_eq!(l.next(0.004), Next::Step(Some(frame(8000, 0.4))));
        assert_eq!(l.counters, LockstepCounters { applied: 2, stale: 1, replaced: 1, timeouts: 0 });
    }

    /// The old lockstep waited for ever on a lost frame. Here the step goes ahead on the held
    /// controls after the timeout, the late answer is dropped when it comes, and the next step
    /// applies its own; with no answer at all it gives up after `max_timeouts` steps.
    #[test]
    fn a_lost_frame_times_out_and_a_silent_px4_is_given_up() {
        let mut l = Lockstep::new(0.5, 2);
        l.sent(4000, 10.0);
        assert_eq!(l.next(10.2), Next::Wait);
        assert_eq!(l.next(10.5), Next::Step(None));
        l.sent(8000, 10.5);
        l.receive(frame(4000, 0.1)); // the late answer to the first step
        l.receive(frame(8000, 0.2));
        assert_eq!(l.next(10.51), Next::Step(Some(frame(8000, 0.2))));
        for (i, t) in [(0u64, 11.0), (1, 12.0), (2, 13.0)] {
            l.sent(12000 + 4000 * i, t);
            let want = if i < 2 { Next::Step(None) } else { Next::GiveUp };
            assert_eq!(l.next(t + 0.6), want, "step {i}");
        }
        assert_eq!(l.counters, LockstepCounters { applied: 1, stale: 1, replaced: 0, timeouts: 3 });
    }

    /// A frame without a time stamp is taken as the step's answer; a NaN clock never times out
    /// a step by accident.
    #[test]
    fn unstamped_frames_answer_and_nan_clock_waits() {
        let mut l = Lockstep::new(0.5, 2);
        l.sent(4000, 0.0);
        assert_eq!(l.next(f64::NAN), Next::Wait);
        l.receive(frame(0, 0.7));
        assert_eq!(l.next(0.0), Next::Step(Some(frame(0, 0.7))));
    }
}

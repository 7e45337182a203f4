//! Dispatch on the arm's joint count: the multibody passes are written once with the joint count
//! as a constant `N` (so that their loops over the bodies unroll and index fixed-size arrays
//! without bounds checks) and instantiated for every supported count. Every instance performs the
//! same floating-point operations in the same order as a loop bounded at run time.

/// Calls `f::<N>(args)` with `N` the value of `n` (`0..=MAX_JOINTS`; a larger value, which
/// [`crate::RobotParams`] never holds, is clamped to [`crate::MAX_JOINTS`]).
macro_rules! with_joint_count {
    ($n:expr, $f:ident($($arg:expr),* $(,)?)) => {
        match $n {
            0 => $f::<0>($($arg),*),
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            _ => $f::<{ $crate::params::MAX_JOINTS }>($($arg),*),
        }
    };
}
pub(crate) use with_joint_count;

const _: () =
    assert!(crate::params::MAX_JOINTS == 6, "extend with_joint_count! to the new maximum");

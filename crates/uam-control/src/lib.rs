//! The paper's DOB-based robust controller (no_std, no heap).
#![cfg_attr(not(feature = "std"), no_std)]

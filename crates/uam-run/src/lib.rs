//! Runner: scenario files, multi-rate scheduling, logging, metrics, sweeps.

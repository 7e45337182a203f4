//! Tests of the seeded noise and the sensors: timing, latency, statistics, reproducibility.

#![allow(non_snake_case)]

use nalgebra::{UnitQuaternion, Vector3};
use uam_sim::noise::{self, NoiseRng};
use uam_sim::sensors::{
    Encoder, EncoderParams, Gyro, GyroParams, MocapChannel, MocapParams, SensorParams,
};

/// Sample mean and (unbiased) standard deviation.
fn stats(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Checks mean and std of `x` against (mu, sigma) at about 5 standard errors.
fn assert_normal_stats(x: &[f64], mu: f64, sigma: f64, what: &str) {
    let n = x.len() as f64;
    let (mean, std) = stats(x);
    assert!((mean - mu).abs() < 5.0 * sigma / n.sqrt(), "{what}: mean {mean} vs {mu}");
    // Standard error of the sample std of a normal: sigma / sqrt(2 n).
    assert!((std - sigma).abs() < 5.0 * sigma / (2.0 * n).sqrt(), "{what}: std {std} vs {sigma}");
}

#[test]
fn standard_normal_has_the_right_moments_and_tails() {
    let mut rng = NoiseRng::new(42, 7);
    let x: Vec<f64> = (0..200_000).map(|_| rng.standard_normal()).collect();
    assert!(x.iter().all(|v| v.is_finite()));
    assert_normal_stats(&x, 0.0, 1.0, "N(0,1)");
    let n = x.len() as f64;
    let within = |k: f64| x.iter().filter(|v| v.abs() < k).count() as f64 / n;
    // Normal CDF: P(|z| < 1) = 0.6827, P(|z| < 2) = 0.9545, P(|z| < 3) = 0.9973.
    assert!((within(1.0) - 0.6827).abs() < 0.005, "{}", within(1.0));
    assert!((within(2.0) - 0.9545).abs() < 0.003, "{}", within(2.0));
    assert!((within(3.0) - 0.9973).abs() < 0.001, "{}", within(3.0));
    let kurtosis = x.iter().map(|v| v.powi(4)).sum::<f64>() / n;
    assert!((kurtosis - 3.0).abs() < 0.1, "kurtosis {kurtosis}");
    // Successive deviates are uncorrelated.
    let corr = x.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n - 1.0);
    assert!(corr.abs() < 0.01, "lag-1 correlation {corr}");
}

#[test]
fn uniform_stays_in_the_unit_interval_with_mean_one_half() {
    let mut rng = NoiseRng::new(1, 1);
    let u: Vec<f64> = (0..100_000).map(|_| rng.uniform()).collect();
    assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
    let (mean, std) = stats(&u);
    assert!((mean - 0.5).abs() < 0.005 && (std - (1.0f64 / 12.0).sqrt()).abs() < 0.003);
}

#[test]
fn same_seed_same_sequence_different_streams_and_seeds_differ() {
    let draw = |seed, stream| {
        let mut r = NoiseRng::new(seed, stream);
        (0..64).map(|_| r.standard_normal()).collect::<Vec<_>>()
    };
    assert_eq!(draw(5, noise::STREAM_GYRO), draw(5, noise::STREAM_GYRO));
    assert_ne!(draw(5, noise::STREAM_GYRO), draw(5, noise::STREAM_MOCAP_VEHICLE));
    assert_ne!(draw(5, noise::STREAM_GYRO), draw(6, noise::STREAM_GYRO));
    // Neighbouring streams are uncorrelated.
    let mut a = NoiseRng::new(5, 100);
    let mut b = NoiseRng::new(5, 101);
    let n = 50_000;
    let c = (0..n).map(|_| a.standard_normal() * b.standard_normal()).sum::<f64>() / n as f64;
    assert!(c.abs() < 0.02, "cross-correlation {c}");
}

/// A smooth true trajectory: position and attitude as functions of time.
fn truth(t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
    (
        Vector3::new(t.sin(), 0.5 * t, 1.0 + 0.1 * (3.0 * t).cos()),
        UnitQuaternion::from_euler_angles(0.2 * t.sin(), 0.1 * t, 0.7 * t),
    )
}

#[test]
fn noiseless_mocap_is_the_truth_delayed_by_the_latency() {
    for (rate, latency) in [(120.0, 0.007), (100.0, 0.0), (360.0, 0.02), (250.0, 0.004)] {
        let p = MocapParams {
            rate_hz: rate,
            latency_s: latency,
            position_noise_m: 0.0,
            attitude_noise_rad: 0.0,
        };
        p.validate().unwrap();
        let mut m = MocapChannel::new(&p, NoiseRng::new(0, noise::STREAM_MOCAP_VEHICLE));
        let cap = m.capacity();
        let dt = 1e-3;
        let mut captures = 0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let (pos, att) = truth(t);
            if m.observe(t, &pos, &att) {
                captures += 1;
            }
            match m.latest(t) {
                None => assert!(t < latency + 1e-9, "nothing delivered at t = {t}"),
                Some(s) => {
                    let age = t - s.t_capture_s;
                    // Delivered latency after capture, refreshed every sample period.
                    assert!(age >= latency - 1e-9, "delivered early: age {age}");
                    assert!(age < latency + 1.0 / rate + dt + 1e-9, "stale: age {age}");
                    let (pos_c, att_c) = truth(s.t_capture_s);
                    assert!((s.p_W - pos_c).norm() < 1e-15);
                    assert!(s.q_WB.angle_to(&att_c) < 1e-12);
                    // Captured on the rate grid, to one physics step.
                    let grid = (s.t_capture_s * rate + 1e-6).floor() / rate;
                    let after_grid = s.t_capture_s - grid;
                    assert!(
                        (-1e-9..dt - 1e-9).contains(&after_grid),
                        "capture {after_grid} s after its grid point at {}",
                        s.t_capture_s
                    );
                }
            }
        }
        // 3 s of captures at `rate`, whatever the divisibility of the physics step.
        assert!((captures as f64 - 3.0 * rate).abs() <= 1.0, "{rate} Hz: {captures} captures");
        assert_eq!(m.capacity(), cap, "the ring buffer never grows");
    }
}

#[test]
fn mocap_noise_statistics_match_the_parameters() {
    let p = MocapParams::default();
    let mut m = MocapChannel::new(&p, NoiseRng::new(3, noise::STREAM_MOCAP_STRUCTURE));
    let (pos, att) =
        (Vector3::new(1.0, -2.0, 0.5), UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0));
    let mut err_p = [Vec::new(), Vec::new(), Vec::new()];
    let mut err_a = [Vec::new(), Vec::new(), Vec::new()];
    let dt = 1.0 / p.rate_hz;
    for k in 0..20_000 {
        let t = k as f64 * dt;
        assert!(m.observe(t, &pos, &att));
        let s = m.latest(t + p.latency_s).unwrap();
        assert_eq!(s.t_capture_s, t);
        // Attitude error in the body frame: q_true^-1 q_meas = exp(dtheta).
        let d = (att.inverse() * s.q_WB).scaled_axis();
        for i in 0..3 {
            err_p[i].push(s.p_W[i] - pos[i]);
            err_a[i].push(d[i]);
        }
    }
    for i in 0..3 {
        assert_normal_stats(&err_p[i], 0.0, p.position_noise_m, "position");
        assert_normal_stats(&err_a[i], 0.0, p.attitude_noise_rad, "attitude");
    }
}

#[test]
fn mocap_same_seed_same_measurements() {
    let run = |seed| {
        let mut m = MocapChannel::new(
            &MocapParams::default(),
            NoiseRng::new(seed, noise::STREAM_MOCAP_VEHICLE),
        );
        let mut out = Vec::new();
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let (p, q) = truth(t);
            m.observe(t, &p, &q);
            if let Some(s) = m.latest(t) {
                out.push((s.p_W, s.q_WB));
            }
        }
        out
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9), run(10));
}

/// All gyro samples over `duration_s`, stepping the physics at `h_s` and taking each sample due
/// inside a step from the true rate `w(t)` at its instant ([`Gyro::sample_due_in`], as the
/// runner does from the rate interpolated inside the step).
fn gyro_stepped(
    p: &GyroParams,
    h_s: f64,
    duration_s: f64,
    w: impl Fn(f64) -> Vector3<f64>,
) -> Vec<uam_sim::sensors::GyroMeasurement> {
    let mut g = Gyro::new(p, NoiseRng::new(5, noise::STREAM_GYRO));
    let mut out = Vec::new();
    g.sample_due_in(0.0, 0.0, |_| w(0.0), |m| out.push(m));
    let n = (duration_s / h_s).round() as usize;
    for k in 0..n {
        let t = k as f64 * h_s;
        g.sample_due_in(t, h_s, |s| w(t + s * h_s), |m| out.push(m));
    }
    out
}

/// The gyro's samples are at its own instants `k / rate_hz`, whatever the physics step: a 1 kHz
/// gyro under a linearly varying rate (and noise) stepped at 2 ms, 1 ms, 0.7 ms (instants off its
/// grid) and 1/16 ms gives the same samples (times exact, values within 1e-12 rad/s: the same
/// noise draws in the same order, the rate at the instant); and at a 1 ms step, where every
/// instant is a step end, the samples of [`Gyro::observe`] at the step times (up to the rounding
/// of `k dt` against `k / rate_hz`).
#[test]
fn gyro_samples_are_at_their_instants_whatever_the_physics_step() {
    let p = GyroParams::default();
    let w = |t: f64| Vector3::new(0.3 + 20.0 * t, -0.2 - 5.0 * t, 1.0 + 3.0 * t);
    let reference = gyro_stepped(&p, 0.0000625, 0.5, w);
    assert_eq!(reference.len(), 501, "1 kHz over 0.5 s, both ends");
    for (k, m) in reference.iter().enumerate() {
        assert_eq!(m.t_s, k as f64 / 1000.0, "sample {k} at its instant");
    }
    for h in [0.002, 0.001, 0.0007] {
        let got = gyro_stepped(&p, h, 0.5, w);
        assert!(got.len() >= 500, "h = {h}: {} samples", got.len());
        for (a, b) in got.iter().zip(&reference) {
            assert_eq!(a.t_s, b.t_s, "h = {h}");
            assert!((a.w_B - b.w_B).norm() < 1e-12, "h = {h}, t = {}", a.t_s);
        }
    }
    // Noiseless: the sample is the true rate at its instant plus the bias.
    let quiet = GyroParams { noise_rad_s: 0.0, ..GyroParams::default() };
    for m in gyro_stepped(&quiet, 0.002, 0.1, w) {
        let want = w(m.t_s) + Vector3::from(quiet.bias_rad_s);
        assert!((m.w_B - want).norm() < 1e-12, "t = {}", m.t_s);
    }
    // At a 1 ms step the instants are the step ends: the same bits as observing at step times.
    let mut g = Gyro::new(&p, NoiseRng::new(5, noise::STREAM_GYRO));
    let observed: Vec<_> =
        (0..=500).filter_map(|k| g.observe(k as f64 * 1e-3, &w(k as f64 * 1e-3))).collect();
    let stepped = gyro_stepped(&p, 0.001, 0.5, w);
    assert_eq!(observed.len(), stepped.len());
    for (a, b) in observed.iter().zip(&stepped) {
        assert!((a.t_s - b.t_s).abs() < 1e-15 && (a.w_B - b.w_B).norm() < 1e-12, "{a:?} {b:?}");
    }
}

#[test]
fn gyro_has_its_rate_bias_and_noise() {
    let p = GyroParams { rate_hz: 500.0, ..GyroParams::default() };
    p.validate().unwrap();
    let mut g = Gyro::new(&p, NoiseRng::new(11, noise::STREAM_GYRO));
    let w = Vector3::new(0.3, -0.2, 1.0);
    let mut samples = [Vec::new(), Vec::new(), Vec::new()];
    let mut last_t = -1.0;
    for k in 0..100_000 {
        let t = k as f64 * 1e-3;
        if let Some(m) = g.observe(t, &w) {
            assert!(m.t_s > last_t);
            last_t = m.t_s;
            for i in 0..3 {
                samples[i].push(m.w_B[i] - w[i]);
            }
            assert_eq!(g.latest(), Some(m));
        }
    }
    assert_eq!(samples[0].len(), 50_000, "500 Hz for 100 s");
    for i in 0..3 {
        assert_normal_stats(&samples[i], p.bias_rad_s[i], p.noise_rad_s, "gyro");
    }
}

#[test]
fn encoder_quantizes_to_its_resolution_and_adds_its_noise() {
    let p = EncoderParams::default();
    let mut e = Encoder::new(&p, NoiseRng::new(2, noise::STREAM_ENCODER_0));
    for k in 0..1000 {
        let theta = -1.0 + 2e-3 * k as f64 + 1e-5;
        let m = e.measure(theta);
        assert!((m - theta).abs() <= 0.5 * p.resolution_rad + 1e-15);
        let counts = m / p.resolution_rad;
        assert!((counts - counts.round()).abs() < 1e-9, "not a multiple of the resolution");
    }
    let noisy = EncoderParams { resolution_rad: 0.0, noise_rad: 0.002 };
    let mut e = Encoder::new(&noisy, NoiseRng::new(2, noise::STREAM_ENCODER_0 + 1));
    let x: Vec<f64> = (0..20_000).map(|_| e.measure(0.4) - 0.4).collect();
    assert_normal_stats(&x, 0.0, 0.002, "encoder noise");
}

#[test]
fn sensor_defaults_validate_and_bad_values_name_the_field() {
    let s = SensorParams::default();
    s.validate().unwrap();
    assert_eq!(s.mocap_vehicle.rate_hz, 120.0);
    assert!((0.005..=0.010).contains(&s.mocap_vehicle.latency_s), "docs/MODEL.md: 5-10 ms");
    let bad = SensorParams {
        mocap_structure: MocapParams { rate_hz: 5.0, ..MocapParams::default() },
        ..SensorParams::default()
    };
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "mocap_structure.rate_hz");
    assert!(e.to_string().contains("[10, 1000] Hz"), "{e}");
    let bad = GyroParams { bias_rad_s: [0.0, f64::NAN, 0.0], ..GyroParams::default() };
    assert_eq!(bad.validate().unwrap_err().field, "bias_rad_s[1]");
    let bad = EncoderParams { noise_rad: -1.0, ..EncoderParams::default() };
    assert_eq!(bad.validate().unwrap_err().field, "noise_rad");
}

#[test]
fn sensor_params_parse_from_toml_and_reject_unknown_fields() {
    let s: SensorParams = toml::from_str(
        "[mocap_vehicle]\nrate_hz = 240.0\nlatency_s = 0.01\n[gyro]\nbias_rad_s = [0.0, 0.0, 0.01]\n",
    )
    .unwrap();
    assert_eq!(s.mocap_vehicle.rate_hz, 240.0);
    assert_eq!(s.mocap_vehicle.position_noise_m, MocapParams::default().position_noise_m);
    assert_eq!(s.gyro.bias_rad_s, [0.0, 0.0, 0.01]);
    let e = toml::from_str::<SensorParams>("[mocap_vehicle]\nrate = 240.0\n").unwrap_err();
    assert!(e.to_string().contains("rate"), "{e}");
    let e = toml::from_str::<SensorParams>("[lidar]\n").unwrap_err();
    assert!(e.to_string().contains("lidar"), "{e}");
}

/// A noiseless encoder (the default) reads what the encoder that drew its noise and multiplied it
/// by zero read (`round((theta + 0 z) / res) res`, its stream advanced at every reading), bit for
/// bit, over angles across a turn and near quantization boundaries: skipping the draw changes no
/// reading.
#[test]
fn a_noiseless_encoder_reads_as_one_that_draws_zero_noise() {
    let params = EncoderParams::default();
    let mut enc = Encoder::new(&params, NoiseRng::new(9, noise::STREAM_ENCODER_0));
    let mut rng = NoiseRng::new(9, noise::STREAM_ENCODER_0);
    let res = params.resolution_rad;
    for k in 0..20_000u32 {
        let a = f64::from(k);
        let theta = if k % 2 == 0 {
            -3.5 + 7.0 * a / 20_000.0
        } else {
            // Within a few ulps of a half step (the rounding boundary).
            let b = (f64::from(k % 4000) - 2000.0 + 0.5) * res;
            b + f64::from(k % 7) * 1e-16 - 3e-16
        };
        let want = ((theta + 0.0 * rng.standard_normal()) / res).round() * res;
        assert_eq!(enc.measure(theta).to_bits(), want.to_bits(), "{theta:e}");
    }
}

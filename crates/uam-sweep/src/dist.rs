//! Distributions of a sweep parameter (`uniform`, `log_uniform`, `normal`, `list`) and the
//! deterministic per-run random stream they draw from.
//!
//! Numbers are drawn from a PCG-64 (MCG) stream through a fixed 53-bit conversion and Box-Muller,
//! so a sample depends only on the stream's seed: never on threads, shards or the platform's `rand`
//! defaults.

use rand::Rng;
use rand_pcg::Pcg64Mcg;
use toml::Value;
use uam_run::error::FieldError;

/// A validated distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (`>= low`).
        high: f64,
    },
    /// Log-uniform on `[low, high)`, `0 < low <= high` (for time constants such as `eps_u`).
    LogUniform {
        /// Lower bound (`> 0`).
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal with mean and standard deviation, clamped to `[min, max]` where given.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (`>= 0`).
        std: f64,
        /// Lower clamp.
        min: Option<f64>,
        /// Upper clamp.
        max: Option<f64>,
    },
    /// One of the values, each equally likely.
    List {
        /// The values (at least one).
        values: Vec<Value>,
    },
}

/// The kind of a distribution in a sweep file (`kind = "uniform"`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DistKind {
    /// `uniform`: `low`, `high`.
    #[default]
    Uniform,
    /// `log_uniform`: `low`, `high` (both > 0).
    LogUniform,
    /// `normal`: `mean`, `std`, optional `min`, `max`.
    Normal,
    /// `list`: `values`.
    List,
}

impl DistKind {
    /// The name in sweep files.
    pub fn as_str(self) -> &'static str {
        match self {
            DistKind::Uniform => "uniform",
            DistKind::LogUniform => "log_uniform",
            DistKind::Normal => "normal",
            DistKind::List => "list",
        }
    }
}

/// The raw form in a sweep file: `kind` and the fields that kind needs.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct DistributionFile {
    /// `uniform`, `log_uniform`, `normal` or `list`.
    pub kind: DistKind,
    /// `uniform`/`log_uniform`: lower bound.
    pub low: Option<f64>,
    /// `uniform`/`log_uniform`: upper bound.
    pub high: Option<f64>,
    /// `normal`: mean.
    pub mean: Option<f64>,
    /// `normal`: standard deviation.
    pub std: Option<f64>,
    /// `normal`: lower clamp.
    pub min: Option<f64>,
    /// `normal`: upper clamp.
    pub max: Option<f64>,
    /// `list`: the values.
    pub values: Option<Vec<Value>>,
}

/// The allowed kinds, for errors.
pub const KINDS: &str = "uniform (low, high), log_uniform (low, high), normal (mean, std, optional min, max), list (values)";

impl DistributionFile {
    /// Validates into a [`Distribution`]; `field` prefixes the error's field (e.g. `param[2]`).
    pub fn validate(&self, field: &str) -> Result<Distribution, FieldError> {
        let f = |k: &str| format!("{field}.{k}");
        let need = |k: &str, v: Option<f64>| {
            v.filter(|x| x.is_finite()).ok_or_else(|| {
                FieldError::new(
                    f(k),
                    format!("kind = \"{}\" needs a finite {k}", self.kind.as_str()),
                    "a finite number",
                )
            })
        };
        let extra = |allowed: &[&str]| -> Result<(), FieldError> {
            let given = [
                ("low", self.low.is_some()),
                ("high", self.high.is_some()),
                ("mean", self.mean.is_some()),
                ("std", self.std.is_some()),
                ("min", self.min.is_some()),
                ("max", self.max.is_some()),
                ("values", self.values.is_some()),
            ];
            match given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
                Some((k, _)) => Err(FieldError::new(
                    f(k),
                    format!("kind = \"{}\" takes no {k}", self.kind.as_str()),
                    allowed.join(", "),
                )),
                None => Ok(()),
            }
        };
        match self.kind {
            DistKind::Uniform | DistKind::LogUniform => {
                extra(&["low", "high"])?;
                let (low, high) = (need("low", self.low)?, need("high", self.high)?);
                if low > high {
                    return Err(FieldError::new(
                        f("high"),
                        format!("impossible distribution: high = {high} is below low = {low}"),
                        "low <= high",
                    ));
                }
                if self.kind == DistKind::Uniform {
                    Ok(Distribution::Uniform { low, high })
                } else if low <= 0.0 {
                    Err(FieldError::new(
                        f("low"),
                        format!("impossible distribution: log_uniform needs low > 0, got {low}"),
                        "0 < low <= high",
                    ))
                } else {
                    Ok(Distribution::LogUniform { low, high })
                }
            }
            DistKind::Normal => {
                extra(&["mean", "std", "min", "max"])?;
                let (mean, std) = (need("mean", self.mean)?, need("std", self.std)?);
                if std < 0.0 {
                    return Err(FieldError::new(
                        f("std"),
                        format!("impossible distribution: std = {std} is negative"),
                        "std >= 0",
                    ));
                }
                for (k, v) in [("min", self.min), ("max", self.max)] {
                    if v.is_some_and(|x| !x.is_finite()) {
                        return Err(FieldError::new(f(k), "not finite", "a finite number"));
                    }
                }
                if let (Some(lo), Some(hi)) = (self.min, self.max)
                    && lo > hi
                {
                    return Err(FieldError::new(
                        f("max"),
                        format!("impossible distribution: max = {hi} is below min = {lo}"),
                        "min <= max",
                    ));
                }
                Ok(Distribution::Normal { mean, std, min: self.min, max: self.max })
            }
            DistKind::List => {
                extra(&["values"])?;
                let values = self.values.clone().unwrap_or_default();
                if values.is_empty() {
                    return Err(FieldError::new(
                        f("values"),
                        "impossible distribution: kind = \"list\" needs at least one value",
                        "a non-empty array",
                    ));
                }
                if let Some(x) = values.iter().find_map(|v| v.as_float().filter(|x| !x.is_finite()))
                {
                    return Err(FieldError::new(
                        f("values"),
                        format!("{x} is not finite"),
                        "finite numbers",
                    ));
                }
                Ok(Distribution::List { values })
            }
        }
    }
}

/// The random stream of one sample of a sweep.
#[derive(Debug, Clone)]
pub struct SampleRng(Pcg64Mcg);

/// SplitMix64: a bijective mixer that turns nearby seeds into unrelated ones.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SampleRng {
    /// The stream for (`sweep_seed`, `stream`) only.
    pub fn new(sweep_seed: u64, stream: u64) -> Self {
        let a = splitmix64(sweep_seed ^ splitmix64(stream));
        let b = splitmix64(a ^ 0xD1B5_4A32_D192_ED03);
        Self(Pcg64Mcg::new(((a as u128) << 64) | b as u128 | 1))
    }

    /// The next raw 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform on `[0, 1)`, 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box-Muller, one of the pair).
    pub fn standard_normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit(); // (0, 1]
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

impl Distribution {
    /// One draw.
    pub fn sample(&self, rng: &mut SampleRng) -> Value {
        match self {
            Distribution::Uniform { low, high } => Value::Float(low + (high - low) * rng.unit()),
            Distribution::LogUniform { low, high } => {
                Value::Float((low.ln() + (high.ln() - low.ln()) * rng.unit()).exp())
            }
            Distribution::Normal { mean, std, min, max } => {
                let mut x = mean + std * rng.standard_normal();
                if let Some(lo) = min {
                    x = x.max(*lo);
                }
                if let Some(hi) = max {
                    x = x.min(*hi);
                }
                Value::Float(x)
            }
            Distribution::List { values } => {
                let i = ((rng.unit() * values.len() as f64) as usize).min(values.len() - 1);
                values[i].clone()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(src: &str) -> DistributionFile {
        toml::from_str(src).unwrap()
    }

    #[test]
    fn impossible_distributions_are_refused_with_the_field() {
        let cases = [
            ("kind = \"uniform\"\nlow = 2.0\nhigh = 1.0", "p.high", "impossible"),
            ("kind = \"normal\"\nmean = 0.0\nstd = -1.0", "p.std", "impossible"),
            ("kind = \"list\"\nvalues = []", "p.values", "impossible"),
            ("kind = \"log_uniform\"\nlow = 0.0\nhigh = 1.0", "p.low", "impossible"),
            (
                "kind = \"normal\"\nmean = 0.0\nstd = 1.0\nmin = 1.0\nmax = 0.0",
                "p.max",
                "impossible",
            ),
            ("kind = \"uniform\"\nlow = 1.0", "p.high", "needs"),
            ("kind = \"uniform\"\nlow = 1.0\nhigh = 2.0\nstd = 1.0", "p.std", "takes no"),
            ("kind = \"uniform\"\nlow = nan\nhigh = 1.0", "p.low", "finite"),
        ];
        // An unknown kind is refused when the file is parsed (a serde enum).
        let e = toml::from_str::<DistributionFile>("kind = \"beta\"").unwrap_err();
        assert!(e.message().contains("unknown variant"), "{e}");
        for (src, field, what) in cases {
            let e = file(src).validate("p").unwrap_err();
            assert_eq!(e.field, field, "{src}: {e}");
            assert!(e.to_string().contains(what), "{src}: {e}");
        }
    }

    /// Moments of 20 000 draws within 4 standard errors of the distribution's.
    #[test]
    fn samples_have_the_distributions_moments() {
        let n = 20_000;
        let moments = |d: &Distribution, seed: u64| {
            let mut rng = SampleRng::new(seed, 0);
            let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut rng).as_float().unwrap()).collect();
            let m = xs.iter().sum::<f64>() / n as f64;
            let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
            (m, v, xs)
        };
        let (m, v, xs) = moments(&Distribution::Uniform { low: 20.0, high: 60.0 }, 1);
        let sd = 40.0 / 12f64.sqrt();
        assert!((m - 40.0).abs() < 4.0 * sd / (n as f64).sqrt(), "{m}");
        assert!((v.sqrt() - sd).abs() < 0.02 * sd, "{v}");
        assert!(xs.iter().all(|x| (20.0..60.0).contains(x)));
        let (m, v, _) =
            moments(&Distribution::Normal { mean: 2.0, std: 0.5, min: None, max: None }, 2);
        assert!((m - 2.0).abs() < 4.0 * 0.5 / (n as f64).sqrt(), "{m}");
        assert!((v.sqrt() - 0.5).abs() < 0.02, "{v}");
        let d = Distribution::Normal { mean: 0.0, std: 1.0, min: Some(-0.5), max: Some(0.5) };
        let (_, _, xs) = moments(&d, 3);
        assert!(xs.iter().all(|x| (-0.5..=0.5).contains(x)));
        // Log-uniform: ln x uniform, so the median is the geometric mean.
        let (_, _, mut xs) = moments(&Distribution::LogUniform { low: 0.01, high: 1.0 }, 4);
        xs.sort_by(f64::total_cmp);
        assert!((xs[n / 2] - 0.1).abs() < 0.01, "{}", xs[n / 2]);
    }

    #[test]
    fn list_draws_every_value_about_equally() {
        let d = Distribution::List {
            values: vec![Value::Integer(0), Value::Integer(1), Value::Integer(2)],
        };
        let mut rng = SampleRng::new(7, 9);
        let mut counts = [0usize; 3];
        for _ in 0..30_000 {
            counts[d.sample(&mut rng).as_integer().unwrap() as usize] += 1;
        }
        assert!(counts.iter().all(|c| (9_500..10_500).contains(c)), "{counts:?}");
    }

    /// The streams against an implementation written apart from this one (Python, from the
    /// algorithms' papers: Vigna's SplitMix64, O'Neill's PCG 128-bit MCG with the XSL-RR output):
    /// SplitMix64's published first output for state 0, and the first words of three streams, so
    /// a changed constant, seed mix or output function fails here (sweeps' draws would change).
    #[test]
    fn streams_match_an_independent_implementation() {
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        let words = |seed: u64, stream: u64, n: usize| -> Vec<u64> {
            let mut r = SampleRng::new(seed, stream);
            (0..n).map(|_| r.next_u64()).collect()
        };
        assert_eq!(
            words(5, 3, 4),
            [
                0xd63d_7241_de24_71eb,
                0x5def_3432_116e_dafa,
                0x43af_ad21_f339_91f9,
                0xaa16_54b2_fe7a_4fd0
            ]
        );
        assert_eq!(words(6, 3, 2), [0xf299_9263_5aa7_8c20, 0x92df_fdc9_cb95_7091]);
        assert_eq!(words(5, 4, 2), [0x158e_6ce5_d542_0fbc, 0x06c1_f226_307f_31b1]);
    }
}

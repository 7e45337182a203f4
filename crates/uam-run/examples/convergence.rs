//! Step convergence of shipped scenarios (docs/ACCURACY.md): each scenario at the listed physics
//! steps against its run at the reference step (same seed), the worst deviation over the logged
//! rows and the wall time of each run.
//!
//! ```text
//! cargo run --release -p uam-run --example convergence -- [--ref DT] [--repeat N] SCENARIO.toml... -- DT...
//! ```
//! `--perturb DX` offsets the compared runs' initial x by DX \[m\] (sensitivity to a tiny
//! perturbation); `--duration S` shortens every run; `--position-period S` sets every run's
//! position-loop period (steps must divide it: 0.008 lets a 4 ms step land on both loops, which
//! the shipped 10 ms period does not); `--method NAME` steps the compared runs with
//! that integrator (`uam_sim::integrator::Method::name`: rk4, kutta3, ralston3, heun2, midpoint2,
//! ralston2, damped3), `--ref-method NAME` the reference (default rk4); `--seeds N` runs every scenario on
//! the noise seeds 1 to N instead of its own (both runs of a pair on the same seed; the scenario's
//! name printed as `NAME@SEED`): whether its agreement holds over seeds or only on its own;
//! `--first-seed F` starts them at F (seeds F to F + N - 1: a held-out set).
//! Prints one line per (scenario, step): `scenario method dt_s ee_mm structure_mm attitude_deg
//! t_worst_s rows same_length wall_s completed` (wall: the fastest of `--repeat` runs).
//!
//! `--shadowed MAX_TIES` compares each step instead with the reference step across ties of the
//! flight software's decisions (`uam_run::convergence::shadowed_deviation`, the reference at the
//! compared run's method; `DT / --ref` must be a whole number) and prints `scenario method dt_s
//! direct_ee_mm direct_attitude_deg shadowed_ee_mm shadowed_structure_mm shadowed_attitude_deg
//! ties resolved ties_s`.

use std::path::Path;
use uam_run::convergence::deviation;
use uam_run::runner::{prepare, run_setup};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut take = |flag: &str, default: f64| -> f64 {
        match args.iter().position(|a| a == flag) {
            Some(i) => {
                let v = args[i + 1].parse().expect("a number");
                args.drain(i..i + 2);
                v
            }
            None => default,
        }
    };
    let dt_ref = take("--ref", 0.0000625);
    let repeat = take("--repeat", 1.0) as usize;
    // Initial x offset [m] of the compared runs (not the reference): the trajectory's sensitivity.
    let perturb = take("--perturb", 0.0);
    let duration = take("--duration", 0.0);
    let n_seeds = take("--seeds", 0.0) as u64;
    let first_seed = take("--first-seed", 1.0) as u64;
    let max_ties = take("--shadowed", 0.0) as usize;
    let position_period = take("--position-period", 0.0);
    let mut take_name = |flag: &str, default: &str| -> String {
        match args.iter().position(|a| a == flag) {
            Some(i) => {
                let v = args[i + 1].clone();
                args.drain(i..i + 2);
                v
            }
            None => default.to_string(),
        }
    };
    let method = take_name("--method", uam_sim::integrator::Method::default().name());
    let ref_method = take_name("--ref-method", "rk4");
    for m in [&method, &ref_method] {
        assert!(uam_sim::integrator::Method::from_name(m).is_some(), "unknown method {m}");
    }
    // The runner builds its world with the study's integrator.
    let use_method =
        |m: &str| uam_sim::world::set_study_method(uam_sim::integrator::Method::from_name(m));
    let split = args.iter().position(|a| a == "--").unwrap_or(args.len());
    let (files, dts) = args.split_at(split);
    let dts: Vec<f64> = dts.iter().skip(1).map(|d| d.parse().expect("a step")).collect();
    let seeds: Vec<Option<u64>> = if n_seeds == 0 {
        vec![None]
    } else {
        (first_seed..first_seed + n_seeds).map(Some).collect()
    };
    // Per scenario file and step, for `--shadowed`'s summary lines: runs, runs within the bar
    // directly, runs within it shadowed, runs with a tie, ties, worst shadowed ee mm / att deg.
    let mut tally: std::collections::BTreeMap<(String, String), [f64; 7]> = Default::default();
    for (file, seed) in files.iter().flat_map(|f| seeds.iter().map(move |s| (f, *s))) {
        let mut s = uam_run::Scenario::from_file(Path::new(file)).expect("scenario loads");
        let base_name = s.name.clone();
        if duration > 0.0 {
            s.duration_s = duration;
        }
        if position_period > 0.0 {
            s.timing.position_period_s = position_period;
        }
        if let Some(seed) = seed {
            s.seed = seed;
            s.name = format!("{}@{seed}", s.name);
        }
        let run = |s: &uam_run::Scenario, dt: f64, n: usize| {
            let mut s = s.clone();
            s.timing.physics_dt_s = dt;
            let mut setup = prepare(&s).expect("scenario prepares");
            // Contact-law overrides for experiments (docs/ACCURACY.md): CONVERGENCE_CONTACT =
            // "k,c,mu,v_eps".
            if let Ok(c) = std::env::var("CONVERGENCE_CONTACT") {
                let v: Vec<f64> = c.split(',').map(|x| x.parse().expect("number")).collect();
                setup.contact.stiffness_n_per_m = v[0];
                setup.contact.damping_n_s_per_m = v[1];
                setup.contact.friction_mu = v[2];
                setup.contact.v_eps_m_s = v[3];
            }
            let mut best = f64::INFINITY;
            let mut out = None;
            for _ in 0..n.max(1) {
                let t = std::time::Instant::now();
                let r = run_setup(&setup, &mut |_| {});
                best = best.min(t.elapsed().as_secs_f64());
                out = Some(r);
            }
            (out.expect("one run"), best)
        };
        if max_ties > 0 {
            use_method(&method);
            for &dt in &dts {
                let factor = (dt / dt_ref).round();
                assert!((dt / dt_ref - factor).abs() < 1e-9, "DT / --ref is not a whole number");
                let mut sc = s.clone();
                sc.timing.physics_dt_s = dt;
                let setup = prepare(&sc).expect("scenario prepares");
                let r = uam_run::convergence::shadowed_deviation(&setup, factor as u64, max_ties);
                if let Ok(dir) = std::env::var("CONVERGENCE_DUMP") {
                    let f =
                        |n: String| std::fs::File::create(Path::new(&dir).join(n)).expect("dump");
                    r.coarse.write_csv(f(format!("{}-{dt}.csv", s.name))).expect("csv");
                    r.fine.write_csv(f(format!("{}-fine.csv", s.name))).expect("csv");
                }
                let ties: Vec<String> = r.ties_s.iter().map(|t| format!("{t:.2}")).collect();
                let within = |d: &uam_run::convergence::Deviation| {
                    d.end_effector_m < 1e-3
                        && d.structure_m < 1e-3
                        && d.attitude_rad < 0.2_f64.to_radians()
                };
                let t = tally.entry((base_name.clone(), format!("{dt}"))).or_default();
                t[0] += 1.0;
                t[1] += f64::from(u8::from(within(&r.direct) && r.direct.same_length));
                t[2] += f64::from(u8::from(within(&r.shadowed) && r.resolved));
                t[3] += f64::from(u8::from(!r.ties_s.is_empty()));
                t[4] += r.ties_s.len() as f64;
                t[5] = t[5].max(r.shadowed.end_effector_m * 1e3);
                t[6] = t[6].max(r.shadowed.attitude_rad.to_degrees());
                println!(
                    "{} {method} {dt} {:.3} {:.3} {:.3} {:.3} {:.3} {} {} {}",
                    s.name,
                    r.direct.end_effector_m * 1e3,
                    r.direct.attitude_rad.to_degrees(),
                    r.shadowed.end_effector_m * 1e3,
                    r.shadowed.structure_m * 1e3,
                    r.shadowed.attitude_rad.to_degrees(),
                    r.ties_s.len(),
                    r.resolved,
                    if ties.is_empty() { "-".to_string() } else { ties.join(",") },
                );
            }
            continue;
        }
        use_method(&ref_method);
        let (reference, _) = run(&s, dt_ref, 1);
        use_method(&method);
        for &dt in &dts {
            let mut sp = s.clone();
            sp.p_WB0_m[0] += perturb;
            let (r, wall) = run(&sp, dt, repeat);
            let d = deviation(&r.log, &reference.log);
            if let Ok(dir) = std::env::var("CONVERGENCE_DUMP") {
                let f = |n: String| std::fs::File::create(Path::new(&dir).join(n)).expect("dump");
                r.log.write_csv(f(format!("{}-{dt}.csv", s.name))).expect("csv");
                reference.log.write_csv(f(format!("{}-ref.csv", s.name))).expect("csv");
            }
            println!(
                "{} {method} {dt} {:.3} {:.3} {:.3} {:.2} {} {} {:.4} {}",
                s.name,
                d.end_effector_m * 1e3,
                d.structure_m * 1e3,
                d.attitude_rad.to_degrees(),
                d.t_end_effector_s,
                d.rows,
                d.same_length,
                wall,
                r.outcome.is_completed(),
            );
        }
        s.timing.physics_dt_s = dt_ref;
    }
    // `--shadowed`: one summary line per scenario and step (1 mm / 0.2 deg bar).
    for ((name, dt), t) in &tally {
        println!(
            "summary {name} {dt} runs {} direct_within {} shadowed_within {} runs_with_ties {} ties {} worst_ee_mm {:.3} worst_att_deg {:.3}",
            t[0], t[1], t[2], t[3], t[4], t[5], t[6]
        );
    }
}

//! Values that are valid but implausible for a multirotor of this class (an aerial manipulator of
//! about 0.5 to 30 kg): `uam check` prints them as warnings with the likely cause (a value in
//! milliseconds where seconds are asked, rpm where rad/s are), and still exits 0. Also the servos
//! too stiff for the physics step ([`servo_stiffness_warnings`]) and fields still spelled with a
//! renamed name ([`renamed_field_notes`]). Beside the validation of the same files: these judge
//! values that validate.
//!
//! The table [`ROBOT_RANGES`] lists each field's plausible range and the unit slip that usually
//! puts a value outside it; docs/FORMATS.md does not repeat it (`uam check` is the reference).

use crate::Scenario;
use uam_model::RobotParams;

/// A plausible range of one field and what a value outside it usually means.
#[derive(Debug, Clone, Copy)]
pub struct Plausible {
    /// The field, as the robot or scenario file names it (`[i]` for each entry of an array).
    pub field: &'static str,
    /// Smallest plausible value.
    pub lo: f64,
    /// Largest plausible value.
    pub hi: f64,
    /// The unit of the field.
    pub unit: &'static str,
    /// The likely cause of a value above `hi`.
    pub too_big: &'static str,
    /// The likely cause of a value below `lo`.
    pub too_small: &'static str,
}

/// Plausible ranges of the robot file's fields for a multirotor of this class.
pub const ROBOT_RANGES: [Plausible; 9] = [
    Plausible {
        field: "base.mass_kg",
        lo: 0.2,
        hi: 30.0,
        unit: "kg",
        too_big: "grams? (2300 g = 2.3 kg)",
        too_small: "a multirotor that carries an arm weighs more",
    },
    Plausible {
        field: "joints[i].link.mass_kg",
        lo: 1e-3,
        hi: 5.0,
        unit: "kg",
        too_big: "grams? (120 g = 0.12 kg)",
        too_small: "an arm link weighs at least a few grams",
    },
    Plausible {
        field: "rotors[i].time_constant_s",
        lo: 0.003,
        hi: 0.3,
        unit: "s",
        too_big: "did you mean ms? (30 ms = 0.03 s)",
        too_small: "a propeller does not spin up that fast",
    },
    Plausible {
        field: "rotors[i].thrust_max_n",
        lo: 1.0,
        hi: 300.0,
        unit: "N",
        too_big: "grams-force? (2000 gf = 19.6 N)",
        too_small: "kilograms-force? (2 kgf = 19.6 N)",
    },
    Plausible {
        field: "rotors[i].position_m",
        lo: 0.03,
        hi: 2.0,
        unit: "m from the centre",
        too_big: "millimetres or centimetres? (240 mm = 0.24 m)",
        too_small: "the rotors overlap the centre",
    },
    Plausible {
        field: "servos[i].speed_limit_rad_s",
        lo: 0.3,
        hi: 30.0,
        unit: "rad/s",
        too_big: "rpm? (46 rpm = 4.8 rad/s) or deg/s? (275 deg/s = 4.8 rad/s)",
        too_small: "rad/min? a servo turns at least a few tenths of a radian per second",
    },
    Plausible {
        field: "servos[i].torque_limit_n_m",
        lo: 0.05,
        hi: 50.0,
        unit: "N m",
        too_big: "N cm or kgf cm? (41 kgf cm = 4.0 N m)",
        too_small: "a servo that lifts an arm gives at least 0.05 N m",
    },
    Plausible {
        field: "end_effector.pad_radius_m",
        lo: 0.002,
        hi: 0.3,
        unit: "m",
        too_big: "millimetres? (30 mm = 0.03 m)",
        too_small: "a pad that small concentrates the contact force",
    },
    Plausible {
        field: "joints[i].origin_xyz_m",
        lo: 0.0,
        hi: 1.5,
        unit: "m from the parent frame",
        too_big: "millimetres or centimetres? (100 mm = 0.1 m)",
        too_small: "",
    },
];

/// Plausible ranges of a scenario's fields.
pub const SCENARIO_RANGES: [Plausible; 3] = [
    Plausible {
        field: "sensors.mocap_*.latency_s",
        lo: 0.0,
        hi: 0.2,
        unit: "s",
        too_big: "did you mean ms? (20 ms = 0.02 s)",
        too_small: "",
    },
    Plausible {
        field: "sensors.mocap_*.rate_hz",
        lo: 20.0,
        hi: 1000.0,
        unit: "Hz",
        too_big: "",
        too_small: "a period in ms where a rate in Hz is asked? (10 ms = 100 Hz)",
    },
    Plausible {
        field: "timing.position_period_s",
        lo: 0.001,
        hi: 0.05,
        unit: "s",
        too_big: "the paper's outer loop runs at 100 Hz (0.01 s); did you mean ms?",
        too_small: "",
    },
];

fn range(table: &[Plausible], field: &str) -> Plausible {
    *table.iter().find(|p| p.field == field).expect("a field of the table")
}

/// One warning if `value` of `field` (the name printed, e.g. `rotors[2].time_constant_s`) is out of
/// the plausible range `p`.
fn judge(p: &Plausible, field: String, value: f64, out: &mut Vec<String>) {
    let cause = if value > p.hi {
        p.too_big
    } else if value < p.lo {
        p.too_small
    } else {
        return;
    };
    let mut w = format!(
        "{field}: {value} {} is valid but implausible for a multirotor of this class (plausible: \
         {} to {} {})",
        p.unit, p.lo, p.hi, p.unit
    );
    if !cause.is_empty() {
        w.push_str(&format!("; {cause}"));
    }
    out.push(w);
}

/// The warnings of a robot: each field outside [`ROBOT_RANGES`], and a robot whose rotors cannot
/// lift it with a margin for pushing.
pub fn robot_warnings(r: &RobotParams) -> Vec<String> {
    let mut out = Vec::new();
    let t = &ROBOT_RANGES;
    judge(&range(t, "base.mass_kg"), "base.mass_kg".into(), r.base_mass_kg(), &mut out);
    let link_masses = (1..=r.n_joints()).map(|k| r.body_inertia(k).mass_kg);
    for (i, m) in link_masses.enumerate() {
        judge(
            &range(t, "joints[i].link.mass_kg"),
            format!("joints[{i}].link.mass_kg"),
            m,
            &mut out,
        );
    }
    for (i, j) in r.joints().iter().enumerate() {
        let d = j.origin.pos.norm();
        judge(
            &range(t, "joints[i].origin_xyz_m"),
            format!("joints[{i}].origin_xyz_m"),
            d,
            &mut out,
        );
    }
    for (i, rotor) in r.rotors().iter().enumerate() {
        let f = |name: &str| format!("rotors[{i}].{name}");
        judge(
            &range(t, "rotors[i].time_constant_s"),
            f("time_constant_s"),
            rotor.time_constant_s,
            &mut out,
        );
        judge(&range(t, "rotors[i].thrust_max_n"), f("thrust_max_n"), rotor.thrust_max_n, &mut out);
        let arm = rotor.position_B_m.xy().norm();
        judge(&range(t, "rotors[i].position_m"), f("position_m"), arm, &mut out);
    }
    for (i, s) in r.servos().iter().enumerate() {
        let f = |name: &str| format!("servos[{i}].{name}");
        judge(
            &range(t, "servos[i].speed_limit_rad_s"),
            f("speed_limit_rad_s"),
            s.speed_limit_rad_s,
            &mut out,
        );
        judge(
            &range(t, "servos[i].torque_limit_n_m"),
            f("torque_limit_n_m"),
            s.torque_limit_n_m,
            &mut out,
        );
    }
    // A URDF declares no rotors and no pad (enough for `uam dynamics`): nothing more to judge.
    if r.rotors().is_empty() {
        return out;
    }
    judge(
        &range(t, "end_effector.pad_radius_m"),
        "end_effector.pad_radius_m".into(),
        r.end_effector().pad_radius_m,
        &mut out,
    );
    let weight_n = r.total_mass_kg() * 9.81;
    let thrust_n: f64 = r.rotors().iter().map(|x| x.thrust_max_n).sum();
    if thrust_n < 1.5 * weight_n {
        out.push(format!(
            "rotors: the rotors' maximum thrust {thrust_n:.1} N is less than 1.5 times the weight \
             {weight_n:.1} N; pushing needs the margin (the run may end with \"thrust saturated\")"
        ));
    }
    out
}

/// The warnings of a scenario's own values (its robot's are [`robot_warnings`]).
pub fn scenario_warnings(s: &Scenario) -> Vec<String> {
    let mut out = Vec::new();
    let t = &SCENARIO_RANGES;
    for stream in ["mocap_vehicle", "mocap_structure"] {
        let Some(tab) = s.sensors.get(stream).and_then(|v| v.as_table()) else { continue };
        for (key, name) in
            [("latency_s", "sensors.mocap_*.latency_s"), ("rate_hz", "sensors.mocap_*.rate_hz")]
        {
            if let Some(v) =
                tab.get(key).and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            {
                judge(&range(t, name), format!("sensors.{stream}.{key}"), v, &mut out);
            }
        }
    }
    judge(
        &range(t, "timing.position_period_s"),
        "timing.position_period_s".into(),
        s.timing.position_period_s,
        &mut out,
    );
    out
}

/// Every renamed field of the files `uam check` reads that is still read under its old name, as
/// `(old, new)`: the robot file's ([`uam_model::robot_file::RENAMED_FIELDS`]; a scenario's own
/// fields have not been renamed).
fn renamed_fields() -> impl Iterator<Item = (&'static str, &'static str)> {
    uam_model::robot_file::RENAMED_FIELDS.into_iter()
}

/// One note per field of a TOML file spelled with a deprecated name, with its path
/// (`servos[1].speed_limit_radps: deprecated name, read as speed_limit_rad_s ...`); empty for a
/// file that is not TOML (a URDF) or uses the current names.
pub fn renamed_field_notes(text: &str) -> Vec<String> {
    fn walk(v: &toml::Value, path: &str, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, child) in t {
                    let here = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                    if let Some((_, new)) = renamed_fields().find(|(old, _)| old == k) {
                        out.push(format!(
                            "{here}: deprecated name, read as `{new}` (rename it; the old name \
                             will stop being read; docs/CHANGELOG.md)"
                        ));
                    }
                    walk(child, &here, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, child) in a.iter().enumerate() {
                    walk(child, &format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(table) = toml::from_str::<toml::Table>(text) {
        walk(&toml::Value::Table(table), "", &mut out);
    }
    out
}

/// The servos whose velocity loop is too stiff for a step of `dt_s` of the runs' integrator
/// ([`uam_sim::integrator::Method::default`], Heun's RK2): a servo's torque `k_v (w_cmd - q_dot)`
/// on a joint of effective inertia `I` (armature plus the link inertia the joint sees with the
/// base and the other joints free, `1 / (M^-1)_jj` at the upright base and zero joint angles) is a
/// real pole `lambda = k_v / I`; the step is unstable past `lambda dt` greater than the method's
/// real stability limit (2 for Heun's RK2, 2.512 for Kutta's RK3, 2.785 for RK4). One message per
/// such joint (empty when all are fine).
pub fn servo_stiffness_warnings(robot: &uam_model::RobotParams, dt_s: f64) -> Vec<String> {
    let nv = robot.nv();
    let mut q = uam_model::ConfigVector::zeros();
    q[6] = 1.0;
    let mut data = uam_model::Data::new();
    let m = uam_model::mass_matrix(robot, &mut data, &q);
    let dense = nalgebra::DMatrix::from_fn(nv, nv, |r, c| m[(r, c)]);
    let Some(inv) = dense.try_inverse() else {
        return vec!["the mass matrix at zero joint angles is singular".into()];
    };
    let method = uam_sim::integrator::Method::default();
    let bound = method.real_stability_limit();
    let mut out = Vec::new();
    for (k, servo) in robot.servos().iter().enumerate() {
        let inertia = 1.0 / inv[(6 + k, 6 + k)];
        let lambda = servo.velocity_gain_n_m_s_per_rad / inertia;
        let z = lambda * dt_s;
        if z.is_nan() || z > bound {
            out.push(format!(
                "servos[{k}]: velocity loop too stiff for the physics step: k_v / I = {:.4} / {:.3e} \
                 kg m^2 (armature {:.3e} + link) = {lambda:.1} 1/s, times dt {dt_s} s = {z:.2} > {} \
                 (the stability bound of the integrator, {}); the joint will oscillate or diverge \
                 (allowed: a larger armature_kg_m2 or a smaller timing.physics_dt_s)",
                servo.velocity_gain_n_m_s_per_rad,
                inertia,
                servo.armature_kg_m2,
                bound,
                method.name()
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(edit: impl Fn(String) -> String) -> RobotParams {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/s500-2dof.toml"
        ))
        .unwrap();
        RobotParams::from_toml_str(&edit(text)).unwrap()
    }

    #[test]
    fn the_shipped_robot_is_plausible() {
        assert_eq!(robot_warnings(&robot(|t| t)), Vec::<String>::new());
    }

    #[test]
    fn unit_slips_are_named() {
        let r = robot(|t| t.replacen("time_constant_s = 0.03", "time_constant_s = 30", 1));
        let w = robot_warnings(&r);
        assert!(
            w.iter().any(|x| x.starts_with("rotors[0].time_constant_s: 30 s") && x.contains("ms?")),
            "{w:?}"
        );
        let r = robot(|t| t.replacen("speed_limit_rad_s = 4.8", "speed_limit_rad_s = 46", 1));
        let w = robot_warnings(&r);
        assert!(
            w.iter()
                .any(|x| x.starts_with("servos[0].speed_limit_rad_s: 46") && x.contains("rpm?")),
            "{w:?}"
        );
        let r = robot(|t| t.replacen("mass_kg = 2.3", "mass_kg = 2300", 1));
        let w = robot_warnings(&r);
        assert!(
            w.iter().any(|x| x.starts_with("base.mass_kg: 2300") && x.contains("grams?")),
            "{w:?}"
        );
    }

    /// The shipped robot's servos are within the integrator's bound at the default 2 ms step; a velocity
    /// gain 100 times larger is not, and the warning names the servo and the bound.
    #[test]
    fn stiff_servos_are_named() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
        let r = RobotParams::from_file(path).unwrap();
        assert!(servo_stiffness_warnings(&r, 0.002).is_empty());
        let text = std::fs::read_to_string(path).unwrap();
        let kv = r.servos()[0].velocity_gain_n_m_s_per_rad;
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with("velocity_gain_n_m_s_per_rad"))
            .expect("the servo's velocity gain in the robot file");
        let stiff =
            text.replacen(line, &format!("velocity_gain_n_m_s_per_rad = {}", kv * 100.0), 1);
        let r = RobotParams::from_toml_str(&stiff).unwrap();
        let w = servo_stiffness_warnings(&r, 0.002);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("servos[0]") && w[0].contains("> 2 ("), "{}", w[0]);
    }

    /// `lambda = k_v / I` [1/s] as a warning prints it (`... = 1234.5 1/s, times dt ...`).
    fn lambda_of(message: &str) -> f64 {
        message.split(" 1/s").next().unwrap().rsplit("= ").next().unwrap().parse().unwrap()
    }

    /// The servo check uses the runs' integrator's bound: a step just past Heun's RK2 limit (2)
    /// warns although it is inside Kutta's RK3's (2.512), and a step just under it does not.
    #[test]
    fn servo_check_uses_the_default_integrators_stability_limit() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
        let robot = RobotParams::from_file(path).unwrap();
        let limit = uam_sim::integrator::Method::default().real_stability_limit();
        assert_eq!(limit, 2.0);
        // A 1 s step makes every servo warn; each message gives its `lambda`.
        let w = servo_stiffness_warnings(&robot, 1.0);
        assert_eq!(w.len(), robot.servos().len(), "{w:?}");
        let lambdas: Vec<f64> = w.iter().map(|m| lambda_of(m)).collect();
        let stiffest = lambdas.iter().cloned().fold(0.0, f64::max);
        assert!(lambdas.iter().all(|l| *l > 0.0), "{lambdas:?}");
        // Every servo 1 % inside the limit: no warning.
        assert!(servo_stiffness_warnings(&robot, 0.99 * limit / stiffest).is_empty());
        // Servo 0 2 % past Heun's limit, still inside Kutta's RK3's: it warns, naming the bound
        // and the method.
        assert!(1.02 * limit < 2.512);
        let w = servo_stiffness_warnings(&robot, 1.02 * limit / lambdas[0]);
        assert!(
            w.iter()
                .any(|m| m.starts_with("servos[0]") && m.contains("> 2 (") && m.contains("heun2")),
            "{w:?}"
        );
    }
}

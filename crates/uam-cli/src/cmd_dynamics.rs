//! `uam dynamics ROBOT --q ... --v ...`: the mass matrix, bias and gravity vectors of a robot at a
//! state, as JSON (for cross-checks against other rigid-body libraries, e.g. Pinocchio).

use uam_model::{ConfigVector, Data, RobotParams, VelocityVector};

use crate::error::CliError;

/// Arguments of `uam dynamics`.
///
/// Coordinates follow Pinocchio's free-flyer convention:
/// q = [base position in world (x, y, z) m; base quaternion (x, y, z, w); joint angles rad],
/// v = [base linear velocity in the body frame m/s; base angular velocity in the body frame rad/s;
/// joint rates rad/s]. The output generalized forces are [base force in the body frame N; base
/// torque about the base origin in the body frame N m; joint torques N m]. Gravity is 9.81 m/s^2
/// along -z of the world.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "q = [p_WB (3); quaternion x, y, z, w (4); joint angles (n)] (nq = 7 + n)\n\
                  v = [linear velocity in B (3); angular velocity in B (3); joint rates (n)] (nv = 6 + n)\n\
                  Pinocchio's free-flyer convention. Prints JSON {\"mass_matrix\", \"bias\" (= C v + g), \"gravity\",\n\
                  \"armature_kg_m2\" (per joint; 0 for a bare URDF)}."
)]
pub struct DynamicsArgs {
    /// Robot file: a robot TOML, or a URDF whose root link is the floating base.
    pub robot: std::path::PathBuf,
    /// Generalized position, comma-separated: base position in world (3), base quaternion x, y, z, w
    /// (4), joint angles (n).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Generalized velocity, comma-separated: base linear velocity in the body frame (3), base
    /// angular velocity in the body frame (3), joint rates (n).
    #[arg(long, allow_hyphen_values = true)]
    pub v: String,
}

/// `s` as `len` finite numbers for `--name`; the error names the robot file whose size it is.
fn parse_list(
    name: &str,
    s: &str,
    len: usize,
    robot: &std::path::Path,
) -> Result<Vec<f64>, CliError> {
    let vals: Vec<f64> = s
        .split(',')
        .map(|t| t.trim())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                CliError::BadInput(format!("--{name}: `{t}` is not a finite number"))
            })
        })
        .collect::<Result<_, _>>()?;
    if vals.len() != len {
        return Err(CliError::BadInput(format!(
            "--{name}: {} values given (allowed: exactly {len} for the robot in {})",
            vals.len(),
            robot.display()
        )));
    }
    Ok(vals)
}

/// Runs `uam dynamics`.
pub fn run(args: &DynamicsArgs) -> Result<(), CliError> {
    let robot =
        RobotParams::from_file(&args.robot).map_err(|e| CliError::BadInput(e.to_string()))?;
    let (nq, nv) = (robot.nq(), robot.nv());
    let qv = parse_list("q", &args.q, nq, &args.robot)?;
    let vv = parse_list("v", &args.v, nv, &args.robot)?;
    let quat_norm = qv[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
    if (quat_norm - 1.0).abs() > 1e-6 {
        return Err(CliError::BadInput(format!(
            "--q: quaternion (entries 4-7) has norm {quat_norm} (allowed: unit norm within 1e-6)"
        )));
    }
    let mut q = ConfigVector::zeros();
    q.as_mut_slice()[..nq].copy_from_slice(&qv);
    let mut v = VelocityVector::zeros();
    v.as_mut_slice()[..nv].copy_from_slice(&vv);
    let mut data = Data::new();
    let m = uam_model::mass_matrix(&robot, &mut data, &q);
    let h = uam_model::bias(&robot, &mut data, &q, &v);
    let g = uam_model::gravity(&robot, &mut data, &q);
    let rows: Vec<Vec<f64>> = (0..nv).map(|r| (0..nv).map(|c| m[(r, c)]).collect()).collect();
    let out = serde_json::json!({
        "robot": robot.name(),
        "nq": nq,
        "nv": nv,
        "mass_matrix": rows,
        "bias": h.as_slice()[..nv].to_vec(),
        "gravity": g.as_slice()[..nv].to_vec(),
        "armature_kg_m2": (0..robot.n_joints()).map(|k| robot.armature_kg_m2(k)).collect::<Vec<_>>(),
    });
    println!("{out}");
    Ok(())
}

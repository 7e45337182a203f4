//! URDF import (crate `urdf-rs`): the root link is the floating base; the tree must be a serial
//! chain of revolute or continuous joints; fixed joints are merged into their parent body.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::ModelError;
use crate::params::{BodyTree, JointParams, check_inertia};
use crate::spatial::{Inertia, Placement};

fn pose(p: &urdf_rs::Pose) -> Placement {
    Placement {
        rot: Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]).into_inner(),
        pos: Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    }
}

/// Loads a URDF body tree.
pub(crate) fn load_urdf(path: &Path) -> Result<BodyTree, ModelError> {
    let file = path.display().to_string();
    if !path.is_file() {
        return Err(ModelError::new(
            &file,
            "(file)",
            "URDF file not found",
            Some("an existing .urdf file"),
        ));
    }
    let robot = urdf_rs::read_file(path)
        .map_err(|e| ModelError::new(&file, "(xml)", format!("cannot parse URDF: {e}"), None))?;
    let is_child = |name: &str| robot.joints.iter().any(|j| j.child.link == name);
    let roots: Vec<&urdf_rs::Link> = robot.links.iter().filter(|l| !is_child(&l.name)).collect();
    if roots.len() != 1 {
        return Err(ModelError::new(
            &file,
            "link",
            format!("{} root links", roots.len()),
            Some("exactly one root link (the floating base)"),
        ));
    }
    let mut tree = BodyTree { name: robot.name.clone(), ..BodyTree::default() };
    // Each body is a URDF link plus everything attached to it by fixed joints; at most one
    // revolute joint may leave a body (a serial chain).
    let mut body_link = roots[0];
    let mut moving: Option<(&urdf_rs::Joint, Placement)> = None;
    loop {
        let mut body = Inertia::default();
        let mut stack: Vec<(&urdf_rs::Link, Placement)> = vec![(body_link, Placement::default())];
        let mut next: Option<(&urdf_rs::Joint, Placement)> = None;
        while let Some((link, t_body_link)) = stack.pop() {
            body = body.add(&link_inertia(&file, link, &t_body_link)?);
            for j in robot.joints.iter().filter(|j| j.parent.link == link.name) {
                let origin = t_body_link.compose(&pose(&j.origin));
                let child =
                    robot.links.iter().find(|l| l.name == j.child.link).ok_or_else(|| {
                        ModelError::new(
                            &file,
                            format!("joint `{}`.child", j.name),
                            format!("link `{}` not found", j.child.link),
                            None,
                        )
                    })?;
                match j.joint_type {
                    urdf_rs::JointType::Fixed => stack.push((child, origin)),
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        if next.is_some() {
                            return Err(ModelError::new(
                                &file,
                                format!("joint `{}`", j.name),
                                format!(
                                    "a second moving joint on body `{}` (a branching tree)",
                                    body_link.name
                                ),
                                Some("a serial chain: at most one revolute joint per body"),
                            ));
                        }
                        next = Some((j, origin));
                    }
                    ref other => {
                        return Err(ModelError::new(
                            &file,
                            format!("joint `{}`.type", j.name),
                            format!("{other:?} joints are not supported"),
                            Some("revolute, continuous, fixed"),
                        ));
                    }
                }
            }
        }
        if let Some((j, origin)) = moving.take() {
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            let axis = a
                .try_normalize(1e-9)
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .ok_or_else(|| {
                    ModelError::new(
                        &file,
                        format!("joint `{}`.axis.xyz", j.name),
                        "has zero length or is not finite",
                        Some("a non-zero vector"),
                    )
                })?;
            tree.joints.push(JointParams { name: j.name.clone(), origin, axis });
        }
        push_body(&file, &mut tree, &body, &body_link.name)?;
        let Some((j, origin)) = next else { break };
        body_link = robot.links.iter().find(|l| l.name == j.child.link).ok_or_else(|| {
            ModelError::new(
                &file,
                format!("joint `{}`.child", j.name),
                format!("link `{}` not found", j.child.link),
                None,
            )
        })?;
        moving = Some((j, origin));
    }
    Ok(tree)
}

/// A link's inertia about the body frame origin, given the link's pose in the body frame.
fn link_inertia(
    file: &str,
    link: &urdf_rs::Link,
    t_body_link: &Placement,
) -> Result<Inertia, ModelError> {
    let f = |s: &str| format!("link `{}`.inertial.{s}", link.name);
    let m = link.inertial.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(ModelError::new(
            file,
            f("mass"),
            format!("{m} is negative or not finite"),
            Some(">= 0"),
        ));
    }
    let ii = &link.inertial.inertia;
    let ic = Matrix3::new(ii.ixx, ii.ixy, ii.ixz, ii.ixy, ii.iyy, ii.iyz, ii.ixz, ii.iyz, ii.izz);
    if m > 0.0 {
        check_inertia(file, &f("inertia"), &ic)?;
    } else if ic.norm() != 0.0 {
        return Err(ModelError::new(
            file,
            f("inertia"),
            "non-zero inertia with zero mass",
            Some("zero inertia for a massless link"),
        ));
    }
    let x = t_body_link.compose(&pose(&link.inertial.origin));
    Ok(Inertia::from_com(m, Vector3::zeros(), ic).to_parent(&x))
}

fn push_body(
    file: &str,
    tree: &mut BodyTree,
    body: &Inertia,
    name: &str,
) -> Result<(), ModelError> {
    if body.mass_kg.is_nan() || body.mass_kg <= 0.0 {
        return Err(ModelError::new(
            file,
            format!("link `{name}`.inertial.mass"),
            "body (with its fixed children) has no mass",
            Some("> 0"),
        ));
    }
    tree.bodies.push(*body);
    Ok(())
}

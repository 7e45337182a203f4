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
    check_tree_names(&file, &robot)?;
    check_finite_poses(&file, &robot)?;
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
    let mut visited = 0usize;
    loop {
        let mut body = Inertia::default();
        let mut stack: Vec<(&urdf_rs::Link, Placement)> = vec![(body_link, Placement::default())];
        let mut next: Option<(&urdf_rs::Joint, Placement)> = None;
        while let Some((link, t_body_link)) = stack.pop() {
            visited += 1;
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
    if visited != robot.links.len() {
        let reached = |l: &&urdf_rs::Link| tree_reaches(&robot, &roots[0].name, &l.name);
        let lost: Vec<&str> =
            robot.links.iter().filter(|l| !reached(l)).map(|l| l.name.as_str()).collect();
        return Err(ModelError::new(
            &file,
            format!("link `{}`", lost.first().copied().unwrap_or("?")),
            format!(
                "{} of {} links are not connected to the root link `{}` ({})",
                robot.links.len() - visited,
                robot.links.len(),
                roots[0].name,
                lost.join(", ")
            ),
            Some("one tree: every link reached from the root through joints"),
        ));
    }
    Ok(tree)
}

/// Whether `to` is reached from `from` through the joints (parent to child).
fn tree_reaches(robot: &urdf_rs::Robot, from: &str, to: &str) -> bool {
    let mut stack = vec![from];
    let mut seen = 0usize;
    while let Some(l) = stack.pop() {
        if l == to {
            return true;
        }
        seen += 1;
        if seen > robot.links.len() {
            return false; // a cycle
        }
        stack.extend(
            robot.joints.iter().filter(|j| j.parent.link == l).map(|j| j.child.link.as_str()),
        );
    }
    false
}

/// Every pose a file gives (joint origins, inertial frames) and every joint limit finite.
fn check_finite_poses(file: &str, robot: &urdf_rs::Robot) -> Result<(), ModelError> {
    let bad = |field: String, v: &[f64]| {
        ModelError::new(
            file,
            field,
            format!("{v:?} is not finite"),
            Some("finite numbers (m for xyz, rad for rpy)"),
        )
    };
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for j in &robot.joints {
        for (what, v) in [("xyz", &j.origin.xyz.0[..]), ("rpy", &j.origin.rpy.0[..])] {
            if !finite(v) {
                return Err(bad(format!("joint `{}`.origin.{what}", j.name), v));
            }
        }
        let l = &j.limit;
        let lim = [l.lower, l.upper, l.effort, l.velocity];
        if !finite(&lim) {
            return Err(bad(format!("joint `{}`.limit", j.name), &lim));
        }
    }
    for link in &robot.links {
        let o = &link.inertial.origin;
        for (what, v) in [("xyz", &o.xyz.0[..]), ("rpy", &o.rpy.0[..])] {
            if !finite(v) {
                return Err(bad(format!("link `{}`.inertial.origin.{what}", link.name), v));
            }
        }
    }
    Ok(())
}

/// Names in the tree: links and joints named once each; every joint's parent and child a link of
/// the file; no link the child of two joints. (urdfdom, which Pinocchio and ROS read URDF with,
/// refuses the same files.)
fn check_tree_names(file: &str, robot: &urdf_rs::Robot) -> Result<(), ModelError> {
    let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let allowed = format!("one of the links: {}", links.join(", "));
    for (i, l) in links.iter().enumerate() {
        if links[..i].contains(l) {
            return Err(ModelError::new(
                file,
                format!("link `{l}`"),
                "a second link of that name",
                Some("link names unique"),
            ));
        }
    }
    for (i, j) in robot.joints.iter().enumerate() {
        if robot.joints[..i].iter().any(|k| k.name == j.name) {
            return Err(ModelError::new(
                file,
                format!("joint `{}`", j.name),
                "a second joint of that name",
                Some("joint names unique"),
            ));
        }
        for (end, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(&name.as_str()) {
                return Err(ModelError::new(
                    file,
                    format!("joint `{}`.{end}", j.name),
                    format!("link `{name}` not found"),
                    Some(&allowed),
                ));
            }
        }
        if robot.joints[..i].iter().any(|k| k.child.link == j.child.link) {
            return Err(ModelError::new(
                file,
                format!("joint `{}`.child", j.name),
                format!("link `{}` is already the child of another joint", j.child.link),
                Some("each link the child of at most one joint (a tree)"),
            ));
        }
    }
    Ok(())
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

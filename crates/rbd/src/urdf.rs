//! URDF in: links, joints, inertials, limits and collision primitives, with errors that name the
//! file, the line, and the link or joint at fault. Visual and mesh elements are never read, so
//! `package://` paths and missing mesh files do not matter.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use roxmltree::{Document, Node};

use crate::error::{Location, ModelError};
use crate::joint::JointKind;
use crate::model::{Model, ModelBuilder};
use crate::spatial::{Inertia, Se3};
pub use crate::urdf_types::*;

struct UrdfLink {
    name: String,
    line: u32,
    inertia: Inertia,
}

struct UrdfJoint {
    name: String,
    line: u32,
    kind: String,
    origin: Se3,
    parent: String,
    child: String,
    axis: Vector3<f64>,
    lower: Option<f64>,
    upper: Option<f64>,
    effort: Option<f64>,
    velocity: Option<f64>,
    mimic: Option<MimicJoint>,
}

impl Model {
    /// Reads a URDF file.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        options: &UrdfOptions,
    ) -> Result<Model, ModelError> {
        Ok(read_urdf_file(path, options)?.model)
    }
    /// Reads URDF text (`file` names it in errors).
    pub fn from_urdf_str(
        text: &str,
        file: impl AsRef<Path>,
        options: &UrdfOptions,
    ) -> Result<Model, ModelError> {
        Ok(parse_urdf(text, file.as_ref(), options)?.model)
    }
}

/// Reads a URDF file with its collision primitives.
pub fn read_urdf_file(
    path: impl AsRef<Path>,
    options: &UrdfOptions,
) -> Result<UrdfModel, ModelError> {
    read_urdf_file_with(path, options, &UrdfChecks::default())
}

/// Reads a URDF file with its collision primitives, with the given inertia and mimic policies.
pub fn read_urdf_file_with(
    path: impl AsRef<Path>,
    options: &UrdfOptions,
    checks: &UrdfChecks,
) -> Result<UrdfModel, ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|cause| ModelError::Io {
        file: path.into(),
        cause,
    })?;
    parse_urdf_with(&text, path, options, checks)
}

/// Parses URDF text (`file` names it in errors).
pub fn parse_urdf(text: &str, file: &Path, options: &UrdfOptions) -> Result<UrdfModel, ModelError> {
    parse_urdf_with(text, file, options, &UrdfChecks::default())
}

/// Parses URDF text (`file` names it in errors), with the given inertia and mimic policies.
///
/// Every number is checked finite and in range ([`URDF_MAX_LENGTH`], [`URDF_MAX_MASS`], ...);
/// the links must form one tree reachable from a single root, with no joint from a link to
/// itself.
pub fn parse_urdf_with(
    text: &str,
    file: &Path,
    options: &UrdfOptions,
    checks: &UrdfChecks,
) -> Result<UrdfModel, ModelError> {
    let file: PathBuf = file.into();
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        ModelError::Xml {
            at: Location {
                file: file.clone(),
                line: Some(p.row),
            },
            message: e.to_string(),
        }
    })?;
    let ctx = Ctx {
        file: &file,
        checks,
        line_starts: std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect(),
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(ctx.err(
            robot,
            format!(
                "root element is <{}>, expected <robot>",
                robot.tag_name().name()
            ),
        ));
    }
    let name = robot.attribute("name").unwrap_or("robot").to_string();

    let mut links = Vec::new();
    let mut joints = Vec::new();
    let mut collisions = Vec::new();
    let mut inertia_repairs = Vec::new();
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => {
                let (link, repair) = ctx.parse_link(node)?;
                inertia_repairs.extend(repair);
                for c in node.children().filter(|n| n.has_tag_name("collision")) {
                    if let Some(col) = ctx.parse_collision(c, &link.name)? {
                        collisions.push(col);
                    }
                }
                links.push(link);
            }
            "joint" => joints.push(ctx.parse_joint(node)?),
            _ => {}
        }
    }
    let at = |line: u32| Location {
        file: file.clone(),
        line: Some(line),
    };

    // Topology: one tree.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::Topology {
                at: at(l.line),
                what: format!("link '{}' is defined twice", l.name),
            });
        }
    }
    if links.is_empty() {
        return Err(ModelError::Topology {
            at: Location {
                file: file.clone(),
                line: None,
            },
            what: "no <link>".into(),
        });
    }
    let mut seen_joint: HashMap<&str, u32> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        if seen_joint.insert(j.name.as_str(), j.line).is_some() {
            return Err(ModelError::Topology {
                at: at(j.line),
                what: format!("joint '{}' is defined twice", j.name),
            });
        }
        if j.parent == j.child {
            return Err(ModelError::Topology {
                at: at(j.line),
                what: format!(
                    "joint '{}' connects link '{}' to itself (its parent and child are the same link)",
                    j.name, j.parent
                ),
            });
        }
        let p = *link_index
            .get(j.parent.as_str())
            .ok_or_else(|| ModelError::MissingLink {
                at: at(j.line),
                joint: j.name.clone(),
                role: "parent",
                link: j.parent.clone(),
            })?;
        let c = *link_index
            .get(j.child.as_str())
            .ok_or_else(|| ModelError::MissingLink {
                at: at(j.line),
                joint: j.name.clone(),
                role: "child",
                link: j.child.clone(),
            })?;
        if let Some(prev) = parent_joint[c] {
            return Err(ModelError::Topology {
                at: at(j.line),
                what: format!(
                    "link '{}' is the child of both joint '{}' and joint '{}' (a URDF is a tree)",
                    j.child, joints[prev].name, j.name
                ),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    if roots.is_empty() {
        // Walk up from the first link until a link repeats: that walk ends in a loop.
        let mut on_walk = vec![false; links.len()];
        let mut l = 0;
        while !on_walk[l] {
            on_walk[l] = true;
            match parent_joint[l] {
                Some(j) => l = link_index[joints[j].parent.as_str()],
                None => break,
            }
        }
        let mut cycle = vec![links[l].name.as_str()];
        let mut k = l;
        while let Some(j) = parent_joint[k] {
            k = link_index[joints[j].parent.as_str()];
            if k == l || cycle.len() > links.len() {
                break;
            }
            cycle.push(links[k].name.as_str());
        }
        return Err(ModelError::Topology {
            at: Location {
                file: file.clone(),
                line: None,
            },
            what: format!(
                "every link has a parent joint: the joints form a loop (links {}), so there is no root link",
                cycle.join(" <- ")
            ),
        });
    }
    if roots.len() > 1 {
        let names: Vec<&str> = roots.iter().map(|&i| links[i].name.as_str()).collect();
        return Err(ModelError::Topology {
            at: Location {
                file: file.clone(),
                line: None,
            },
            what: format!(
                "several root links ({}): the links do not form one tree",
                names.join(", ")
            ),
        });
    }
    for locked in &options.locked_joints {
        if !joints.iter().any(|j| &j.name == locked) {
            return Err(ModelError::UnknownName {
                what: "joint",
                name: locked.clone(),
            });
        }
    }

    // Mimic joints: the leader must exist and not be the follower itself.
    let mut mimic_joints = Vec::new();
    for j in &joints {
        let Some(m) = &j.mimic else { continue };
        if m.leader == j.name {
            return Err(ModelError::Urdf {
                at: at(j.line),
                what: format!("joint '{}': <mimic> names the joint itself", j.name),
            });
        }
        if !joints.iter().any(|o| o.name == m.leader) {
            return Err(ModelError::Urdf {
                at: at(j.line),
                what: format!(
                    "joint '{}': <mimic joint=\"{}\"> names a joint that does not exist",
                    j.name, m.leader
                ),
            });
        }
        let moving = j.kind != "fixed" && !options.locked_joints.iter().any(|n| n == &j.name);
        if moving {
            mimic_joints.push((j.line, m.clone()));
        }
    }
    if checks.mimic == MimicPolicy::Refuse && !mimic_joints.is_empty() {
        let list: Vec<String> = mimic_joints.iter().map(|(_, m)| m.to_string()).collect();
        return Err(ModelError::Urdf {
            at: at(mimic_joints[0].0),
            what: format!(
                "<mimic> joints are not supported: {}; the model cannot make a joint follow another. \
                 Load them as independent joints (MimicPolicy::Independent, `--mimic independent`) \
                 and keep their q, v, a consistent yourself, or lock them",
                list.join("; ")
            ),
        });
    }
    let mimic_joints: Vec<MimicJoint> = mimic_joints.into_iter().map(|(_, m)| m).collect();

    // Build depth-first, children in file order.
    let root = roots[0];
    let mut b = ModelBuilder::new(&name, "universe");
    let root_body = match options.base {
        BaseKind::Fixed => {
            b.set_world_name(&links[root].name);
            b.add_inertia(0, &links[root].inertia)?;
            b.set_world_link_mass(links[root].inertia.mass);
            0
        }
        BaseKind::Free | BaseKind::Planar => {
            let kind = if options.base == BaseKind::Free {
                JointKind::Free
            } else {
                JointKind::Planar
            };
            let l = &links[root];
            b.add_body(0, "root_joint", kind, Se3::identity(), &l.name, l.inertia)
                .map_err(|e| rewrap(e, at(l.line)))?
        }
    };
    let mut reached = vec![false; links.len()];
    reached[root] = true;
    // Stack of (joint, body the parent link belongs to, parent link's pose in that body).
    let mut stack: Vec<(usize, usize, Se3)> = children[root]
        .iter()
        .rev()
        .map(|&j| (j, root_body, Se3::identity()))
        .collect();
    while let Some((ji, body, parent_in_body)) = stack.pop() {
        let j = &joints[ji];
        let c = link_index[j.child.as_str()];
        if reached[c] {
            return Err(ModelError::Topology {
                at: at(j.line),
                what: format!("joint '{}' closes a loop", j.name),
            });
        }
        reached[c] = true;
        let child = &links[c];
        let placement = parent_in_body.compose(&j.origin);
        let locked = options.locked_joints.iter().any(|n| n == &j.name);
        let (child_body, child_in_body) = match (j.kind.as_str(), locked) {
            ("fixed", _) | (_, true) => {
                b.add_inertia(body, &child.inertia.transformed(&placement))?;
                b.add_frame(&child.name, body, placement, child.inertia.mass)
                    .map_err(|e| rewrap(e, at(child.line)))?;
                (body, placement)
            }
            (kind, false) => {
                let jk = match kind {
                    "revolute" | "continuous" => JointKind::Revolute { axis: j.axis },
                    "prismatic" => JointKind::Prismatic { axis: j.axis },
                    "floating" => JointKind::Free,
                    other => {
                        return Err(ModelError::Urdf {
                            at: at(j.line),
                            what: format!(
                                "joint '{}': type '{other}' is not supported inside the tree (a planar base is chosen with the base option)",
                                j.name
                            ),
                        })
                    }
                };
                if matches!(jk, JointKind::Revolute { .. } | JointKind::Prismatic { .. }) {
                    let n = j.axis.norm();
                    if !n.is_finite() || n < 1e-12 {
                        return Err(ModelError::Axis {
                            at: at(j.line),
                            joint: j.name.clone(),
                            axis: [j.axis.x, j.axis.y, j.axis.z],
                        });
                    }
                }
                let id = b
                    .add_body(body, &j.name, jk, placement, &child.name, child.inertia)
                    .map_err(|e| rewrap(e, at(j.line)))?;
                b.set_parent_link(id, &j.parent);
                let continuous = kind == "continuous";
                b.set_limits(
                    id,
                    if continuous { None } else { j.lower },
                    if continuous { None } else { j.upper },
                    j.effort,
                    j.velocity,
                )
                .map_err(|e| rewrap(e, at(j.line)))?;
                (id, Se3::identity())
            }
        };
        for &cj in children[c].iter().rev() {
            stack.push((cj, child_body, child_in_body));
        }
    }
    let unreached: Vec<usize> = (0..links.len()).filter(|&i| !reached[i]).collect();
    if let Some(&first) = unreached.first() {
        let names: Vec<String> = unreached
            .iter()
            .map(|&i| format!("'{}'", links[i].name))
            .collect();
        let via: Vec<String> = unreached
            .iter()
            .filter_map(|&i| parent_joint[i].map(|j| format!("'{}'", joints[j].name)))
            .collect();
        return Err(ModelError::Topology {
            at: at(links[first].line),
            what: format!(
                "link{} {} cannot be reached from the root link '{}': joint{} {} connect{} them in a loop detached from the tree",
                if names.len() > 1 { "s" } else { "" },
                names.join(", "),
                links[root].name,
                if via.len() > 1 { "s" } else { "" },
                via.join(", "),
                if via.len() > 1 { "" } else { "s" },
            ),
        });
    }
    let link_masses = links
        .iter()
        .map(|l| (l.name.clone(), l.inertia.mass))
        .collect();
    Ok(UrdfModel {
        model: b.build()?,
        collisions,
        link_masses,
        inertia_repairs,
        mimic_joints,
    })
}

/// A range bound as a person writes it: `0`, `1e9`, `-1e6`.
fn bound(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-3 && x.abs() < 1e4) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn rewrap(e: ModelError, at: Location) -> ModelError {
    match e {
        ModelError::Builder(what) => ModelError::Urdf { at, what },
        other => other,
    }
}

struct Ctx<'a> {
    file: &'a Path,
    checks: &'a UrdfChecks,
    /// Byte offset of the start of every line.
    line_starts: Vec<usize>,
}

impl Ctx<'_> {
    /// The 1-based line of `node`, by binary search in the line starts (the document's own
    /// `text_pos_at` scans from the start, quadratic over a 5000-link file).
    fn line(&self, node: Node) -> u32 {
        let at = node.range().start;
        self.line_starts.partition_point(|&s| s <= at) as u32
    }
    fn loc(&self, node: Node) -> Location {
        Location {
            file: self.file.into(),
            line: Some(self.line(node)),
        }
    }
    fn err(&self, node: Node, what: String) -> ModelError {
        ModelError::Urdf {
            at: self.loc(node),
            what,
        }
    }
    fn attr<'n>(&self, node: Node<'n, '_>, name: &str, owner: &str) -> Result<&'n str, ModelError> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                format!(
                    "{owner}: <{}> has no '{name}' attribute",
                    node.tag_name().name()
                ),
            )
        })
    }
    /// The number in attribute `name` of `node`, if present: finite and within `[lo, hi]`.
    fn number_in(
        &self,
        node: Node,
        name: &str,
        owner: &str,
        (lo, hi): (f64, f64),
        unit: &str,
    ) -> Result<Option<f64>, ModelError> {
        let Some(s) = node.attribute(name) else {
            return Ok(None);
        };
        let tag = node.tag_name().name();
        let v: f64 = s.trim().parse().map_err(|_| {
            self.err(
                node,
                format!("{owner}: <{tag}> {name}=\"{s}\" is not a number"),
            )
        })?;
        if !v.is_finite() {
            return Err(self.err(
                node,
                format!("{owner}: <{tag}> {name}=\"{s}\" is not finite"),
            ));
        }
        if !(lo..=hi).contains(&v) {
            let why = if v < 0.0 && lo == 0.0 {
                "is negative"
            } else {
                "is out of range"
            };
            let range = if hi == f64::MAX {
                format!("{name} ≥ {}{unit}", bound(lo))
            } else {
                format!("{} ≤ {name} ≤ {}{unit}", bound(lo), bound(hi))
            };
            return Err(self.err(
                node,
                format!("{owner}: <{tag}> {name}=\"{s}\" {why}: expected {range}"),
            ));
        }
        Ok(Some(v))
    }
    /// The number in attribute `name` of `node`, if present: any finite value.
    fn number(&self, node: Node, name: &str, owner: &str) -> Result<Option<f64>, ModelError> {
        self.number_in(node, name, owner, (f64::MIN, f64::MAX), "")
    }
    fn triple(
        &self,
        node: Node,
        name: &str,
        owner: &str,
        default: [f64; 3],
        (max_abs, unit): (f64, &str),
    ) -> Result<[f64; 3], ModelError> {
        let Some(s) = node.attribute(name) else {
            return Ok(default);
        };
        let tag = node.tag_name().name();
        let parts: Vec<&str> = s.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.err(
                node,
                format!("{owner}: <{tag}> {name}=\"{s}\" must have three numbers"),
            ));
        }
        let mut out = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            let v: f64 = p.parse().map_err(|_| {
                self.err(
                    node,
                    format!("{owner}: <{tag}> {name}=\"{s}\": '{p}' is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(self.err(
                    node,
                    format!("{owner}: <{tag}> {name}=\"{s}\" is not finite"),
                ));
            }
            if v.abs() > max_abs {
                return Err(self.err(
                    node,
                    format!(
                        "{owner}: <{tag}> {name}=\"{s}\": {p} is out of range: expected |{name}| ≤ {max_abs:e}{unit}"
                    ),
                ));
            }
            out[k] = v;
        }
        Ok(out)
    }
    fn origin(&self, parent: Node, owner: &str) -> Result<Se3, ModelError> {
        match parent.children().find(|n| n.has_tag_name("origin")) {
            None => Ok(Se3::identity()),
            Some(o) => {
                let xyz = self.triple(o, "xyz", owner, [0.0; 3], (URDF_MAX_LENGTH, " m"))?;
                let rpy = self.triple(o, "rpy", owner, [0.0; 3], (URDF_MAX_ANGLE, " rad"))?;
                Ok(Se3::from_xyz_rpy(xyz, rpy))
            }
        }
    }
    fn parse_link(&self, node: Node) -> Result<(UrdfLink, Option<InertiaRepair>), ModelError> {
        let name = self.attr(node, "name", "link")?.to_string();
        let owner = format!("link '{name}'");
        let mut inertia = Inertia::zero();
        let mut repair = None;
        if let Some(inl) = node.children().find(|n| n.has_tag_name("inertial")) {
            let origin = self.origin(inl, &owner)?;
            let mass = match inl.children().find(|n| n.has_tag_name("mass")) {
                Some(m) => self
                    .number_in(m, "value", &owner, (0.0, URDF_MAX_MASS), " kg")?
                    .ok_or_else(|| self.err(m, format!("{owner}: <mass> has no value")))?,
                None => 0.0,
            };
            let rot = match inl.children().find(|n| n.has_tag_name("inertia")) {
                Some(i) => {
                    let g = |k: &str| {
                        self.number_in(
                            i,
                            k,
                            &owner,
                            (-URDF_MAX_INERTIA, URDF_MAX_INERTIA),
                            " kg·m²",
                        )
                        .map(|v| v.unwrap_or(0.0))
                    };
                    let (ixx, ixy, ixz, iyy, iyz, izz) = (
                        g("ixx")?,
                        g("ixy")?,
                        g("ixz")?,
                        g("iyy")?,
                        g("iyz")?,
                        g("izz")?,
                    );
                    Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
                }
                None => Matrix3::zeros(),
            };
            let mut rot = origin.rot * rot * origin.rot.transpose();
            if self.checks.inertia == InertiaPolicy::Repair {
                let (moments, _) = crate::model::principal_moments(&rot);
                if !crate::model::is_physically_consistent(&moments) {
                    let (fixed, before, after, axes) =
                        crate::model::repair_rotational_inertia(&rot);
                    rot = fixed;
                    repair = Some(InertiaRepair {
                        link: name.clone(),
                        before,
                        after,
                        axes,
                    });
                }
            }
            inertia = Inertia::new(mass, origin.trans, rot);
            crate::model::check_inertia(&inertia).map_err(|what| ModelError::Inertia {
                at: self.loc(inl),
                link: name.clone(),
                what: format!(
                    "{what}; correct its <inertia>, or load with inertia repair (`--inertia repair`, \
                     UrdfChecks {{ inertia: InertiaPolicy::Repair, .. }}), which replaces it with the \
                     nearest physically consistent inertia and reports the change"
                ),
            })?;
        }
        Ok((
            UrdfLink {
                name,
                line: self.line(node),
                inertia,
            },
            repair,
        ))
    }
    fn parse_collision(&self, node: Node, link: &str) -> Result<Option<Collision>, ModelError> {
        let owner = format!("link '{link}' collision");
        let origin = self.origin(node, &owner)?;
        let Some(geom) = node.children().find(|n| n.has_tag_name("geometry")) else {
            return Ok(None);
        };
        let Some(shape) = geom.children().find(|n| n.is_element()) else {
            return Ok(None);
        };
        let req = |k: &str| -> Result<f64, ModelError> {
            self.number_in(shape, k, &owner, (0.0, URDF_MAX_LENGTH), " m")?
                .ok_or_else(|| {
                    self.err(
                        shape,
                        format!("{owner}: <{}> has no '{k}'", shape.tag_name().name()),
                    )
                })
        };
        let s = match shape.tag_name().name() {
            "sphere" => Shape::Sphere {
                radius: req("radius")?,
            },
            "cylinder" => Shape::Cylinder {
                radius: req("radius")?,
                length: req("length")?,
            },
            "box" => {
                let size = self.triple(shape, "size", &owner, [0.0; 3], (URDF_MAX_LENGTH, " m"))?;
                if let Some(x) = size.iter().find(|x| **x < 0.0) {
                    return Err(self.err(
                        shape,
                        format!("{owner}: <box> size has a negative edge {x}: expected 0 ≤ size ≤ {URDF_MAX_LENGTH:e} m"),
                    ));
                }
                Shape::Box { size }
            }
            _ => Shape::Mesh,
        };
        Ok(Some(Collision {
            link: link.into(),
            origin,
            shape: s,
        }))
    }
    fn parse_joint(&self, node: Node) -> Result<UrdfJoint, ModelError> {
        let name = self.attr(node, "name", "joint")?.to_string();
        let owner = format!("joint '{name}'");
        let kind = self.attr(node, "type", &owner)?.to_string();
        if ![
            "revolute",
            "continuous",
            "prismatic",
            "fixed",
            "floating",
            "planar",
        ]
        .contains(&kind.as_str())
        {
            return Err(self.err(node, format!("{owner}: unknown type '{kind}'")));
        }
        let link_of = |tag: &str| -> Result<String, ModelError> {
            let n = node
                .children()
                .find(|n| n.has_tag_name(tag))
                .ok_or_else(|| self.err(node, format!("{owner}: no <{tag}> element")))?;
            Ok(self.attr(n, "link", &owner)?.to_string())
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let origin = self.origin(node, &owner)?;
        let axis = match node.children().find(|n| n.has_tag_name("axis")) {
            Some(a) => {
                Vector3::from(self.triple(a, "xyz", &owner, [1.0, 0.0, 0.0], (f64::MAX, ""))?)
            }
            None => Vector3::x(),
        };
        let (mut lower, mut upper, mut effort, mut velocity) = (None, None, None, None);
        if let Some(l) = node.children().find(|n| n.has_tag_name("limit")) {
            lower = self.number(l, "lower", &owner)?;
            upper = self.number(l, "upper", &owner)?;
            let unit = if kind == "prismatic" { " N" } else { " N·m" };
            effort = self.number_in(l, "effort", &owner, (0.0, f64::MAX), unit)?;
            let unit = if kind == "prismatic" {
                " m/s"
            } else {
                " rad/s"
            };
            velocity = self.number_in(l, "velocity", &owner, (0.0, f64::MAX), unit)?;
            if kind == "revolute" || kind == "prismatic" {
                lower = lower.or(Some(0.0));
                upper = upper.or(Some(0.0));
            }
            if let (Some(lo), Some(up)) = (lower, upper) {
                if lo > up {
                    return Err(self.err(
                        l,
                        format!("{owner}: lower limit {lo} is above upper limit {up}"),
                    ));
                }
            }
        } else if kind == "revolute" || kind == "prismatic" {
            return Err(self.err(
                node,
                format!("{owner}: a {kind} joint needs a <limit> element"),
            ));
        }
        let mimic = match node.children().find(|n| n.has_tag_name("mimic")) {
            None => None,
            Some(m) => {
                let leader = self.attr(m, "joint", &owner)?.to_string();
                let range = (-URDF_MAX_MIMIC, URDF_MAX_MIMIC);
                Some(MimicJoint {
                    joint: name.clone(),
                    leader,
                    multiplier: self
                        .number_in(m, "multiplier", &owner, range, "")?
                        .unwrap_or(1.0),
                    offset: self
                        .number_in(m, "offset", &owner, range, "")?
                        .unwrap_or(0.0),
                })
            }
        };
        Ok(UrdfJoint {
            name,
            line: self.line(node),
            kind,
            origin,
            parent,
            child,
            axis,
            lower,
            upper,
            effort,
            velocity,
            mimic,
        })
    }
}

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

/// How the root link of a URDF is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BaseKind {
    /// The root link is the world (a fixed-base arm).
    #[default]
    Fixed,
    /// A 6-DOF free joint named `root_joint` (a humanoid, a grasped object).
    Free,
    /// The wheel-equivalent 2-DOF joint of eq. 8, named `root_joint` (a two-wheeled base).
    Planar,
}

impl std::str::FromStr for BaseKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fixed" => Ok(BaseKind::Fixed),
            "free" | "floating" => Ok(BaseKind::Free),
            "planar" | "wheeled" => Ok(BaseKind::Planar),
            _ => Err(format!(
                "unknown base '{s}': expected fixed, planar or free"
            )),
        }
    }
}

/// Options for building a [`Model`] from a URDF.
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// How the root link is attached to the world.
    pub base: BaseKind,
    /// Joints to treat as fixed at their zero position (e.g. the wheels, whose motion the
    /// wheel-equivalent base joint stands for).
    pub locked_joints: Vec<String>,
}

/// A collision primitive of a link, kept for simulators (wheel radius, caster spheres).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere {
        /// Radius [m].
        radius: f64,
    },
    /// A cylinder along its local z axis.
    Cylinder {
        /// Radius [m].
        radius: f64,
        /// Length [m].
        length: f64,
    },
    /// A box centred on its frame.
    Box {
        /// Edge lengths [m].
        size: [f64; 3],
    },
    /// A mesh (never loaded).
    Mesh,
}

/// A link's collision element.
#[derive(Clone, Debug)]
pub struct Collision {
    /// The URDF link.
    pub link: String,
    /// The pose of the geometry in the link frame.
    pub origin: Se3,
    /// The geometry.
    pub shape: Shape,
}

/// A URDF's model and what else it says that the dynamics does not use.
#[derive(Clone, Debug)]
pub struct UrdfModel {
    /// The rigid-body model.
    pub model: Model,
    /// Collision primitives, by link.
    pub collisions: Vec<Collision>,
    /// Each URDF link's own mass, in file order.
    pub link_masses: Vec<(String, f64)>,
}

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
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|cause| ModelError::Io {
        file: path.into(),
        cause,
    })?;
    parse_urdf(&text, path, options)
}

/// Parses URDF text (`file` names it in errors).
pub fn parse_urdf(text: &str, file: &Path, options: &UrdfOptions) -> Result<UrdfModel, ModelError> {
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
        doc: &doc,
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
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => {
                let link = ctx.parse_link(node)?;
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
        return Err(ModelError::Topology {
            at: Location {
                file: file.clone(),
                line: None,
            },
            what: "every link has a parent joint: the joints form a loop".into(),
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
    let link_masses = links
        .iter()
        .map(|l| (l.name.clone(), l.inertia.mass))
        .collect();
    Ok(UrdfModel {
        model: b.build()?,
        collisions,
        link_masses,
    })
}

fn rewrap(e: ModelError, at: Location) -> ModelError {
    match e {
        ModelError::Builder(what) => ModelError::Urdf { at, what },
        other => other,
    }
}

struct Ctx<'a, 'input> {
    file: &'a Path,
    doc: &'a Document<'input>,
}

impl Ctx<'_, '_> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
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
    fn number(&self, node: Node, name: &str, owner: &str) -> Result<Option<f64>, ModelError> {
        match node.attribute(name) {
            None => Ok(None),
            Some(s) => {
                let v: f64 = s.trim().parse().map_err(|_| {
                    self.err(
                        node,
                        format!(
                            "{owner}: <{}> {name}=\"{s}\" is not a number",
                            node.tag_name().name()
                        ),
                    )
                })?;
                if !v.is_finite() {
                    return Err(self.err(
                        node,
                        format!(
                            "{owner}: <{}> {name}=\"{s}\" is not finite",
                            node.tag_name().name()
                        ),
                    ));
                }
                Ok(Some(v))
            }
        }
    }
    fn triple(
        &self,
        node: Node,
        name: &str,
        owner: &str,
        default: [f64; 3],
    ) -> Result<[f64; 3], ModelError> {
        let Some(s) = node.attribute(name) else {
            return Ok(default);
        };
        let parts: Vec<&str> = s.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.err(
                node,
                format!("{owner}: {name}=\"{s}\" must have three numbers"),
            ));
        }
        let mut out = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            let v: f64 = p.parse().map_err(|_| {
                self.err(
                    node,
                    format!("{owner}: {name}=\"{s}\": '{p}' is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(self.err(node, format!("{owner}: {name}=\"{s}\" is not finite")));
            }
            out[k] = v;
        }
        Ok(out)
    }
    fn origin(&self, parent: Node, owner: &str) -> Result<Se3, ModelError> {
        match parent.children().find(|n| n.has_tag_name("origin")) {
            None => Ok(Se3::identity()),
            Some(o) => {
                let xyz = self.triple(o, "xyz", owner, [0.0; 3])?;
                let rpy = self.triple(o, "rpy", owner, [0.0; 3])?;
                Ok(Se3::from_xyz_rpy(xyz, rpy))
            }
        }
    }
    fn parse_link(&self, node: Node) -> Result<UrdfLink, ModelError> {
        let name = self.attr(node, "name", "link")?.to_string();
        let owner = format!("link '{name}'");
        let mut inertia = Inertia::zero();
        if let Some(inl) = node.children().find(|n| n.has_tag_name("inertial")) {
            let origin = self.origin(inl, &owner)?;
            let mass = match inl.children().find(|n| n.has_tag_name("mass")) {
                Some(m) => self
                    .number(m, "value", &owner)?
                    .ok_or_else(|| self.err(m, format!("{owner}: <mass> has no value")))?,
                None => 0.0,
            };
            let rot = match inl.children().find(|n| n.has_tag_name("inertia")) {
                Some(i) => {
                    let g = |k: &str| self.number(i, k, &owner).map(|v| v.unwrap_or(0.0));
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
            inertia = Inertia::new(
                mass,
                origin.trans,
                origin.rot * rot * origin.rot.transpose(),
            );
            crate::model::check_inertia(&inertia).map_err(|what| ModelError::Inertia {
                at: self.loc(inl),
                link: name.clone(),
                what,
            })?;
        }
        Ok(UrdfLink {
            name,
            line: self.line(node),
            inertia,
        })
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
            self.number(shape, k, &owner)?.ok_or_else(|| {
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
            "box" => Shape::Box {
                size: self.triple(shape, "size", &owner, [0.0; 3])?,
            },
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
            Some(a) => Vector3::from(self.triple(a, "xyz", &owner, [1.0, 0.0, 0.0])?),
            None => Vector3::x(),
        };
        let (mut lower, mut upper, mut effort, mut velocity) = (None, None, None, None);
        if let Some(l) = node.children().find(|n| n.has_tag_name("limit")) {
            lower = self.number(l, "lower", &owner)?;
            upper = self.number(l, "upper", &owner)?;
            effort = self.number(l, "effort", &owner)?;
            velocity = self.number(l, "velocity", &owner)?;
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
        })
    }
}

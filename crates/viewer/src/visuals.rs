//! [`UrdfVisuals`]: what a URDF's `<visual>` elements draw. gid-rbd reads the dynamics and the
//! collision primitives and skips visuals, so they are read here (with roxmltree, as gid-rbd
//! does): boxes, cylinders, spheres, their origins and colours (inline `<material>` or one
//! defined at the robot level by name), and STL meshes (binary or ASCII) that can be found.
//! A mesh that cannot be found or read becomes its link's inertia box, drawn translucent, and a
//! note says so.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use gid_rbd::Se3;
use nalgebra::{Matrix3, Vector3};
use roxmltree::{Document, Node};

use crate::error::ViewerError;

/// The colour of a visual with no material [RGBA].
pub const DEFAULT_COLOR: [f64; 4] = [0.7, 0.7, 0.72, 1.0];

/// Most mesh triangles embedded in one page, all meshes together: beyond this a mesh falls back
/// to its inertia box, so that a replay stays a few megabytes.
pub const MAX_MESH_TRIANGLES: usize = 50_000;

/// A visual's geometry.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box centred on its frame, edge lengths [m].
    Box {
        /// Edge lengths [m].
        size: [f64; 3],
    },
    /// A cylinder along its local z axis.
    Cylinder {
        /// Radius [m].
        radius: f64,
        /// Length [m].
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius [m].
        radius: f64,
    },
    /// A triangle mesh, scaled, in the visual's frame: `triangles[k]` holds the 3 vertices
    /// (9 coordinates) of triangle `k`.
    Mesh {
        /// The file it came from.
        file: PathBuf,
        /// Triangles [m].
        triangles: Vec<[f32; 9]>,
    },
    /// The stand-in for a mesh that could not be drawn: the link's inertia box (the uniform
    /// box with the link's mass and principal moments), drawn translucent. Its pose is the
    /// inertia's principal frame.
    InertiaBox {
        /// Edge lengths [m].
        size: [f64; 3],
        /// Why the mesh is not drawn.
        reason: String,
    },
}

/// One `<visual>` element of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The URDF link it belongs to.
    pub link: String,
    /// The geometry's pose in the link frame.
    pub origin: Se3,
    /// What it draws.
    pub geometry: Geometry,
    /// RGBA colour in 0..1.
    pub color: [f64; 4],
}

/// Every visual of a URDF, in file order: one entry per `<visual>` element with a geometry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UrdfVisuals {
    /// The visuals.
    pub visuals: Vec<Visual>,
    /// What a reader of the page should know (meshes replaced by inertia boxes, and why).
    pub notes: Vec<String>,
}

impl UrdfVisuals {
    /// Reads the visuals of the URDF file at `path`; meshes are looked for relative to it.
    pub fn read(path: impl AsRef<Path>) -> Result<UrdfVisuals, ViewerError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|cause| ViewerError::Io {
            file: path.into(),
            cause,
        })?;
        UrdfVisuals::parse(&text, path)
    }

    /// Parses URDF text; `file` names it in errors, and meshes are looked for relative to its
    /// directory (a `package://NAME/rest` path in every ancestor directory, as `NAME/rest` and,
    /// in a directory called `NAME`, as `rest`).
    pub fn parse(text: &str, file: &Path) -> Result<UrdfVisuals, ViewerError> {
        let doc = Document::parse(text).map_err(|e| ViewerError::Visual {
            file: file.into(),
            line: e.pos().row,
            what: e.to_string(),
        })?;
        let p = Parser { file, doc: &doc };
        let robot = doc.root_element();
        let mut materials: HashMap<String, [f64; 4]> = HashMap::new();
        for m in robot.children().filter(|n| n.has_tag_name("material")) {
            if let (Some(name), Some(c)) = (m.attribute("name"), p.color(m)?) {
                materials.insert(name.into(), c);
            }
        }
        let mut out = UrdfVisuals::default();
        let mut mesh_triangles = 0usize;
        for link in robot.children().filter(|n| n.has_tag_name("link")) {
            let name = p.attr(link, "name")?;
            for v in link.children().filter(|n| n.has_tag_name("visual")) {
                let Some(geom) = v
                    .children()
                    .find(|n| n.has_tag_name("geometry"))
                    .and_then(|g| g.children().find(|n| n.is_element()))
                else {
                    continue;
                };
                let mut origin = p.origin(v)?;
                let color = match v.children().find(|n| n.has_tag_name("material")) {
                    None => DEFAULT_COLOR,
                    Some(m) => match p.color(m)? {
                        Some(c) => c,
                        None => m
                            .attribute("name")
                            .and_then(|n| materials.get(n))
                            .copied()
                            .unwrap_or(DEFAULT_COLOR),
                    },
                };
                let owner = format!("link '{name}' visual");
                let geometry = match geom.tag_name().name() {
                    "box" => Geometry::Box {
                        size: p.triple(geom, "size", &owner)?.unwrap_or([0.0; 3]),
                    },
                    "cylinder" => Geometry::Cylinder {
                        radius: p.number(geom, "radius", &owner)?,
                        length: p.number(geom, "length", &owner)?,
                    },
                    "sphere" => Geometry::Sphere {
                        radius: p.number(geom, "radius", &owner)?,
                    },
                    "mesh" => {
                        let scale = p.triple(geom, "scale", &owner)?.unwrap_or([1.0; 3]);
                        let filename = p.attr(geom, "filename")?;
                        match load_mesh(filename, file, scale, mesh_triangles) {
                            Ok((path, triangles)) => {
                                mesh_triangles += triangles.len();
                                Geometry::Mesh {
                                    file: path,
                                    triangles,
                                }
                            }
                            Err(reason) => {
                                let (pose, size) = p.inertia_box(link)?;
                                origin = pose;
                                out.notes.push(format!(
                                    "link '{name}': mesh '{filename}' drawn as its inertia box ({reason})"
                                ));
                                Geometry::InertiaBox { size, reason }
                            }
                        }
                    }
                    other => {
                        return Err(p.err(geom, format!("{owner}: unknown geometry <{other}>")))
                    }
                };
                out.visuals.push(Visual {
                    link: name.into(),
                    origin,
                    geometry,
                    color,
                });
            }
        }
        Ok(out)
    }
}

struct Parser<'a, 'input> {
    file: &'a Path,
    doc: &'a Document<'input>,
}

impl Parser<'_, '_> {
    fn err(&self, node: Node, what: String) -> ViewerError {
        ViewerError::Visual {
            file: self.file.into(),
            line: self.doc.text_pos_at(node.range().start).row,
            what,
        }
    }
    fn attr<'n>(&self, node: Node<'n, '_>, name: &str) -> Result<&'n str, ViewerError> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                format!("<{}> has no '{name}' attribute", node.tag_name().name()),
            )
        })
    }
    fn numbers(
        &self,
        node: Node,
        name: &str,
        owner: &str,
    ) -> Result<Option<Vec<f64>>, ViewerError> {
        let Some(s) = node.attribute(name) else {
            return Ok(None);
        };
        s.split_whitespace()
            .map(|p| match p.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(self.err(
                    node,
                    format!("{owner}: {name}=\"{s}\": '{p}' is not a finite number"),
                )),
            })
            .collect::<Result<Vec<f64>, _>>()
            .map(Some)
    }
    fn number(&self, node: Node, name: &str, owner: &str) -> Result<f64, ViewerError> {
        match self.numbers(node, name, owner)?.as_deref() {
            Some([v]) => Ok(*v),
            _ => Err(self.err(
                node,
                format!(
                    "{owner}: <{}> needs one number '{name}'",
                    node.tag_name().name()
                ),
            )),
        }
    }
    fn triple(&self, node: Node, name: &str, owner: &str) -> Result<Option<[f64; 3]>, ViewerError> {
        match self.numbers(node, name, owner)? {
            None => Ok(None),
            Some(v) if v.len() == 3 => Ok(Some([v[0], v[1], v[2]])),
            Some(_) => Err(self.err(node, format!("{owner}: {name} must have three numbers"))),
        }
    }
    fn origin(&self, parent: Node) -> Result<Se3, ViewerError> {
        match parent.children().find(|n| n.has_tag_name("origin")) {
            None => Ok(Se3::identity()),
            Some(o) => Ok(Se3::from_xyz_rpy(
                self.triple(o, "xyz", "origin")?.unwrap_or([0.0; 3]),
                self.triple(o, "rpy", "origin")?.unwrap_or([0.0; 3]),
            )),
        }
    }
    fn color(&self, material: Node) -> Result<Option<[f64; 4]>, ViewerError> {
        let Some(c) = material.children().find(|n| n.has_tag_name("color")) else {
            return Ok(None);
        };
        match self.numbers(c, "rgba", "material")?.as_deref() {
            Some([r, g, b, a]) => Ok(Some([*r, *g, *b, *a].map(|x| x.clamp(0.0, 1.0)))),
            _ => Err(self.err(c, "material: <color rgba> needs four numbers".into())),
        }
    }
    /// The link's inertia box: its pose (the principal frame at the centre of mass) in the link
    /// frame and its edges, from `I_k = m (a_j² + a_l²) / 12`. A massless link gets a 2 cm cube.
    fn inertia_box(&self, link: Node) -> Result<(Se3, [f64; 3]), ViewerError> {
        let small = (Se3::identity(), [0.02; 3]);
        let Some(inl) = link.children().find(|n| n.has_tag_name("inertial")) else {
            return Ok(small);
        };
        let origin = self.origin(inl)?;
        let mass = match inl.children().find(|n| n.has_tag_name("mass")) {
            Some(m) => self.number(m, "value", "inertial")?,
            None => 0.0,
        };
        let Some(i) = inl.children().find(|n| n.has_tag_name("inertia")) else {
            return Ok((origin, small.1));
        };
        if mass <= 0.0 {
            return Ok((origin, small.1));
        }
        let g = |k: &str| -> Result<f64, ViewerError> {
            Ok(match i.attribute(k) {
                None => 0.0,
                Some(_) => self.number(i, k, "inertia")?,
            })
        };
        let (ixx, ixy, ixz, iyy, iyz, izz) = (
            g("ixx")?,
            g("ixy")?,
            g("ixz")?,
            g("iyy")?,
            g("iyz")?,
            g("izz")?,
        );
        let inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let eig = inertia.symmetric_eigen();
        let mut axes = eig.eigenvectors;
        if axes.determinant() < 0.0 {
            axes.set_column(2, &(-axes.column(2)));
        }
        let e = eig.eigenvalues;
        let edge = |k: usize| {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            (6.0 * (e[a] + e[b] - e[k]) / mass)
                .max(0.0)
                .sqrt()
                .max(0.01)
        };
        let pose = origin.compose(&Se3::new(axes, Vector3::zeros()));
        Ok((pose, [edge(0), edge(1), edge(2)]))
    }
}

/// Finds and reads an STL mesh, scaled; `Err` says why it is not drawn.
fn load_mesh(
    filename: &str,
    urdf: &Path,
    scale: [f64; 3],
    already: usize,
) -> Result<(PathBuf, Vec<[f32; 9]>), String> {
    let path = find_mesh(filename, urdf).ok_or_else(|| "file not found".to_string())?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext != "stl" {
        return Err(format!("only STL meshes are read, not .{ext}"));
    }
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut triangles = parse_stl(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    if already + triangles.len() > MAX_MESH_TRIANGLES {
        return Err(format!(
            "{} triangles would pass the page's budget of {MAX_MESH_TRIANGLES}",
            triangles.len()
        ));
    }
    for t in &mut triangles {
        for (k, x) in t.iter_mut().enumerate() {
            *x = (*x as f64 * scale[k % 3]) as f32;
        }
    }
    Ok((path, triangles))
}

fn find_mesh(filename: &str, urdf: &Path) -> Option<PathBuf> {
    let dir = urdf.parent().unwrap_or(Path::new("."));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, tail) = rest.split_once('/')?;
        for a in dir.ancestors() {
            let mut candidates = vec![a.join(pkg).join(tail)];
            if a.file_name().and_then(|n| n.to_str()) == Some(pkg) {
                candidates.push(a.join(tail));
            }
            if let Some(p) = candidates.into_iter().find(|p| p.is_file()) {
                return Some(p);
            }
        }
        return None;
    }
    let p = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
    let p = if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    };
    p.is_file().then_some(p)
}

/// Reads a binary or ASCII STL into triangles.
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<[f32; 9]>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let mut out = Vec::with_capacity(n);
            for k in 0..n {
                let rec = &bytes[84 + 50 * k..84 + 50 * k + 50];
                let mut t = [0f32; 9];
                for (j, x) in t.iter_mut().enumerate() {
                    let o = 12 + 4 * j;
                    *x = f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
                }
                if t.iter().any(|x| !x.is_finite()) {
                    return Err(format!("triangle {k} has a non-finite vertex"));
                }
                out.push(t);
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (size does not match its count) nor ASCII".to_string()
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err("neither a binary STL nor an ASCII one (no 'solid')".into());
    }
    let mut verts: Vec<f32> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        if w.next() == Some("vertex") {
            for _ in 0..3 {
                let v: f32 = w
                    .next()
                    .and_then(|s| s.parse().ok())
                    .filter(|x: &f32| x.is_finite())
                    .ok_or_else(|| format!("line {}: a vertex needs three numbers", ln + 1))?;
                verts.push(v);
            }
        }
    }
    if !verts.len().is_multiple_of(9) {
        return Err("vertex count is not a multiple of three".into());
    }
    Ok(verts
        .chunks_exact(9)
        .map(|c| {
            let mut t = [0f32; 9];
            t.copy_from_slice(c);
            t
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_and_binary_stl_read_the_same_triangle() {
        let ascii = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let a = parse_stl(ascii).expect("ascii");
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        for x in [0f32, 0., 1., 0., 0., 0., 1., 0., 0., 0., 1., 0.] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        bin.extend_from_slice(&[0, 0]);
        let b = parse_stl(&bin).expect("binary");
        assert_eq!(a, vec![[0., 0., 0., 1., 0., 0., 0., 1., 0.]]);
        assert_eq!(a, b);
    }

    #[test]
    fn materials_by_name_inline_and_default() {
        let urdf = r#"<robot name="r">
          <material name="red"><color rgba="1 0 0 1"/></material>
          <link name="a">
            <visual><geometry><box size="1 2 3"/></geometry><material name="red"/></visual>
            <visual><origin xyz="0 0 1"/><geometry><cylinder radius="0.1" length="0.5"/></geometry>
              <material name="x"><color rgba="0 0 1 0.5"/></material></visual>
            <visual><geometry><sphere radius="0.2"/></geometry></visual>
          </link></robot>"#;
        let v = UrdfVisuals::parse(urdf, Path::new("r.urdf")).expect("parse");
        assert_eq!(v.visuals.len(), 3);
        assert_eq!(v.visuals[0].color, [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(
            v.visuals[0].geometry,
            Geometry::Box {
                size: [1.0, 2.0, 3.0]
            }
        );
        assert_eq!(v.visuals[1].color, [0.0, 0.0, 1.0, 0.5]);
        assert_eq!(v.visuals[1].origin.trans, Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(v.visuals[2].color, DEFAULT_COLOR);
        assert!(v.notes.is_empty());
    }

    #[test]
    fn a_missing_mesh_becomes_the_inertia_box_with_a_note() {
        // A uniform 0.1 x 0.2 x 0.3 box of 6 kg: I = m (b² + c²) / 12 about each axis.
        let (m, a, b, c) = (6.0, 0.1, 0.2, 0.3);
        let i = |p: f64, q: f64| m * (p * p + q * q) / 12.0;
        let urdf = format!(
            r#"<robot name="r"><link name="a">
              <inertial><origin xyz="0 0 0.5"/><mass value="{m}"/>
                <inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial>
              <visual><geometry><mesh filename="package://nowhere/a.dae"/></geometry></visual>
            </link></robot>"#,
            i(b, c),
            i(a, c),
            i(a, b)
        );
        let v = UrdfVisuals::parse(&urdf, Path::new("/nonexistent/r.urdf")).expect("parse");
        let Geometry::InertiaBox { size, .. } = &v.visuals[0].geometry else {
            panic!("expected the inertia box, got {:?}", v.visuals[0].geometry);
        };
        let mut s = *size;
        s.sort_by(f64::total_cmp);
        // The edges √(6 (I_b + I_c − I_a) / m) of the inertia written from them, through the
        // URDF's decimal text and the principal axes of a diagonal tensor: a few roundings on
        // O(0.1) m (measured 6e-17); 1e-12.
        for (got, want) in s.iter().zip([a, b, c]) {
            assert!((got - want).abs() < 1e-12, "edges {size:?}");
        }
        // The inertial origin's z as written: exact up to parsing.
        assert!((v.visuals[0].origin.trans.z - 0.5).abs() < 1e-12);
        assert_eq!(v.notes.len(), 1);
        assert!(v.notes[0].contains("inertia box"), "{}", v.notes[0]);
    }

    #[test]
    fn an_stl_mesh_next_to_the_urdf_is_read_and_scaled() {
        let dir = std::env::temp_dir().join(format!("gid-viewer-stl-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("meshes")).expect("mkdir");
        std::fs::write(
            dir.join("meshes/t.stl"),
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
        )
        .expect("write");
        let urdf = r#"<robot name="r"><link name="a"><visual><geometry>
            <mesh filename="meshes/t.stl" scale="2 3 4"/></geometry></visual></link></robot>"#;
        let v = UrdfVisuals::parse(urdf, &dir.join("r.urdf")).expect("parse");
        let Geometry::Mesh { triangles, .. } = &v.visuals[0].geometry else {
            panic!("expected a mesh, got {:?}", v.visuals[0].geometry);
        };
        assert_eq!(triangles, &vec![[0., 0., 0., 2., 0., 0., 0., 3., 0.]]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! Triangle meshes: OBJ (with MTL colours and diffuse textures, via tobj),
//! PLY (ASCII or binary, via ply-rs-bw) and Mitsuba's `serialized` (zlib,
//! via flate2), placed in the world by a scale,
//! rotate, translate transform. Loading checks what a renderer must not
//! trust: non-finite vertices and out-of-range indices are errors naming the
//! file; zero-area triangles are dropped and counted.

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::error::{Error, Result};

/// A mesh in world space, ready to flatten (or in object space, shared by
/// the instances of an [`InstancedMesh`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The file it came from (for messages).
    pub source: PathBuf,
    pub positions: Vec<Vec3>,
    /// Vertex normals when the mesh is smooth, else empty: unit (or zero),
    /// but for a baked instance's (see [`Instance::bake`]); stored as unit
    /// directions, and the device normalises after interpolating.
    pub normals: Vec<Vec3>,
    /// Texture coordinates per vertex when any triangle is textured, else empty.
    pub uvs: Vec<Vec2>,
    pub triangles: Vec<[u32; 3]>,
    /// Scene material index of each triangle.
    pub materials: Vec<u32>,
}

/// A mesh file that several `[[mesh]]` entries place: read and stored once,
/// in object space, and drawn at each placement (instancing: one bottom-level
/// BVH, its triangles and shading records shared by every instance; see
/// src/flatten.rs).
#[derive(Clone, Debug, PartialEq)]
pub struct InstancedMesh {
    pub mesh: Mesh,
    pub instances: Vec<Instance>,
}

/// One placement of an [`InstancedMesh`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Object to world (world relative to [`crate::scene::Scene::origin`]).
    pub to_world: Mat4,
    /// The scene material of all its triangles, or `None`: each triangle's
    /// own (its MTL material).
    pub material: Option<u32>,
}

impl Instance {
    /// The mesh placed by this instance, in world space: positions through
    /// `to_world`, normals through its inverse transpose (their lengths go
    /// when they are stored, as octahedral directions: the device then
    /// interpolates unit world-space normals where it interpolates an
    /// instance's unit object-space ones and transforms the sum, a
    /// difference of the second order within a triangle), materials
    /// overridden.
    pub fn bake(&self, mesh: &Mesh) -> Mesh {
        let normal = Mat3::from_mat4(self.to_world).inverse().transpose();
        Mesh {
            source: mesh.source.clone(),
            positions: mesh
                .positions
                .iter()
                .map(|&p| self.to_world.transform_point3(p))
                .collect(),
            normals: mesh.normals.iter().map(|&n| normal * n).collect(),
            uvs: mesh.uvs.clone(),
            triangles: mesh.triangles.clone(),
            materials: match self.material {
                Some(m) => vec![m; mesh.materials.len()],
                None => mesh.materials.clone(),
            },
        }
    }
}

/// How a `[[mesh]]` table places and shades its file.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    pub translate: Vec3,
    pub scale: Vec3,
    /// Degrees about x, then y, then z.
    pub rotate: Vec3,
    pub smooth: bool,
    /// A whole object-to-world matrix instead of the three above.
    pub matrix: Option<Mat4>,
    /// Reverse every triangle's winding (its front side).
    pub flip: bool,
}

impl Placement {
    /// No transform, flat shading.
    pub fn identity() -> Placement {
        Placement {
            translate: Vec3::ZERO,
            scale: Vec3::ONE,
            rotate: Vec3::ZERO,
            smooth: false,
            matrix: None,
            flip: false,
        }
    }

    /// Object-to-world: scale, then rotate about x, y, z, then translate
    /// (or the matrix given).
    pub fn matrix(&self) -> Mat4 {
        if let Some(m) = self.matrix {
            return m;
        }
        let r = self.rotate * (std::f32::consts::PI / 180.0);
        Mat4::from_translation(self.translate)
            * Mat4::from_rotation_z(r.z)
            * Mat4::from_rotation_y(r.y)
            * Mat4::from_rotation_x(r.x)
            * Mat4::from_scale(self.scale)
    }
}

/// A material found in an OBJ's MTL library: a diffuse colour, maybe a
/// texture file (path resolved against the OBJ's folder) and an emission
/// (`Ke`, radiance).
#[derive(Clone, Debug, PartialEq)]
pub struct MtlMaterial {
    pub name: String,
    pub diffuse: Vec3,
    pub texture: Option<PathBuf>,
    pub emission: Option<Vec3>,
}

/// A mesh file as read, in object space, before placement.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: index into `library`, or `None`.
    pub slots: Vec<Option<usize>>,
    pub library: Vec<MtlMaterial>,
    /// Why the OBJ's MTL library could not be read, if it could not: an
    /// error only when the scene does not give the mesh a material.
    pub library_error: Option<String>,
}

fn parse_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// The shapes a `[[mesh]]` may name instead of a file: Mitsuba 3's
/// `rectangle` (x, y in [-1, 1] at z = 0, facing +z), `cube` ([-1, 1]³,
/// facing out), `disk` (radius 1 at z = 0, facing +z; 256 segments, whose
/// area falls short of the circle's by 1e-4) and `cylinder` (radius 1 about
/// the z axis from z = 0 to 1, open, facing out; 256 segments whose corners
/// carry the exact radial normals, so smooth shading is the cylinder's and
/// its silhouette within 8e-5 of the radius), with their uvs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Rectangle,
    Cube,
    Disk,
    Cylinder,
}

impl Shape {
    /// Segments of the round shapes (the disk and the cylinder).
    pub const SEGMENTS: u32 = 256;

    /// Its triangles, counter-clockwise seen from the side they face.
    pub fn mesh(self) -> RawMesh {
        let mut m = RawMesh::default();
        let quad = |m: &mut RawMesh, corners: [Vec3; 4], normal: Vec3| {
            let base = m.positions.len() as u32;
            m.positions.extend(corners);
            m.normals.extend([normal; 4]);
            m.uvs.extend([
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ]);
            m.triangles.push([base, base + 1, base + 2]);
            m.triangles.push([base, base + 2, base + 3]);
        };
        match self {
            Shape::Rectangle => quad(
                &mut m,
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| Vec3::new(x, y, 0.0)),
                Vec3::Z,
            ),
            Shape::Cube => {
                for axis in 0..3 {
                    for sign in [-1.0f32, 1.0] {
                        // (u, v, axis) right-handed: counter-clockwise about
                        // +axis; reversed on the -axis face.
                        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                        let mut corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(a, b)| {
                            let mut p = Vec3::ZERO;
                            p[axis] = sign;
                            p[u] = a;
                            p[v] = b;
                            p
                        });
                        if sign < 0.0 {
                            corners.reverse();
                        }
                        let mut n = Vec3::ZERO;
                        n[axis] = sign;
                        quad(&mut m, corners, n);
                    }
                }
            }
            Shape::Disk => {
                m.positions.push(Vec3::ZERO);
                m.uvs.push(Vec2::new(0.0, 0.0));
                let n = Self::SEGMENTS;
                for i in 0..n {
                    let phi = 2.0 * std::f32::consts::PI * i as f32 / n as f32;
                    m.positions.push(Vec3::new(phi.cos(), phi.sin(), 0.0));
                    // Mitsuba's disk uvs: (r, φ/2π).
                    m.uvs.push(Vec2::new(1.0, i as f32 / n as f32));
                }
                m.normals = vec![Vec3::Z; m.positions.len()];
                for i in 0..n {
                    m.triangles.push([0, 1 + i, 1 + (i + 1) % n]);
                }
            }
            Shape::Cylinder => {
                // Rings at z = 0 and 1, the seam's column twice (u = 0 and
                // 1); Mitsuba's uvs: (φ/2π, z).
                let n = Self::SEGMENTS;
                for i in 0..=n {
                    let phi = 2.0 * std::f32::consts::PI * (i % n) as f32 / n as f32;
                    let radial = Vec3::new(phi.cos(), phi.sin(), 0.0);
                    for z in [0.0, 1.0] {
                        m.positions.push(radial + Vec3::new(0.0, 0.0, z));
                        m.normals.push(radial);
                        m.uvs.push(Vec2::new(i as f32 / n as f32, z));
                    }
                }
                for i in 0..n {
                    let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
                    m.triangles.push([b0, b1, t1]);
                    m.triangles.push([b0, t1, t0]);
                }
            }
        }
        m.slots = vec![None; m.triangles.len()];
        m
    }
}

/// Fails unless `path` is a regular file small enough to load (see
/// [`crate::limits::check_file`]), with the OS's reason when it cannot be
/// opened (missing, permission, ...).
pub fn check_readable(path: &Path) -> Result<()> {
    if !path.is_file() {
        return Err(match std::fs::File::open(path) {
            Err(source) => Error::Read {
                path: path.to_owned(),
                source,
            },
            Ok(_) => parse_error(path, "not a regular file"),
        });
    }
    crate::limits::check_file(path)
}

/// Reads an OBJ, PLY or (its first shape) serialized file, chosen by
/// extension.
pub fn read(path: &Path) -> Result<RawMesh> {
    check_readable(path)?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let raw = match ext.as_deref() {
        Some("obj") => read_obj(path)?,
        Some("ply") => read_ply(path)?,
        Some("serialized") => parse_serialized(path, 0)?,
        _ => return Err(parse_error(path, "mesh files must be .obj, .ply or .serialized")),
    };
    check(path, &raw)?;
    Ok(raw)
}

/// Mitsuba's `serialized` format's marker (the first two bytes of each
/// shape, little-endian) and the flags of its shapes.
const SERIALIZED_MARKER: u16 = 0x041C;
const SERIALIZED_NORMALS: u32 = 0x0001;
const SERIALIZED_UVS: u32 = 0x0002;
const SERIALIZED_COLOURS: u32 = 0x0008;
const SERIALIZED_FACE_NORMALS: u32 = 0x0010;
const SERIALIZED_DOUBLE: u32 = 0x2000;

/// Reads shape `index` of a Mitsuba `serialized` file (Mitsuba 0.5-3's
/// binary meshes): shapes one after another, each a marker 0x041C and a
/// version (3 or 4, little-endian u16s) then a zlib stream of flags, (v4)
/// a NUL-ended name, u64 vertex and triangle counts, the positions, then
/// by its flags normals, uvs and colours (f32, or f64 with 0x2000), then
/// u32 corner indices; at the end of the file each shape's offset (u64 in
/// v4, u32 in v3) and a u32 count. Vertex colours are skipped; a shape
/// flagged for face normals drops its vertex normals, as Mitsuba does.
pub fn read_serialized(path: &Path, index: u32) -> Result<RawMesh> {
    check_readable(path)?;
    let raw = parse_serialized(path, index)?;
    check(path, &raw)?;
    Ok(raw)
}

/// [`read_serialized`]'s reading, without the checks every mesh passes.
fn parse_serialized(path: &Path, index: u32) -> Result<RawMesh> {
    use std::io::Read;
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    let bad = |what: String| parse_error(path, format!("invalid serialized mesh: {what}"));
    let u16_at = |at: usize| bytes.get(at..at + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let u32_at = |at: usize| bytes.get(at..at + 4).map(|b| u32::from_le_bytes(b.try_into().unwrap()));
    let u64_at = |at: usize| bytes.get(at..at + 8).map(|b| u64::from_le_bytes(b.try_into().unwrap()));
    if u16_at(0) != Some(SERIALIZED_MARKER) {
        return Err(bad("it does not start with Mitsuba's marker 0x041C".into()));
    }
    let version = u16_at(2).unwrap_or(0);
    if version != 3 && version != 4 {
        return Err(bad(format!("version {version} (3 and 4 are read)")));
    }
    // The shape's offset, from the table at the end of the file.
    let count = bytes.len().checked_sub(4).and_then(u32_at).unwrap_or(0);
    if index >= count {
        return Err(bad(format!("shape_index {index}, but the file holds {count} shape(s)")));
    }
    let entry = if version == 4 { 8 } else { 4 };
    let offset = (bytes.len() as u64)
        .checked_sub(4 + entry as u64 * u64::from(count - index))
        .and_then(|at| {
            let at = at as usize;
            if version == 4 {
                u64_at(at)
            } else {
                u32_at(at).map(u64::from)
            }
        })
        .ok_or_else(|| bad("its table of shapes is cut short".into()))?;
    let start = usize::try_from(offset).ok().filter(|&o| o + 4 <= bytes.len());
    let Some(start) = start.filter(|&o| u16_at(o) == Some(SERIALIZED_MARKER) && u16_at(o + 2) == Some(version)) else {
        return Err(bad(format!(
            "shape {index} does not start where the table says ({offset})"
        )));
    };
    let mut z = flate2::read::ZlibDecoder::new(&bytes[start + 4..]);
    // Exactly n bytes of the stream, or an error naming what was cut short.
    let mut take = |n: u64, what: &str| -> Result<Vec<u8>> {
        let mut out = Vec::new();
        (&mut z)
            .take(n)
            .read_to_end(&mut out)
            .map_err(|e| bad(format!("shape {index}: {what}: {e}")))?;
        if out.len() as u64 != n {
            return Err(bad(format!("shape {index}: {what} cut short")));
        }
        Ok(out)
    };
    let flags = u32::from_le_bytes(take(4, "flags")?.try_into().unwrap());
    if version == 4 {
        // The name, to its NUL.
        let mut name_len = 0;
        while take(1, "name")?[0] != 0 {
            name_len += 1;
            if name_len > 1 << 16 {
                return Err(bad(format!("shape {index}: a name past 64 KiB")));
            }
        }
    }
    let counts = take(16, "counts")?;
    let vertices = u64::from_le_bytes(counts[..8].try_into().unwrap());
    let triangles = u64::from_le_bytes(counts[8..].try_into().unwrap());
    if vertices > u64::from(u32::MAX) || triangles > u64::from(u32::MAX) / 3 {
        return Err(bad(format!(
            "shape {index}: {vertices} vertices, {triangles} triangles (too many)"
        )));
    }
    let real = if flags & SERIALIZED_DOUBLE != 0 { 8 } else { 4 };
    let per_vertex = 3
        + 3 * u64::from(flags & SERIALIZED_NORMALS != 0)
        + 2 * u64::from(flags & SERIALIZED_UVS != 0)
        + 3 * u64::from(flags & SERIALIZED_COLOURS != 0);
    crate::limits::check_unpacked(path, vertices * per_vertex * real + triangles * 12)?;
    let mut reals = |per_vertex: u64, what: &str| -> Result<Vec<f32>> {
        let raw = take(vertices * per_vertex * real, what)?;
        Ok(if real == 8 {
            raw.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()) as f32)
                .collect()
        } else {
            raw.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        })
    };
    let positions = reals(3, "positions")?;
    let mut raw = RawMesh {
        positions: positions.chunks_exact(3).map(Vec3::from_slice).collect(),
        ..Default::default()
    };
    if flags & SERIALIZED_NORMALS != 0 {
        let normals = reals(3, "normals")?;
        if flags & SERIALIZED_FACE_NORMALS == 0 {
            raw.normals = normals.chunks_exact(3).map(Vec3::from_slice).collect();
        }
    }
    if flags & SERIALIZED_UVS != 0 {
        raw.uvs = reals(2, "uvs")?.chunks_exact(2).map(Vec2::from_slice).collect();
    }
    if flags & SERIALIZED_COLOURS != 0 {
        reals(3, "colours")?;
    }
    let corners = take(triangles * 12, "triangles")?;
    let corners: Vec<u32> = corners
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    raw.triangles = corners.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    raw.slots = vec![None; raw.triangles.len()];
    Ok(raw)
}

fn read_obj(path: &Path) -> Result<RawMesh> {
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let file = std::fs::File::open(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    // What is wrong with the MTL file, in words (tobj's errors carry none).
    let mtl_problem = std::cell::RefCell::new(None);
    let (models, materials) = tobj::load_obj_buf(&mut std::io::BufReader::new(file), &options, |mtl| {
        let mtl_path = dir.join(mtl);
        let text = std::fs::read_to_string(&mtl_path).map_err(|e| {
            *mtl_problem.borrow_mut() = Some(format!("{}: {e}", mtl_path.display()));
            tobj::LoadError::OpenFileFailed
        })?;
        // tobj 4.0.5 panics on a colour of fewer than three numbers: refuse
        // it here, naming the line.
        for (n, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
                if words.count() < 3 {
                    *mtl_problem.borrow_mut() = Some(format!(
                        "{} line {}: {key} needs three numbers",
                        mtl_path.display(),
                        n + 1
                    ));
                    return Err(tobj::LoadError::MaterialParseError);
                }
            }
        }
        tobj::load_mtl_buf(&mut text.as_bytes())
    })
    .map_err(|e| parse_error(path, format!("invalid OBJ: {e}")))?;
    let mut library_error = None;
    let library = match materials {
        Ok(ms) => ms
            .into_iter()
            .map(|m| MtlMaterial {
                diffuse: Vec3::from(m.diffuse.unwrap_or([0.8; 3])),
                emission: m.emissive.map(Vec3::from),
                texture: m.diffuse_texture.filter(|t| !t.is_empty()).map(|t| dir.join(t)),
                name: m.name,
            })
            .collect(),
        Err(e) => {
            let why = mtl_problem.borrow_mut().take().unwrap_or_else(|| e.to_string());
            library_error = Some(format!("its MTL material library (mtllib) could not be loaded: {why}"));
            Vec::new()
        }
    };
    let mut raw = RawMesh {
        library,
        library_error,
        ..Default::default()
    };
    let any_normals = models.iter().any(|m| !m.mesh.normals.is_empty());
    let any_uvs = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    for model in &models {
        let m = &model.mesh;
        let base = raw.positions.len() as u32;
        let count = m.positions.len() / 3;
        raw.positions
            .extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        // Keep normals and uvs per vertex only if every vertex has them.
        if any_normals {
            if m.normals.len() == m.positions.len() {
                raw.normals
                    .extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
            } else {
                raw.normals.extend(std::iter::repeat_n(Vec3::ZERO, count));
            }
        }
        if any_uvs {
            if m.texcoords.len() / 2 == count {
                raw.uvs
                    .extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
            } else {
                raw.uvs.extend(std::iter::repeat_n(Vec2::ZERO, count));
            }
        }
        for t in m.indices.chunks_exact(3) {
            raw.triangles.push([base + t[0], base + t[1], base + t[2]]);
            raw.slots.push(m.material_id);
        }
    }
    Ok(raw)
}

/// A PLY vertex: position, and normal/uv when the file has them.
#[derive(Default)]
struct PlyVertex {
    p: [f64; 3],
    n: Option<[f64; 3]>,
    uv: Option<[f64; 2]>,
}

impl PlyVertex {
    fn set(&mut self, name: &str, v: f64) -> ply_rs_bw::ply::PropertyAccessResult {
        use ply_rs_bw::ply::PropertyAccessResult::{Ignored, Set};
        match name {
            "x" => self.p[0] = v,
            "y" => self.p[1] = v,
            "z" => self.p[2] = v,
            "nx" => self.n.get_or_insert([0.0; 3])[0] = v,
            "ny" => self.n.get_or_insert([0.0; 3])[1] = v,
            "nz" => self.n.get_or_insert([0.0; 3])[2] = v,
            "u" | "s" | "texture_u" => self.uv.get_or_insert([0.0; 2])[0] = v,
            "v" | "t" | "texture_v" => self.uv.get_or_insert([0.0; 2])[1] = v,
            _ => return Ignored,
        }
        Set
    }
}

impl ply_rs_bw::ply::PropertyAccess for PlyVertex {
    fn new() -> Self {
        Self::default()
    }
    fn set_float(&mut self, name: &str, v: f32) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, f64::from(v))
    }
    fn set_double(&mut self, name: &str, v: f64) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v)
    }
}

/// A PLY face: a polygon's vertex indices (negative ones are kept to fail).
#[derive(Default)]
struct PlyFace {
    indices: Vec<i64>,
}

impl PlyFace {
    fn set(&mut self, name: &str, v: Vec<i64>) -> ply_rs_bw::ply::PropertyAccessResult {
        if name == "vertex_indices" || name == "vertex_index" {
            self.indices = v;
            ply_rs_bw::ply::PropertyAccessResult::Set
        } else {
            ply_rs_bw::ply::PropertyAccessResult::Ignored
        }
    }
}

impl ply_rs_bw::ply::PropertyAccess for PlyFace {
    fn new() -> Self {
        Self::default()
    }
    fn set_list_int(&mut self, name: &str, v: Vec<i32>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v.into_iter().map(i64::from).collect())
    }
    fn set_list_uint(&mut self, name: &str, v: Vec<u32>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v.into_iter().map(i64::from).collect())
    }
    fn set_list_short(&mut self, name: &str, v: Vec<i16>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v.into_iter().map(i64::from).collect())
    }
    fn set_list_ushort(&mut self, name: &str, v: Vec<u16>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v.into_iter().map(i64::from).collect())
    }
    fn set_list_uchar(&mut self, name: &str, v: Vec<u8>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.set(name, v.into_iter().map(i64::from).collect())
    }
}

fn read_ply(path: &Path) -> Result<RawMesh> {
    let file = std::fs::File::open(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    let mut reader = ply_rs_bw::parser::Reader::new(std::io::BufReader::new(file));
    let vertex_parser = ply_rs_bw::parser::Parser::<PlyVertex>::new();
    let header = vertex_parser
        .read_header(&mut reader)
        .map_err(|e| parse_error(path, format!("invalid PLY: {e}")))?;
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    // Elements come in header order; read each with its own parser.
    for (name, element) in &header.elements {
        match name.as_str() {
            "vertex" => {
                vertices = vertex_parser
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| parse_error(path, format!("invalid PLY: {e}")))?
            }
            "face" => {
                faces = ply_rs_bw::parser::Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| parse_error(path, format!("invalid PLY: {e}")))?
            }
            _ => {
                ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| parse_error(path, format!("invalid PLY: {e}")))?;
            }
        }
    }
    let mut raw = RawMesh {
        positions: vertices.iter().map(|v| Vec3::from(v.p.map(|c| c as f32))).collect(),
        ..Default::default()
    };
    if vertices.iter().all(|v| v.n.is_some()) && !vertices.is_empty() {
        raw.normals = vertices
            .iter()
            .map(|v| Vec3::from(v.n.unwrap().map(|c| c as f32)))
            .collect();
    }
    if vertices.iter().all(|v| v.uv.is_some()) && !vertices.is_empty() {
        raw.uvs = vertices
            .iter()
            .map(|v| Vec2::from(v.uv.unwrap().map(|c| c as f32)))
            .collect();
    }
    let n = vertices.len() as i64;
    for (f, face) in faces.iter().enumerate() {
        if let Some(&i) = face.indices.iter().find(|&&i| i < 0 || i >= n) {
            return Err(parse_error(
                path,
                format!("face {f}: vertex index {i} out of range (0..{n})"),
            ));
        }
        // Polygons become triangle fans.
        for k in 1..face.indices.len().saturating_sub(1) {
            let [a, b, c] = [face.indices[0], face.indices[k], face.indices[k + 1]].map(|i| i as u32);
            raw.triangles.push([a, b, c]);
            raw.slots.push(None);
        }
    }
    Ok(raw)
}

/// Rejects what a renderer must not trust: non-finite data, bad indices.
/// The checks every mesh passes (finite values, indices in range, at
/// least one triangle), for loaders outside this module.
pub fn check_raw(path: &Path, raw: &RawMesh) -> Result<()> {
    check(path, raw)
}

fn check(path: &Path, raw: &RawMesh) -> Result<()> {
    if let Some(i) = raw.positions.iter().position(|p| !p.is_finite()) {
        return Err(parse_error(
            path,
            format!(
                "vertex {} has a non-finite position {:?}",
                i + 1,
                raw.positions[i].to_array()
            ),
        ));
    }
    if let Some(i) = raw.normals.iter().position(|n| !n.is_finite()) {
        return Err(parse_error(path, format!("vertex {} has a non-finite normal", i + 1)));
    }
    if let Some(i) = raw.uvs.iter().position(|t| !t.is_finite()) {
        return Err(parse_error(
            path,
            format!("vertex {} has non-finite texture coordinates", i + 1),
        ));
    }
    let n = raw.positions.len() as u32;
    if let Some(t) = raw.triangles.iter().position(|t| t.iter().any(|&i| i >= n)) {
        return Err(parse_error(
            path,
            format!("triangle {} refers to a vertex beyond the {n} given", t + 1),
        ));
    }
    if raw.triangles.is_empty() {
        return Err(parse_error(path, "the mesh has no triangles"));
    }
    Ok(())
}

/// Places a raw mesh in the world. `material_of_slot` maps each triangle's
/// MTL slot (or `None`) to a scene material. Zero-area triangles (in world
/// space) are dropped; their count is returned for a warning.
pub fn place(
    source: &Path,
    raw: &RawMesh,
    placement: &Placement,
    material_of_slot: impl Fn(Option<usize>) -> u32,
    keep_uvs: bool,
) -> Result<(Mesh, usize)> {
    let m = placement.matrix();
    let positions: Vec<Vec3> = raw.positions.iter().map(|&p| m.transform_point3(p)).collect();
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(parse_error(
            source,
            format!("vertex {} overflows f32 once placed in the scene", i + 1),
        ));
    }
    let mut triangles = Vec::with_capacity(raw.triangles.len());
    let mut materials = Vec::with_capacity(raw.triangles.len());
    let mut dropped = 0;
    for (t, slot) in raw.triangles.iter().zip(&raw.slots) {
        let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
        if (b - a).cross(c - a).length_squared() == 0.0 {
            dropped += 1;
            continue;
        }
        triangles.push(if placement.flip { [t[0], t[2], t[1]] } else { *t });
        materials.push(material_of_slot(*slot));
    }
    if triangles.is_empty() {
        return Err(parse_error(
            source,
            format!("all {} triangles have zero area", raw.triangles.len()),
        ));
    }
    let normals = if placement.smooth {
        smooth_normals(&raw.normals, &positions, &triangles, Mat3::from_mat4(m))
    } else {
        Vec::new()
    };
    let uvs = if keep_uvs && !raw.uvs.is_empty() {
        raw.uvs.clone()
    } else if keep_uvs {
        vec![Vec2::ZERO; positions.len()]
    } else {
        Vec::new()
    };
    Ok((
        Mesh {
            source: source.to_owned(),
            positions,
            normals,
            uvs,
            triangles,
            materials,
        },
        dropped,
    ))
}

/// Vertex normals for Phong-style smoothing: the file's own (transformed by
/// the inverse transpose), or else unit face normals weighted by the angle
/// of the face's corner at the vertex (Thürmer & Wüthrich, "Computing
/// Vertex Normals from Polygonal Facets", JGT 3(1), 1998: how a polygon is
/// split into triangles does not change the normal, as area weighting
/// would; Mitsuba 3 computes the same), summed over every vertex at the
/// same position (so seams of split vertices vanish).
fn smooth_normals(file_normals: &[Vec3], positions: &[Vec3], triangles: &[[u32; 3]], linear: Mat3) -> Vec<Vec3> {
    if !file_normals.is_empty() {
        let inv_t = linear.inverse().transpose();
        let mut out: Vec<Vec3> = file_normals.iter().map(|&n| (inv_t * n).normalize_or_zero()).collect();
        // Vertices the file gave no normal: fall back to computed ones.
        if out.contains(&Vec3::ZERO) {
            let computed = smooth_normals(&[], positions, triangles, linear);
            for (n, c) in out.iter_mut().zip(computed) {
                if *n == Vec3::ZERO {
                    *n = c;
                }
            }
        }
        return out;
    }
    // Vertices with the same position bits form one group, found by sorting
    // (in parallel) rather than hashing every corner (the 871k dragon's
    // whole start-up 2.70 -> 2.15 s, BENCHMARKS.md). Each group's sum takes
    // its triangles in file order, as a map keyed by position would.
    use rayon::prelude::*;
    let key = |i: u32| positions[i as usize].to_array().map(f32::to_bits);
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.par_sort_unstable_by_key(|&i| key(i));
    let mut group = vec![0u32; positions.len()];
    let mut groups = 0u32;
    for (k, &i) in order.iter().enumerate() {
        if k > 0 && key(i) != key(order[k - 1]) {
            groups += 1;
        }
        group[i as usize] = groups;
    }
    // Each corner's weighted normal (in parallel: three arctangents a
    // triangle), then the sums in file order.
    let weighted: Vec<[Vec3; 3]> = triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            let cross = (p[1] - p[0]).cross(p[2] - p[0]);
            let twice_area = cross.length();
            if !(twice_area > 0.0 && twice_area.is_finite()) {
                return [Vec3::ZERO; 3];
            }
            let n = cross / twice_area;
            // The corner's angle from its two edges: atan2(|e1 × e2|, e1 · e2),
            // accurate at any angle (acos of the normalised dot is not near 0
            // and π); |e1 × e2| is twice the area at every corner.
            [0, 1, 2].map(|k| {
                let e1 = p[(k + 1) % 3] - p[k];
                let e2 = p[(k + 2) % 3] - p[k];
                n * twice_area.atan2(e1.dot(e2))
            })
        })
        .collect();
    let mut sums = vec![Vec3::ZERO; positions.len().min(groups as usize + 1)];
    for (t, w) in triangles.iter().zip(&weighted) {
        for (i, n) in t.iter().zip(w) {
            sums[group[*i as usize] as usize] += *n;
        }
    }
    group
        .par_iter()
        .map(|&g| sums[g as usize].normalize_or_zero())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::smooth_normals;
    use glam::{Mat3, Vec3};

    /// Computed normals weld vertices at the same position (split vertices
    /// of a seam get one normal), weigh faces by their corner's angle, and
    /// leave a vertex no triangle uses with a zero normal.
    #[test]
    fn computed_normals_weld_equal_positions_and_weigh_by_angle() {
        // Two faces meeting along the x axis: one in z = 0 (normal +z,
        // corners of 90° at the origin and 45° at (2, 0, 0)), one in y = 0
        // (normal +y, 90° at the origin and atan(1/4) at (2, 0, 0)); the
        // shared edge's vertices are duplicated (0, 1 and 3, 4). Vertex 6
        // is unused.
        let p = [
            Vec3::ZERO,
            Vec3::X * 2.0,
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::ZERO,
            Vec3::X * 2.0,
            Vec3::new(0.0, 0.0, 0.5),
            Vec3::splat(9.0),
        ];
        let t = [[0, 1, 2], [3, 5, 4]];
        let n = smooth_normals(&[], &p, &t, Mat3::IDENTITY);
        let origin = Vec3::new(0.0, 1.0, 1.0).normalize();
        let far = (Vec3::Z * std::f32::consts::FRAC_PI_4 + Vec3::Y * 0.25f32.atan()).normalize();
        for (i, want) in [(0, origin), (3, origin), (1, far), (4, far)] {
            assert!((n[i] - want).length() < 1e-6, "vertex {i}: {:?}, want {want:?}", n[i]);
        }
        assert!((n[2] - Vec3::Z).length() < 1e-6);
        assert!((n[5] - Vec3::Y).length() < 1e-6);
        assert_eq!(n[6], Vec3::ZERO);
    }

    /// The property angle weighting is chosen for: a polygon's
    /// triangulation does not move the normals. A unit cube's eight
    /// corners, each face split along one or the other diagonal: every
    /// corner's normal points along its diagonal from the centre (area
    /// weighting gives a corner that two triangles of a face meet at twice
    /// that face's weight of a corner one triangle covers, and tilts it).
    #[test]
    fn computed_normals_do_not_depend_on_the_triangulation() {
        let corner = |i: u32| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
        let p: Vec<Vec3> = (0..8).map(corner).collect();
        // Faces as corner loops, wound outward.
        let faces = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        for split in 0..64u32 {
            let mut t = Vec::new();
            for (f, [a, b, c, d]) in faces.iter().enumerate() {
                if split >> f & 1 == 0 {
                    t.extend([[*a, *b, *c], [*a, *c, *d]]);
                } else {
                    t.extend([[*a, *b, *d], [*b, *c, *d]]);
                }
            }
            let n = smooth_normals(&[], &p, &t, Mat3::IDENTITY);
            for (i, n) in n.iter().enumerate() {
                let want = (p[i] - Vec3::splat(0.5)).normalize();
                assert!((*n - want).length() < 1e-6, "split {split:06b}, corner {i}: {n:?}");
            }
        }
    }
}

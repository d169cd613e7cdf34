//! glTF 2.0 scenes (`.gltf` with its buffers, `.glb`): `caustica render
//! model.glb` and `caustica convert`. As with Mitsuba XML, the file is
//! translated into caustica's TOML: each triangle primitive placed by its
//! node becomes a `[[mesh]]` naming the file and the primitive
//! (`gltf_primitive = [mesh, primitive]`, read by [`Opened::primitive`]) with
//! the node's world matrix, so nodes sharing a mesh share its file reading
//! and, when large enough, its storage (instancing).
//!
//! Mapping (README "glTF scenes"): metallic-roughness materials to the
//! nearest caustica BSDF (metallic: a conductor tinted by the base colour;
//! `KHR_materials_transmission`: glass of `KHR_materials_ior`'s index;
//! otherwise plastic, the diffuse base colour under a 1.5 coat), GGX alpha
//! = roughness²; emissive × `KHR_materials_emissive_strength`; base-colour
//! textures (embedded or files, `albedo = "file.glb#imageN"`); `KHR_lights_punctual` point, spot and directional lights;
//! the first camera, or one framing the scene.

use std::path::Path;

use glam::{DMat4, DVec3, Mat4, Vec2, Vec3};
use toml::{Table, Value};

use super::mesh::RawMesh;
use crate::error::{Error, Result};

fn parse_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// The file parsed and validated (its buffers not read).
fn parse(path: &Path) -> Result<gltf::Gltf> {
    super::mesh::check_readable(path)?;
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    let invalid = |e: &dyn std::fmt::Display| parse_error(path, format!("not a valid glTF 2.0 file: {e}"));
    // gltf-json 1.4's validation indexes the accessors a primitive names
    // without a bounds check (a fuzzed file made it panic): check those
    // indices first, on the file parsed without validation.
    {
        let raw = gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| invalid(&e))?;
        let json = raw.document.as_json();
        let accessors = json.accessors.len();
        for (m, mesh) in json.meshes.iter().enumerate() {
            for (k, p) in mesh.primitives.iter().enumerate() {
                let out_of_range = p.attributes.values().any(|i| i.value() >= accessors)
                    || p.indices.as_ref().is_some_and(|i| i.value() >= accessors);
                if out_of_range {
                    return Err(invalid(&format!(
                        "mesh {m} primitive {k} names an accessor past the {accessors} given"
                    )));
                }
            }
        }
    }
    gltf::Gltf::from_slice(&bytes).map_err(|e| invalid(&e))
}

/// The file parsed, with its buffers.
fn open(path: &Path) -> Result<(gltf::Document, Vec<gltf::buffer::Data>)> {
    let g = parse(path)?;
    let buffers = gltf::import_buffers(&g.document, path.parent(), g.blob.clone())
        .map_err(|e| parse_error(path, format!("its buffers cannot be read: {e}")))?;
    Ok((g.document, buffers))
}

/// The accessor types a triangle primitive must have before the gltf crate
/// reads it (it asserts or unwraps on others): POSITION a VEC3 of floats
/// with a 3-number min and max, NORMAL a VEC3 of floats, TEXCOORD_0 a VEC2
/// (float, or normalised u8/u16), indices scalars of u8/u16/u32. Returns
/// the POSITION bounds.
fn checked_bounds(path: &Path, at: &str, p: &gltf::Primitive) -> Result<([f32; 3], [f32; 3])> {
    use gltf::accessor::{DataType, Dimensions};
    let bad = |what: &str| parse_error(path, format!("{at}: {what}"));
    let position = p.get(&gltf::Semantic::Positions).ok_or_else(|| bad("no POSITION"))?;
    if position.dimensions() != Dimensions::Vec3 || position.data_type() != DataType::F32 {
        return Err(bad("POSITION must be a VEC3 of floats"));
    }
    let three = |v: Option<gltf::json::Value>| -> Option<[f32; 3]> {
        let a = v?
            .as_array()?
            .iter()
            .map(|x| x.as_f64().map(|f| f as f32))
            .collect::<Option<Vec<f32>>>()?;
        <[f32; 3]>::try_from(a).ok().filter(|a| a.iter().all(|x| x.is_finite()))
    };
    let (min, max) = match (three(position.min()), three(position.max())) {
        (Some(min), Some(max)) => (min, max),
        _ => return Err(bad("POSITION needs a min and a max of three finite numbers")),
    };
    if let Some(n) = p.get(&gltf::Semantic::Normals) {
        if n.dimensions() != Dimensions::Vec3 || n.data_type() != DataType::F32 {
            return Err(bad("NORMAL must be a VEC3 of floats"));
        }
    }
    if let Some(t) = p.get(&gltf::Semantic::TexCoords(0)) {
        if t.dimensions() != Dimensions::Vec2 || !matches!(t.data_type(), DataType::F32 | DataType::U8 | DataType::U16)
        {
            return Err(bad("TEXCOORD_0 must be a VEC2 of floats or normalised u8/u16"));
        }
    }
    if let Some(i) = p.indices() {
        if i.dimensions() != Dimensions::Scalar
            || !matches!(i.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(bad("indices must be scalars of u8, u16 or u32"));
        }
    }
    Ok((min, max))
}

/// A glTF file parsed, with its buffers read: its primitives and images can
/// be read one by one without reading the file again.
pub struct Opened {
    path: std::path::PathBuf,
    doc: gltf::Document,
    buffers: Vec<gltf::buffer::Data>,
}

impl Opened {
    pub fn open(path: &Path) -> Result<Opened> {
        let (doc, buffers) = open(path)?;
        Ok(Opened {
            path: path.to_owned(),
            doc,
            buffers,
        })
    }

    /// One triangle primitive, in the mesh's own space: its positions,
    /// normals, texture coordinates (v flipped: glTF counts v from the
    /// top) and triangles.
    pub fn primitive(&self, mesh: u32, primitive: u32) -> Result<RawMesh> {
        let (path, doc, buffers) = (&self.path, &self.doc, &self.buffers);
        let m = doc
            .meshes()
            .nth(mesh as usize)
            .ok_or_else(|| parse_error(path, format!("no mesh {mesh}")))?;
        let p = m
            .primitives()
            .nth(primitive as usize)
            .ok_or_else(|| parse_error(path, format!("mesh {mesh} has no primitive {primitive}")))?;
        let at = format!("mesh {mesh} primitive {primitive}");
        if p.mode() != gltf::mesh::Mode::Triangles {
            return Err(parse_error(
                path,
                format!("{at}: mode {:?}: only triangles are read", p.mode()),
            ));
        }
        checked_bounds(path, &at, &p)?;
        let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| parse_error(path, format!("{at} has no positions")))?
            .map(Vec3::from)
            .collect();
        let normals: Vec<Vec3> = reader
            .read_normals()
            .map(|n| n.map(Vec3::from).collect())
            .unwrap_or_default();
        let uvs: Vec<Vec2> = reader
            .read_tex_coords(0)
            .map(|t| t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect())
            .unwrap_or_default();
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..positions.len() as u32).collect(),
        };
        if !indices.len().is_multiple_of(3) {
            return Err(parse_error(
                path,
                format!("{at}: {} indices, not whole triangles", indices.len()),
            ));
        }
        let triangles: Vec<[u32; 3]> = indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let raw = RawMesh {
            slots: vec![None; triangles.len()],
            normals: if normals.len() == positions.len() {
                normals
            } else {
                Vec::new()
            },
            uvs: if uvs.len() == positions.len() { uvs } else { Vec::new() },
            positions,
            triangles,
            ..Default::default()
        };
        super::mesh::check_raw(path, &raw)?;
        Ok(raw)
    }

    /// Image `index` (embedded in a buffer, a data URI or a file beside
    /// the glTF), decoded: width, height and RGBA8 texels.
    pub fn image(&self, index: usize) -> Result<(u32, u32, Vec<[u8; 4]>)> {
        let (path, doc, buffers) = (&self.path, &self.doc, &self.buffers);
        let image = doc
            .images()
            .nth(index)
            .ok_or_else(|| parse_error(path, format!("no image {index}")))?;
        let data = gltf::image::Data::from_source(image.source(), path.parent(), buffers)
            .map_err(|e| parse_error(path, format!("image {index} cannot be read: {e}")))?;
        use gltf::image::Format;
        let n = (data.width as usize) * (data.height as usize);
        let px = &data.pixels;
        let texels: Vec<[u8; 4]> = match data.format {
            Format::R8G8B8A8 => px.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
            Format::R8G8B8 => px.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
            Format::R8G8 => px.chunks_exact(2).map(|c| [c[0], c[0], c[0], c[1]]).collect(),
            Format::R8 => px.iter().map(|&c| [c, c, c, 255]).collect(),
            other => {
                return Err(parse_error(
                    path,
                    format!("image {index}: {other:?} texels are not read (8-bit images are)"),
                ))
            }
        };
        if texels.len() != n {
            return Err(parse_error(
                path,
                format!(
                    "image {index}: {} texels for {}x{}",
                    texels.len(),
                    data.width,
                    data.height
                ),
            ));
        }
        Ok((data.width, data.height, texels))
    }
}

/// Image `index` of a glTF file, opened for it alone ([`Opened::image`]).
pub fn read_image(path: &Path, index: usize) -> Result<(u32, u32, Vec<[u8; 4]>)> {
    Opened::open(path)?.image(index)
}

/// The glTF file last opened (by its canonical path), kept so that a file's
/// many primitives or images are one reading of it, not one each.
#[derive(Default)]
pub struct LastOpened(Option<(std::path::PathBuf, Opened)>);

impl LastOpened {
    /// `path` opened, or the one already open if it is the same file.
    pub fn get(&mut self, path: &Path) -> Result<&Opened> {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        if self.0.as_ref().is_none_or(|(k, _)| *k != key) {
            self.0 = Some((key, Opened::open(path)?));
        }
        Ok(&self.0.as_ref().expect("just opened").1)
    }
}

/// A glTF scene as caustica TOML, with what could not be carried over.
pub fn convert(path: &Path) -> Result<super::mitsuba::Converted> {
    // The structure only: each primitive's data is read by the loader
    // (Opened::primitive), which reports missing or short buffers.
    let doc = parse(path)?.document;
    let mut warnings = Vec::new();
    let file = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| parse_error(path, "the file has no scene"))?;
    // Every node with its world transform, depth first.
    let mut placed: Vec<(gltf::Node, DMat4)> = Vec::new();
    let mut stack: Vec<(gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        if placed.len() > 1_000_000 {
            return Err(parse_error(path, "over a million nodes (a cycle?)"));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        let world = parent * local;
        stack.extend(node.children().map(|c| (c, world)));
        placed.push((node, world));
    }
    placed.sort_by_key(|(n, _)| n.index());
    // Materials, by glTF index (and one default).
    let mut materials: Vec<Table> = Vec::new();
    let mut material_names = Vec::new();
    for (i, m) in doc.materials().enumerate() {
        let name = format!("{}#{i}", m.name().unwrap_or("material"));
        materials.push(material(path, &m, &name, &mut warnings));
        material_names.push(name);
    }
    // glTF's default material (metallic and roughness 1, white), for
    // primitives that name none.
    let default_material = "gltf-default".to_string();
    let mut uses_default = None;
    let mut meshes = Vec::new();
    let mut lights = Vec::new();
    let mut camera = None;
    let mut bounds = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for (node, world) in &placed {
        if let Some(mesh) = node.mesh() {
            for p in mesh.primitives() {
                if p.mode() != gltf::mesh::Mode::Triangles {
                    warnings.push(format!(
                        "{}: mesh {} primitive {}: mode {:?} is not triangles: skipped",
                        path.display(),
                        mesh.index(),
                        p.index(),
                        p.mode()
                    ));
                    continue;
                }
                let at = format!("mesh {} primitive {}", mesh.index(), p.index());
                let (lo, hi) = checked_bounds(path, &at, &p)?;
                for c in 0..8 {
                    let corner = DVec3::new(
                        f64::from(if c & 1 == 0 { lo[0] } else { hi[0] }),
                        f64::from(if c & 2 == 0 { lo[1] } else { hi[1] }),
                        f64::from(if c & 4 == 0 { lo[2] } else { hi[2] }),
                    );
                    let w = world.transform_point3(corner);
                    bounds = (bounds.0.min(w), bounds.1.max(w));
                }
                let material = match p.material().index() {
                    Some(i) => material_names[i].clone(),
                    None => {
                        uses_default
                            .get_or_insert_with(|| material(path, &p.material(), &default_material, &mut warnings));
                        default_material.clone()
                    }
                };
                let mut t = Table::new();
                t.insert("file".into(), Value::String(file.display().to_string()));
                t.insert(
                    "gltf_primitive".into(),
                    Value::Array(vec![
                        Value::Integer(mesh.index() as i64),
                        Value::Integer(p.index() as i64),
                    ]),
                );
                t.insert("material".into(), Value::String(material));
                t.insert("matrix".into(), matrix(*world));
                t.insert(
                    "smooth".into(),
                    Value::Boolean(p.get(&gltf::Semantic::Normals).is_some()),
                );
                // glTF: a node whose transform mirrors reverses the winding.
                if world.determinant() < 0.0 {
                    t.insert("flip_normals".into(), Value::Boolean(true));
                }
                meshes.push(Value::Table(t));
            }
        }
        if let Some(light) = node.light() {
            use gltf::khr_lights_punctual::Kind;
            let at = world.transform_point3(DVec3::ZERO);
            // Candela read as W/sr.
            let intensity = light.color().map(|c| f64::from(c) * f64::from(light.intensity()));
            let mut l = Table::new();
            l.insert("position".into(), vec3(at.to_array()));
            l.insert("intensity".into(), vec3(intensity));
            match light.kind() {
                Kind::Point => {
                    l.insert("type".into(), "point".into());
                    lights.push(Value::Table(l));
                }
                Kind::Spot {
                    inner_cone_angle,
                    outer_cone_angle,
                } => {
                    // Along the node's -z, glTF's falloff between the cones.
                    let axis = world.transform_vector3(DVec3::NEG_Z).normalize();
                    let outer = f64::from(outer_cone_angle).to_degrees().clamp(1e-3, 90.0);
                    let inner = f64::from(inner_cone_angle).to_degrees().clamp(1e-3, outer);
                    l.insert("type".into(), "spot".into());
                    l.insert("look_at".into(), vec3((at + axis).to_array()));
                    l.insert("cutoff".into(), Value::Float(outer));
                    l.insert("beam_width".into(), Value::Float(inner));
                    l.insert("falloff".into(), "cosine".into());
                    lights.push(Value::Table(l));
                }
                Kind::Directional => {
                    // Along the node's -z; lux read as W/m² (as candela
                    // are as W/sr), no position.
                    let mut d = Table::new();
                    d.insert("type".into(), "directional".into());
                    d.insert(
                        "direction".into(),
                        vec3(world.transform_vector3(DVec3::NEG_Z).to_array()),
                    );
                    d.insert("irradiance".into(), vec3(intensity));
                    lights.push(Value::Table(d));
                }
            }
        }
        if let Some(cam) = node.camera() {
            match cam.projection() {
                gltf::camera::Projection::Perspective(_) if camera.is_some() => warnings.push(format!(
                    "{}: camera {} (node {}): not used, the first perspective camera met is",
                    path.display(),
                    cam.index(),
                    node.index()
                )),
                gltf::camera::Projection::Perspective(p) => {
                    let origin = world.transform_point3(DVec3::ZERO);
                    let dir = world.transform_vector3(DVec3::NEG_Z).normalize();
                    let up = world.transform_vector3(DVec3::Y).normalize();
                    let mut c = Table::new();
                    c.insert("position".into(), vec3(origin.to_array()));
                    c.insert("look_at".into(), vec3((origin + dir).to_array()));
                    c.insert("up".into(), vec3(up.to_array()));
                    c.insert("vfov".into(), Value::Float(f64::from(p.yfov()).to_degrees()));
                    camera = Some((c, p.aspect_ratio()));
                }
                gltf::camera::Projection::Orthographic(_) => warnings.push(format!(
                    "{}: camera {}: orthographic cameras are not supported",
                    path.display(),
                    cam.index()
                )),
            }
        }
    }
    if meshes.is_empty() {
        return Err(parse_error(path, "the scene has no triangle meshes"));
    }
    let (camera, aspect) = camera.unwrap_or_else(|| {
        // None given: one looking down -z at the scene's bounds, framing
        // its bounding sphere in a 45° vertical field.
        let centre = 0.5 * (bounds.0 + bounds.1);
        let radius = 0.5 * (bounds.1 - bounds.0).length().max(1e-6);
        let distance = radius / (22.5f64.to_radians().sin()) * 1.05;
        let mut c = Table::new();
        c.insert("position".into(), vec3((centre + DVec3::Z * distance).to_array()));
        c.insert("look_at".into(), vec3(centre.to_array()));
        c.insert("vfov".into(), Value::Float(45.0));
        warnings.push(format!("{}: no camera: one framing the scene is used", path.display()));
        (c, None)
    });
    let mut doc_out = Table::new();
    doc_out.insert("camera".into(), Value::Table(camera));
    if let Some(a) = aspect.filter(|a| a.is_finite() && *a > 0.0) {
        let mut film = Table::new();
        let height: i64 = 512;
        film.insert(
            "width".into(),
            Value::Integer((f64::from(a) * height as f64).round().max(1.0) as i64),
        );
        film.insert("height".into(), Value::Integer(height));
        doc_out.insert("film".into(), Value::Table(film));
    }
    materials.extend(uses_default);
    doc_out.insert(
        "material".into(),
        Value::Array(materials.into_iter().map(Value::Table).collect()),
    );
    doc_out.insert("mesh".into(), Value::Array(meshes));
    if !lights.is_empty() {
        doc_out.insert("light".into(), Value::Array(lights));
    }
    let body =
        toml::to_string(&doc_out).map_err(|e| parse_error(path, format!("cannot write the converted scene: {e}")))?;
    Ok(super::mitsuba::Converted {
        toml: format!("# Converted by caustica from the glTF scene {}\n{body}", path.display()),
        warnings,
    })
}

/// The nearest caustica material to a glTF metallic-roughness one.
fn material(path: &Path, m: &gltf::Material, name: &str, warnings: &mut Vec<String>) -> Table {
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, _] = pbr.base_color_factor().map(f64::from);
    let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
    let alpha = roughness * roughness;
    let mut t = Table::new();
    t.insert("name".into(), Value::String(name.to_string()));
    let transmission = m.transmission().map_or(0.0, |t| t.transmission_factor());
    let ior = f64::from(m.ior().unwrap_or(1.5));
    if transmission > 0.5 {
        t.insert("type".into(), "glass".into());
        t.insert("ior".into(), Value::Float(ior));
        t.insert("albedo".into(), vec3([r, g, b]));
    } else if pbr.metallic_factor() > 0.5 {
        // F = 1 tinted by the base colour: glTF's metal F0.
        t.insert("type".into(), "conductor".into());
        t.insert("albedo".into(), vec3([r, g, b]));
    } else {
        t.insert("type".into(), "plastic".into());
        t.insert("ior".into(), Value::Float(ior));
        t.insert("albedo".into(), vec3([r, g, b]));
    }
    t.insert("alpha".into(), Value::Float(alpha));
    if let Some(info) = pbr.base_color_texture() {
        // The file's image `#imageN` (read by Opened::image), scaled by the
        // colour factor as glTF multiplies them.
        let file = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        let image = info.texture().source().index();
        t.insert(
            "albedo".into(),
            Value::String(format!("{}#image{image}", file.display())),
        );
        if info.tex_coord() != 0 {
            warnings.push(format!(
                "{}: material {name}: its base-colour texture uses TEXCOORD_{}: TEXCOORD_0 is used",
                path.display(),
                info.tex_coord()
            ));
        }
        if [r, g, b] != [1.0; 3] {
            t.insert("albedo_scale".into(), vec3([r, g, b]));
        }
    }
    let strength = f64::from(m.emissive_strength().unwrap_or(1.0));
    let e = m.emissive_factor().map(|c| f64::from(c) * strength);
    if e.iter().any(|&c| c > 0.0) {
        t.insert("emission".into(), vec3(e));
    }
    t
}

fn vec3(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn matrix(m: DMat4) -> Value {
    Value::Array(
        (0..4)
            .map(|r| Value::Array(m.row(r).to_array().iter().map(|&x| Value::Float(x)).collect()))
            .collect(),
    )
}

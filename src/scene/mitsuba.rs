//! Mitsuba 3 XML scenes: `caustica render scene.xml` and `caustica convert
//! scene.xml -o scene.toml`. The XML is translated into caustica's TOML
//! (so a converted scene renders what the XML renders, by construction) with
//! Mitsuba's conventions kept: its default values, its fov axes, point
//! lights given by intensity (W/sr), area lights one-sided, analytic shapes
//! (rectangle, cube, disk) facing the way their normals transform.
//!
//! Read: `sensor` (perspective, thinlens), `film` (hdrfilm, rfilter box or
//! gaussian), `sampler` (sample_count), `integrator` (path, max_depth),
//! shapes `obj`, `ply`, `serialized`, `sphere`, `rectangle`, `cube`, `disk`, `cylinder`,
//! `shapegroup` + `instance`; BSDFs `diffuse`, `conductor`,
//! `roughconductor`, `dielectric`, `roughdielectric`, `thindielectric`, `plastic`,
//! `roughplastic`, `twosided`, `principled` (approximately), `bitmap` reflectances; emitters `point`,
//! `spot`, `directional`, `area`, `envmap`, `constant`; `ref`, `default` with `$name`,
//! `include`.
//! Parameters caustica cannot honour are warnings naming the line; plugins
//! whose absence would change what the scene means are errors.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DMat4, DVec3, DVec4};
use toml::{Table, Value};

use crate::error::{Error, Result};

/// A Mitsuba scene as caustica TOML, with what could not be carried over.
#[derive(Clone, Debug, PartialEq)]
pub struct Converted {
    pub toml: String,
    pub warnings: Vec<String>,
}

/// Reads and translates a Mitsuba XML scene file.
pub fn convert(path: &Path) -> Result<Converted> {
    let texts = typed_arena::Arena::new();
    let docs = typed_arena::Arena::new();
    let mut c = Converter {
        texts: &texts,
        docs: &docs,
        path: path.to_owned(),
        defaults: HashMap::new(),
        ids: HashMap::new(),
        warnings: Vec::new(),
        materials: Vec::new(),
        spheres: Vec::new(),
        meshes: Vec::new(),
        lights: Vec::new(),
        environment: None,
        background: None,
        camera: None,
        film: Table::new(),
        render: Table::new(),
        sources: Vec::new(),
        upgrade: false,
    };
    let root = c.load(path, 0)?;
    c.scene(root)?;
    Ok(Converted {
        toml: c.finish()?,
        warnings: c.warnings,
    })
}

/// Indices of refraction by name, as Mitsuba's `int_ior` / `ext_ior` take
/// them (its table, at 589 nm).
const IORS: &[(&str, f64)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Conductors by Mitsuba's material names: the RGB complex index (eta, k)
/// Mitsuba 3.9's RGB variants compute from its spectral tables when they
/// load such a conductor (printed by benches/mitsuba/conductors.py). Where
/// Mitsuba clamps a channel's eta and k both to 0 (AlSb's red), eta is a
/// tiny positive value with the same reflectance, 1.
const CONDUCTORS: &[(&str, [f64; 3], [f64; 3])] = &[
    ("Ag", [0.155276, 0.116728, 0.138388], [4.82835, 3.12222, 2.1469]),
    ("Al", [1.6575, 0.880405, 0.521244], [9.22381, 6.2695, 4.837]),
    ("AlAs", [3.6053, 3.23294, 2.21632], [0.000679437, 0.0, 0.00751271]),
    ("AlAs_palik", [3.6053, 3.23294, 2.21632], [0.000679437, 0.0, 0.00751271]),
    ("AlSb", [1e-6, 4.13937, 4.66925], [0.0, 0.0940091, 1.30057]),
    ("AlSb_palik", [1e-6, 4.13937, 4.66925], [0.0, 0.0940091, 1.30057]),
    ("Au", [0.143036, 0.375307, 1.44205], [3.983, 2.38556, 1.60336]),
    ("Be", [4.18501, 3.18503, 2.78406], [3.83547, 3.01012, 2.86899]),
    ("Be_palik", [4.18501, 3.18503, 2.78406], [3.83547, 3.01012, 2.86899]),
    ("Cr", [4.36967, 2.91651, 1.6549], [5.20655, 4.23131, 3.7547]),
    ("CsI", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    ("CsI_palik", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    ("Cu", [0.201005, 0.92375, 1.10222], [3.91326, 2.45305, 2.14209]),
    ("Cu2O", [3.55177, 2.94987, 2.75188], [0.114207, 0.193897, 0.606134]),
    (
        "Cu2O_palik",
        [3.55177, 2.94987, 2.75188],
        [0.114207, 0.193897, 0.606134],
    ),
    ("CuO", [3.24754, 2.44781, 2.21022], [0.52109, 0.570031, 0.722179]),
    ("CuO_palik", [3.24754, 2.44781, 2.21022], [0.52109, 0.570031, 0.722179]),
    ("Cu_palik", [0.213229, 0.919715, 1.10241], [3.92187, 2.45733, 2.13658]),
    ("Hg", [2.39894, 1.44003, 0.90957], [6.32759, 4.37192, 3.42176]),
    ("HgTe", [4.77904, 3.2312, 2.6599], [1.63161, 1.58081, 1.72929]),
    ("HgTe_palik", [4.77904, 3.2312, 2.6599], [1.63161, 1.58081, 1.72929]),
    ("Hg_palik", [2.39894, 1.44003, 0.90957], [6.32759, 4.37192, 3.42176]),
    ("Ir", [3.0863, 2.08219, 1.61791], [5.59215, 4.06709, 3.26731]),
    ("Ir_palik", [3.0863, 2.08219, 1.61791], [5.59215, 4.06709, 3.26731]),
    ("K", [0.0640432, 0.0464098, 0.0381849], [2.1042, 1.34894, 0.913126]),
    (
        "K_palik",
        [0.0640432, 0.0464098, 0.0381849],
        [2.1042, 1.34894, 0.913126],
    ),
    ("Li", [0.265791, 0.195618, 0.220949], [3.54015, 2.31112, 1.66861]),
    ("Li_palik", [0.265791, 0.195618, 0.220949], [3.54015, 2.31112, 1.66861]),
    ("MgO", [2.08958, 1.65072, 1.59488], [4.3327e-12, 0.0, 2.49865e-11]),
    ("MgO_palik", [2.08958, 1.65072, 1.59488], [4.3327e-12, 0.0, 2.49865e-11]),
    ("Mo", [4.48397, 3.52513, 2.77631], [4.11144, 3.42083, 3.15061]),
    ("Mo_palik", [4.48397, 3.52513, 2.77631], [4.11144, 3.42083, 3.15061]),
    (
        "Na_palik",
        [0.0602694, 0.0561409, 0.0619884],
        [3.17927, 2.11249, 1.57904],
    ),
    ("Nb", [3.42007, 2.79009, 2.39563], [3.44139, 2.73767, 2.57975]),
    ("Nb_palik", [3.42007, 2.79009, 2.39563], [3.44139, 2.73767, 2.57975]),
    ("Ni_palik", [2.3673, 1.66337, 1.46708], [4.49881, 3.05015, 2.34544]),
    ("Rh", [2.58579, 1.86022, 1.55426], [6.78226, 4.70299, 3.97607]),
    ("Rh_palik", [2.58579, 1.86022, 1.55426], [6.78226, 4.70299, 3.97607]),
    ("Se", [4.05831, 2.84294, 2.82085], [0.75405, 0.638444, 0.521808]),
    ("Se-e", [5.72285, 4.16574, 4.08134], [0.871136, 1.10516, 1.56532]),
    ("Se-e_palik", [5.72285, 4.16574, 4.08134], [0.871136, 1.10516, 1.56532]),
    ("Se_palik", [4.05831, 2.84294, 2.82085], [0.75405, 0.638444, 0.521808]),
    ("SiC", [3.17234, 2.52597, 2.47937], [7.53766e-07, 0.0, 1.01925e-05]),
    (
        "SiC_palik",
        [3.17234, 2.52597, 2.47937],
        [7.53766e-07, 0.0, 1.01925e-05],
    ),
    ("SnTe", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    ("SnTe_palik", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    ("Ta", [2.06272, 2.39294, 2.62793], [2.40836, 1.74149, 1.94703]),
    ("Ta_palik", [2.06272, 2.39294, 2.62793], [2.40836, 1.74149, 1.94703]),
    ("Te", [7.39023, 4.4821, 2.63711], [3.25602, 3.52706, 3.29205]),
    ("Te-e", [7.50891, 4.29643, 2.36999], [5.58393, 4.94721, 3.99759]),
    ("Te-e_palik", [7.50891, 4.29643, 2.36999], [5.58393, 4.94721, 3.99759]),
    ("Te_palik", [7.39023, 4.4821, 2.63711], [3.25602, 3.52706, 3.29205]),
    ("ThF4", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("ThF4_palik", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("TiC", [3.70053, 2.83742, 2.58229], [3.26564, 2.35159, 2.17279]),
    ("TiC_palik", [3.70053, 2.83742, 2.58229], [3.26564, 2.35159, 2.17279]),
    ("TiN", [1.64845, 1.15052, 1.37982], [3.36833, 1.9435, 1.10207]),
    ("TiN_palik", [1.64845, 1.15052, 1.37982], [3.36833, 1.9435, 1.10207]),
    ("TiO2", [3.45661, 2.80174, 2.90517], [0.000105265, 0.0, 0.000652887]),
    ("TiO2-e", [3.10656, 2.51317, 2.58244], [2.97516e-05, 0.0, 0.000182698]),
    (
        "TiO2-e_palik",
        [3.10656, 2.51317, 2.58244],
        [2.97516e-05, 0.0, 0.000182698],
    ),
    (
        "TiO2_palik",
        [3.45661, 2.80174, 2.90517],
        [0.000105265, 0.0, 0.000652887],
    ),
    ("VC", [3.65757, 2.75274, 2.53267], [3.0683, 2.19869, 1.96319]),
    ("VC_palik", [3.65757, 2.75274, 2.53267], [3.0683, 2.19869, 1.96319]),
    ("VN", [2.8656, 2.11919, 1.94009], [3.03224, 2.05612, 1.61631]),
    ("VN_palik", [2.8656, 2.11919, 1.94009], [3.03224, 2.05612, 1.61631]),
    ("V_palik", [4.27758, 3.51295, 2.76107], [3.4913, 2.88945, 3.11152]),
    ("W", [4.37082, 3.30025, 2.99841], [3.50064, 2.60487, 2.27323]),
    ("a-C", [2.94405, 2.22714, 1.96816], [0.887465, 0.799299, 0.81529]),
    ("d-C", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
    ("d-C_palik", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
];

/// A parsed XML file (the scene or an include). Texts and documents live
/// in arenas of the conversion, so nodes can be held anywhere in it.
struct Source<'a> {
    path: PathBuf,
    doc: &'a roxmltree::Document<'a>,
}

type Node<'a> = roxmltree::Node<'a, 'a>;

struct Converter<'a> {
    texts: &'a typed_arena::Arena<String>,
    docs: &'a typed_arena::Arena<roxmltree::Document<'a>>,
    path: PathBuf,
    defaults: HashMap<String, String>,
    /// Objects declared with an `id`, by id: (source index, node id).
    ids: HashMap<String, (usize, roxmltree::NodeId)>,
    warnings: Vec<String>,
    /// Materials written so far: (name, table).
    materials: Vec<(String, Table)>,
    spheres: Vec<Table>,
    meshes: Vec<Table>,
    lights: Vec<Table>,
    environment: Option<Table>,
    background: Option<[f64; 3]>,
    camera: Option<Table>,
    film: Table,
    render: Table,
    sources: Vec<Source<'a>>,
    /// A version 0.x / 2.x file: camelCase names are read as Mitsuba 3's
    /// snake_case ones (as Mitsuba 3 upgrades them).
    upgrade: bool,
}

/// The parameters of one plugin: its value children by name, each taken
/// once; those never taken are warned about.
struct Params<'a> {
    values: Vec<(String, Node<'a>, bool)>,
}

impl<'a> Params<'a> {
    /// Whether `name` is given (taken or not).
    fn has(&self, name: &str) -> bool {
        self.values.iter().any(|(n, _, _)| n == name)
    }

    fn take(&mut self, name: &str) -> Option<Node<'a>> {
        self.values.iter_mut().find(|(n, _, used)| n == name && !used).map(|v| {
            v.2 = true;
            v.1
        })
    }
}

fn snake_case(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    // Mitsuba 0.6's names that are not plain camelCase.
    match out.as_str() {
        "int_i_o_r" => "int_ior".into(),
        "ext_i_o_r" => "ext_ior".into(),
        "to_world" | "look_at" => out.replace("look_at", "lookat"),
        _ => out,
    }
}

impl<'a> Converter<'a> {
    /// Parses `path` (the scene or an included file) and returns its root.
    fn load(&mut self, path: &Path, depth: usize) -> Result<usize> {
        if depth > 16 {
            return Err(self.error_at(path, None, "includes nest deeper than 16 files (a cycle?)".into()));
        }
        crate::limits::check_file(path)?;
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_owned(),
            source,
        })?;
        let text: &'a str = self.texts.alloc(text);
        let doc = roxmltree::Document::parse(text).map_err(|e| Error::Parse {
            path: path.to_owned(),
            message: format!("not well-formed XML: {e}"),
        })?;
        self.sources.push(Source {
            path: path.to_owned(),
            doc: self.docs.alloc(doc),
        });
        Ok(self.sources.len() - 1)
    }

    fn line(&self, node: Node<'a>) -> (PathBuf, u32) {
        for s in &self.sources {
            if std::ptr::eq(node.document(), s.doc) {
                return (s.path.clone(), s.doc.text_pos_at(node.range().start).row);
            }
        }
        (self.path.clone(), 0)
    }

    fn error_at(&self, path: &Path, line: Option<u32>, message: String) -> Error {
        Error::Parse {
            path: path.to_owned(),
            message: match line {
                Some(l) => format!("line {l}: {message}"),
                None => message,
            },
        }
    }

    fn error(&self, node: Node<'a>, message: impl Into<String>) -> Error {
        let (path, line) = self.line(node);
        self.error_at(&path, Some(line), message.into())
    }

    fn warn(&mut self, node: Node<'a>, message: impl Into<String>) {
        let (path, line) = self.line(node);
        self.warnings
            .push(format!("{}: line {line}: {}", path.display(), message.into()));
    }

    /// The folder relative file names of `node`'s file start from.
    fn folder(&self, node: Node<'a>) -> PathBuf {
        let (path, _) = self.line(node);
        path.parent().map(Path::to_owned).unwrap_or_default()
    }

    /// An attribute with `$name` defaults substituted.
    fn attr(&self, node: Node<'a>, name: &str) -> Option<String> {
        let v = node.attribute(name)?;
        if !v.contains('$') {
            return Some(v.to_string());
        }
        let mut out = v.to_string();
        let mut names: Vec<&String> = self.defaults.keys().collect();
        // Longest names first, so `$spp2` is not read as `$spp` + "2".
        names.sort_by_key(|n| std::cmp::Reverse(n.len()));
        for n in names {
            out = out.replace(&format!("${n}"), &self.defaults[n]);
        }
        Some(out)
    }

    fn name_of(&self, node: Node<'a>) -> Option<String> {
        self.attr(node, "name")
            .map(|n| if self.upgrade { snake_case(&n) } else { n })
    }

    /// The value children of a plugin node (and its nested objects, under
    /// their `name`).
    fn params(&self, node: Node<'a>) -> Params<'a> {
        Params {
            values: node
                .children()
                .filter(|c| c.is_element())
                .filter_map(|c| self.name_of(c).map(|n| (n, c, false)))
                .collect(),
        }
    }

    /// Warns about every parameter of `node` no handler took.
    fn leftovers(&mut self, node: Node<'a>, params: &Params<'a>) {
        let plugin = format!(
            "<{} type=\"{}\">",
            node.tag_name().name(),
            node.attribute("type").unwrap_or("")
        );
        for (name, child, used) in &params.values {
            if !used {
                self.warn(
                    *child,
                    format!("{plugin}: parameter `{name}` is not supported and is ignored"),
                );
            }
        }
    }

    fn number(&self, node: Node<'a>) -> Result<f64> {
        let v = self
            .attr(node, "value")
            .ok_or_else(|| self.error(node, "a value is needed"))?;
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.error(node, format!("`{v}` is not a finite number")))
    }

    fn float(&self, p: &mut Params<'a>, name: &str, default: f64) -> Result<f64> {
        match p.take(name) {
            Some(n) => self.number(n),
            None => Ok(default),
        }
    }

    fn boolean(&self, p: &mut Params<'a>, name: &str, default: bool) -> Result<bool> {
        match p.take(name) {
            Some(n) => match self.attr(n, "value").as_deref() {
                Some("true") => Ok(true),
                Some("false") => Ok(false),
                v => Err(self.error(n, format!("`{}` is not true or false", v.unwrap_or("")))),
            },
            None => Ok(default),
        }
    }

    fn string(&self, p: &mut Params<'a>, name: &str) -> Option<(String, Node<'a>)> {
        p.take(name).map(|n| (self.attr(n, "value").unwrap_or_default(), n))
    }

    /// Three numbers: `x`/`y`/`z` attributes or a value of one or three.
    fn triple(&self, node: Node<'a>) -> Result<[f64; 3]> {
        if let Some(v) = self.attr(node, "value") {
            let parts: Vec<f64> = v
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(|s| s.parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| self.error(node, format!("`{v}` is not one or three numbers")))?;
            return match parts[..] {
                [x] => Ok([x; 3]),
                [x, y, z] => Ok([x, y, z]),
                _ => Err(self.error(node, format!("`{v}` is not one or three numbers"))),
            }
            .and_then(|t| self.finite(node, t));
        }
        let get = |a: &str| -> Result<f64> {
            match self.attr(node, a) {
                None => Ok(0.0),
                Some(v) => v
                    .trim()
                    .parse()
                    .map_err(|_| self.error(node, format!("{a} = `{v}` is not a number"))),
            }
        };
        let t = [get("x")?, get("y")?, get("z")?];
        self.finite(node, t)
    }

    fn finite(&self, node: Node<'a>, t: [f64; 3]) -> Result<[f64; 3]> {
        if t.iter().all(|x| x.is_finite()) {
            Ok(t)
        } else {
            Err(self.error(node, "values must be finite"))
        }
    }

    /// A colour: `rgb`, a uniform `spectrum` or `float`, or (returned as a
    /// path) a `bitmap` texture.
    fn colour(&mut self, node: Node<'a>) -> Result<Colour> {
        let node = self.resolve(node)?;
        match node.tag_name().name() {
            "rgb" | "float" => Ok(Colour::Rgb(self.triple(node)?)),
            "spectrum" => {
                let v = self.attr(node, "value").unwrap_or_default();
                if v.contains(':') {
                    // Wavelength:value pairs: their mean, a grey.
                    let values: Vec<f64> = v
                        .split(',')
                        .filter_map(|pair| pair.split(':').nth(1))
                        .filter_map(|x| x.trim().parse().ok())
                        .collect();
                    if values.is_empty() {
                        return Err(self.error(node, format!("spectrum `{v}` has no values")));
                    }
                    self.warn(node, "a sampled spectrum is read as the grey of its mean");
                    let mean = values.iter().sum::<f64>() / values.len() as f64;
                    Ok(Colour::Rgb([mean; 3]))
                } else {
                    Ok(Colour::Rgb(self.triple(node)?))
                }
            }
            "texture" => match node.attribute("type") {
                Some("bitmap") => {
                    let mut p = self.params(node);
                    let (file, _) = self
                        .string(&mut p, "filename")
                        .ok_or_else(|| self.error(node, "a bitmap needs a filename"))?;
                    let path = self.folder(node).join(file);
                    let nearest = match self.string(&mut p, "filter_type") {
                        None => false,
                        Some((filter, at)) => match filter.as_str() {
                            "bilinear" => false,
                            "nearest" => true,
                            other => {
                                return Err(self.error(at, format!("filter_type `{other}` is not bilinear or nearest")))
                            }
                        },
                    };
                    let wrap = match self.string(&mut p, "wrap_mode") {
                        None => None,
                        Some((mode, at)) => match mode.as_str() {
                            "repeat" | "clamp" | "mirror" => Some(mode),
                            other => {
                                return Err(
                                    self.error(at, format!("wrap_mode `{other}` is not repeat, clamp or mirror"))
                                )
                            }
                        },
                    };
                    let linear = self.boolean(&mut p, "raw", false)?;
                    let uv_map = self.uv_map(&mut p)?;
                    self.leftovers(node, &p);
                    Ok(Colour::Texture {
                        path,
                        uv_map,
                        nearest,
                        wrap,
                        linear,
                    })
                }
                Some("checkerboard") => {
                    let mut p = self.params(node);
                    let mut colour = |p: &mut Params<'a>, name: &str, default: f64| match p.take(name) {
                        Some(c) => self.rgb(c),
                        None => Ok([default; 3]),
                    };
                    // Mitsuba's defaults.
                    let colours = [colour(&mut p, "color0", 0.4)?, colour(&mut p, "color1", 0.2)?];
                    let uv_map = self.uv_map(&mut p)?;
                    self.leftovers(node, &p);
                    Ok(Colour::Checkerboard { colours, uv_map })
                }
                Some(_) | None => Err(self.error(
                    node,
                    format!(
                        "texture type `{}` is not supported (bitmap and checkerboard textures are)",
                        node.attribute("type").unwrap_or("")
                    ),
                )),
            },
            other => Err(self.error(node, format!("<{other}> is not a colour"))),
        }
    }

    /// A texture's `to_uv` as caustica's `uv_transform`: Mitsuba maps its
    /// uvs (v from the image's top) by the 4x4's rows and columns 0, 1 and 3
    /// (a 9-number matrix sits in its top left, so its third column is
    /// dropped, as Mitsuba drops it); caustica's uvs have v up, so the map
    /// is conjugated by the flip (u, v) -> (u, 1 − v).
    fn uv_map(&self, p: &mut Params<'a>) -> Result<Option<[[f64; 3]; 2]>> {
        let Some(t) = p.take("to_uv") else { return Ok(None) };
        let m = self.transform(t)?;
        let (a, b, c) = (m.x_axis.x, m.y_axis.x, m.w_axis.x);
        let (d, e, f) = (m.x_axis.y, m.y_axis.y, m.w_axis.y);
        Ok(Some([[a, -b, b + c], [-d, e, 1.0 - e - f]]))
    }

    /// A `ref` node's target, or the node itself.
    fn resolve(&self, node: Node<'a>) -> Result<Node<'a>> {
        if node.tag_name().name() != "ref" {
            return Ok(node);
        }
        let id = self.attr(node, "id").unwrap_or_default();
        let &(source, at) = self
            .ids
            .get(&id)
            .ok_or_else(|| self.error(node, format!("no object with id `{id}`")))?;
        let doc = self.sources[source].doc;
        Ok(doc.get_node(at).expect("ids index live nodes"))
    }

    fn scene(&mut self, root_source: usize) -> Result<()> {
        let root = self.static_root(root_source);
        if root.tag_name().name() != "scene" {
            return Err(self.error(root, "the root element must be <scene>"));
        }
        let version = root.attribute("version").unwrap_or("");
        let major = version.split('.').next().and_then(|m| m.parse::<u32>().ok());
        match major {
            Some(3) => {}
            Some(0 | 2) => self.upgrade = true,
            _ => {
                return Err(self.error(
                    root,
                    format!("scene version `{version}`: versions 3.x are read, 0.6 and 2.x upgraded"),
                ))
            }
        }
        let children = self.expand(root, 0)?;
        // Ids first: refs may point forward.
        for &c in &children {
            if let Some(id) = c.attribute("id") {
                let source = self.source_of(c);
                self.ids.insert(id.to_string(), (source, c.id()));
            }
        }
        for c in children {
            match c.tag_name().name() {
                "default" | "include" => {}
                "sensor" => self.sensor(c)?,
                "integrator" => self.integrator(c)?,
                "shape" => self.shape(c, DMat4::IDENTITY)?,
                "emitter" => self.emitter(c)?,
                // Declared for refs; written where used.
                "bsdf" | "texture" | "spectrum" | "rgb" => {}
                other => self.warn(c, format!("<{other}> is not supported and is skipped")),
            }
        }
        Ok(())
    }

    fn static_root(&self, source: usize) -> Node<'a> {
        self.sources[source].doc.root_element()
    }

    fn source_of(&self, node: Node<'a>) -> usize {
        self.sources
            .iter()
            .position(|s| std::ptr::eq(node.document(), s.doc))
            .unwrap_or(0)
    }

    /// The scene's children with `<default>` recorded and `<include>`d
    /// files spliced in.
    fn expand(&mut self, root: Node<'a>, depth: usize) -> Result<Vec<Node<'a>>> {
        let mut out = Vec::new();
        for c in root.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "default" => {
                    let name = c.attribute("name").unwrap_or_default().to_string();
                    // A value given earlier (on a command line) wins.
                    let value = self.attr(c, "value").unwrap_or_default();
                    self.defaults.entry(name).or_insert(value);
                }
                "include" => {
                    let file = self
                        .attr(c, "filename")
                        .ok_or_else(|| self.error(c, "<include> needs a filename"))?;
                    let path = self.folder(c).join(file);
                    let source = self.load(&path, depth + 1)?;
                    let root = self.static_root(source);
                    out.extend(self.expand(root, depth + 1)?);
                }
                _ => out.push(c),
            }
        }
        Ok(out)
    }

    /// A `to_world` transform: its operations applied in order.
    fn transform(&self, node: Node<'a>) -> Result<DMat4> {
        let mut m = DMat4::IDENTITY;
        for op in node.children().filter(|c| c.is_element()) {
            let t = match op.tag_name().name() {
                "translate" => DMat4::from_translation(DVec3::from(self.triple(op)?)),
                "scale" => {
                    // Absent components are 1 for a scale.
                    let s = if op.attribute("value").is_some() {
                        self.triple(op)?
                    } else {
                        let get = |a: &str| self.attr(op, a).map_or(Ok(1.0), |v| v.trim().parse::<f64>());
                        match (get("x"), get("y"), get("z")) {
                            (Ok(x), Ok(y), Ok(z)) => self.finite(op, [x, y, z])?,
                            _ => return Err(self.error(op, "scale components must be numbers")),
                        }
                    };
                    DMat4::from_scale(DVec3::from(s))
                }
                "rotate" => {
                    let axis = DVec3::from(self.triple(op)?);
                    let angle = self
                        .attr(op, "angle")
                        .and_then(|a| a.trim().parse::<f64>().ok())
                        .ok_or_else(|| self.error(op, "a rotate needs an angle in degrees"))?;
                    if axis.length_squared() == 0.0 {
                        return Err(self.error(op, "a rotate needs a non-zero axis"));
                    }
                    DMat4::from_axis_angle(axis.normalize(), angle.to_radians())
                }
                "matrix" => {
                    let v = self.attr(op, "value").unwrap_or_default();
                    let values: Vec<f64> = v
                        .split(|c: char| c == ',' || c.is_whitespace())
                        .filter(|s| !s.is_empty())
                        .map(str::parse)
                        .collect::<std::result::Result<_, _>>()
                        .map_err(|_| self.error(op, "a matrix is 16 (or 9) numbers"))?;
                    match values.len() {
                        16 => DMat4::from_cols_slice(&values).transpose(),
                        9 => DMat4::from_mat3(DMat3::from_cols_slice(&values).transpose()),
                        _ => return Err(self.error(op, "a matrix is 16 (or 9) numbers")),
                    }
                }
                "lookat" | "lookAt" => {
                    let get = |a: &str| -> Result<DVec3> {
                        let v = self.attr(op, a).unwrap_or_default();
                        let p: Vec<f64> = v
                            .split(|c: char| c == ',' || c.is_whitespace())
                            .filter(|s| !s.is_empty())
                            .filter_map(|s| s.parse().ok())
                            .collect();
                        if p.len() == 3 {
                            Ok(DVec3::new(p[0], p[1], p[2]))
                        } else {
                            Err(self.error(op, format!("lookat {a} must be three numbers")))
                        }
                    };
                    let (origin, target) = (get("origin")?, get("target")?);
                    let up = if op.attribute("up").is_some() {
                        get("up")?
                    } else {
                        DVec3::Y
                    };
                    let dir = (target - origin).normalize();
                    let left = up.cross(dir).normalize();
                    if !dir.is_finite() || !left.is_finite() {
                        return Err(self.error(op, "lookat: origin, target and up must span a frame"));
                    }
                    let up = dir.cross(left);
                    DMat4::from_cols(left.extend(0.0), up.extend(0.0), dir.extend(0.0), origin.extend(1.0))
                }
                other => return Err(self.error(op, format!("<{other}> is not a transform operation"))),
            };
            m = t * m;
        }
        if !m.is_finite() {
            return Err(self.error(node, "the transform is not finite"));
        }
        Ok(m)
    }

    fn sensor(&mut self, node: Node<'a>) -> Result<()> {
        let kind = node.attribute("type").unwrap_or("");
        if !matches!(kind, "perspective" | "thinlens") {
            return Err(self.error(
                node,
                format!("sensor `{kind}`: only perspective and thinlens cameras are read"),
            ));
        }
        let mut p = self.params(node);
        // The film first: the fov axis needs its aspect.
        let (mut width, mut height) = (768.0, 576.0);
        if let Some(film) = node.children().find(|c| c.tag_name().name() == "film") {
            let mut f = self.params(film);
            width = self.float(&mut f, "width", 768.0)?;
            height = self.float(&mut f, "height", 576.0)?;
            self.film.insert("width".into(), Value::Integer(width as i64));
            self.film.insert("height".into(), Value::Integer(height as i64));
            // A crop window (Mitsuba renders only it): caustica's film.crop.
            let crop_given = ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"]
                .iter()
                .any(|&n| f.has(n));
            if crop_given {
                let x = self.float(&mut f, "crop_offset_x", 0.0)?;
                let y = self.float(&mut f, "crop_offset_y", 0.0)?;
                let w = self.float(&mut f, "crop_width", width)?;
                let h = self.float(&mut f, "crop_height", height)?;
                let window = [x, y, w, h].map(|v| Value::Integer(v as i64));
                self.film.insert("crop".into(), Value::Array(window.to_vec()));
            }
            if let Some(filter) = film.children().find(|c| c.tag_name().name() == "rfilter") {
                match filter.attribute("type") {
                    Some("box") => {
                        self.render.insert("filter".into(), "box".into());
                    }
                    Some("gaussian") => {
                        let mut g = self.params(filter);
                        let sigma = self.float(&mut g, "stddev", 0.5)?;
                        self.render.insert("filter".into(), "gaussian".into());
                        self.render.insert("filter_sigma".into(), Value::Float(sigma));
                        self.leftovers(filter, &g);
                    }
                    other => {
                        self.warn(filter, format!("rfilter `{}` is read as box", other.unwrap_or("")));
                        self.render.insert("filter".into(), "box".into());
                    }
                }
            } else {
                // Mitsuba's default reconstruction filter.
                self.render.insert("filter".into(), "gaussian".into());
            }
            for name in ["pixel_format", "component_format", "file_format", "rfilter"] {
                f.take(name);
            }
            self.leftovers(film, &f);
        }
        if let Some(sampler) = node.children().find(|c| c.tag_name().name() == "sampler") {
            let mut s = self.params(sampler);
            let spp = self.float(&mut s, "sample_count", 4.0)?;
            self.render.insert("spp".into(), Value::Integer(spp.max(1.0) as i64));
            s.take("seed");
            self.leftovers(sampler, &s);
        }
        let to_world = match p.take("to_world") {
            Some(t) => self.transform(t)?,
            None => DMat4::IDENTITY,
        };
        let origin = to_world.transform_point3(DVec3::ZERO);
        let dir = to_world.transform_vector3(DVec3::Z).normalize();
        let up = to_world.transform_vector3(DVec3::Y).normalize();
        let left = to_world.transform_vector3(DVec3::X);
        if left.dot(up.cross(dir)) < 0.0 {
            self.warn(
                node,
                "the camera's to_world mirrors the image, which caustica does not: the image comes out mirrored",
            );
        }
        let fov = self.float(&mut p, "fov", 0.0)?;
        let (fov_node, axis) = match self.string(&mut p, "fov_axis") {
            Some((a, n)) => (Some(n), a),
            None => (None, "x".into()),
        };
        let fov = if fov > 0.0 {
            fov
        } else if let Some(f) = p.take("focal_length") {
            // "50mm": the 35 mm film's 36 mm width (fov_axis x).
            let v = self.attr(f, "value").unwrap_or_default();
            let mm: f64 = v
                .trim_end_matches("mm")
                .trim()
                .parse()
                .map_err(|_| self.error(f, format!("focal_length `{v}`")))?;
            2.0 * (18.0 / mm).atan().to_degrees()
        } else {
            // Mitsuba's default: a 50 mm lens.
            2.0 * (18.0f64 / 50.0).atan().to_degrees()
        };
        let tan = (fov.to_radians() / 2.0).tan();
        let aspect = width / height;
        let tan_y = match axis.as_str() {
            "x" => tan / aspect,
            "y" => tan,
            "smaller" if width < height => tan / aspect,
            "smaller" => tan,
            "larger" if width > height => tan / aspect,
            "larger" => tan,
            "diagonal" => tan * height / (width * width + height * height).sqrt(),
            other => {
                return Err(self.error(
                    fov_node.unwrap_or(node),
                    format!("fov_axis `{other}` is none of x, y, smaller, larger, diagonal"),
                ))
            }
        };
        let mut camera = Table::new();
        camera.insert("position".into(), vec3(origin.to_array()));
        camera.insert("look_at".into(), vec3((origin + dir).to_array()));
        camera.insert("up".into(), vec3(up.to_array()));
        camera.insert("vfov".into(), Value::Float(2.0 * tan_y.atan().to_degrees()));
        if kind == "thinlens" {
            let aperture = self.float(&mut p, "aperture_radius", 0.0)?;
            let focus = self.float(&mut p, "focus_distance", 0.0)?;
            if aperture > 0.0 {
                camera.insert("aperture".into(), Value::Float(aperture));
                if focus > 0.0 {
                    camera.insert("focus_distance".into(), Value::Float(focus));
                }
            }
        } else {
            p.take("focus_distance");
        }
        let near = self.float(&mut p, "near_clip", 0.01)?;
        if near > 0.01 {
            self.warn(
                node,
                format!("near_clip {near}: caustica has no near clip plane (surfaces nearer are seen)"),
            );
        }
        p.take("far_clip");
        p.take("film");
        p.take("sampler");
        p.take("shutter_open");
        p.take("shutter_close");
        self.leftovers(node, &p);
        self.camera = Some(camera);
        Ok(())
    }

    fn integrator(&mut self, node: Node<'a>) -> Result<()> {
        let kind = node.attribute("type").unwrap_or("");
        if !matches!(kind, "path" | "volpath" | "volpathmis" | "direct") {
            self.warn(node, format!("integrator `{kind}` is read as a path tracer"));
        }
        let mut p = self.params(node);
        if kind == "direct" {
            self.render.insert("max_bounces".into(), Value::Integer(1));
        } else {
            let depth = self.float(&mut p, "max_depth", -1.0)?;
            if depth == 0.0 {
                return Err(self.error(node, "max_depth 0 renders nothing"));
            }
            if depth > 0.0 {
                // Mitsuba's max_depth counts the camera ray's segment.
                self.render
                    .insert("max_bounces".into(), Value::Integer(depth as i64 - 1));
            }
        }
        let rr = self.float(&mut p, "rr_depth", 5.0)?;
        if rr != 5.0 {
            self.warn(
                node,
                format!("rr_depth {rr}: caustica's Russian roulette starts at its own depth"),
            );
        }
        if self.boolean(&mut p, "hide_emitters", false)? {
            self.warn(node, "hide_emitters is not supported: emitters are seen");
        }
        self.leftovers(node, &p);
        Ok(())
    }

    /// The name of the caustica material for a `bsdf` (or ref) node,
    /// written once; `emission` makes a copy that emits.
    fn material(&mut self, node: Option<Node<'a>>, emission: Option<[f64; 3]>) -> Result<String> {
        let (base, table) = match node {
            None => {
                // Mitsuba's default BSDF: diffuse, reflectance 0.5.
                let mut t = Table::new();
                t.insert("type".into(), "diffuse".into());
                t.insert("albedo".into(), vec3([0.5; 3]));
                ("default".to_string(), t)
            }
            Some(n) => {
                let n = self.resolve(n)?;
                let name = match n.attribute("id") {
                    Some(id) => id.to_string(),
                    None => format!("bsdf-line-{}", self.line(n).1),
                };
                if let Some((_, t)) = self.materials.iter().find(|(m, _)| *m == name) {
                    (name, t.clone())
                } else {
                    let t = self.bsdf(n)?;
                    (name, t)
                }
            }
        };
        let (name, mut table) = match emission {
            None => (base, table),
            Some(e) => {
                let mut t = table;
                t.insert("emission".into(), vec3(e));
                (format!("{base}+emitter"), t)
            }
        };
        // Emitting copies of one BSDF with different radiances get their
        // own names.
        let mut unique = name.clone();
        let mut k = 1;
        while let Some((_, t)) = self.materials.iter().find(|(m, _)| *m == unique) {
            if *t == table {
                return Ok(unique);
            }
            k += 1;
            unique = format!("{name}-{k}");
        }
        table.insert("name".into(), Value::String(unique.clone()));
        self.materials.push((unique.clone(), table));
        Ok(unique)
    }

    /// A BSDF's caustica material table (without its name).
    fn bsdf(&mut self, node: Node<'a>) -> Result<Table> {
        let kind = node.attribute("type").unwrap_or("");
        let mut p = self.params(node);
        let mut t = Table::new();
        match kind {
            "twosided" | "bumpmap" | "normalmap" | "mask" => {
                let inner = node
                    .children()
                    .find(|c| matches!(c.tag_name().name(), "bsdf" | "ref"))
                    .ok_or_else(|| self.error(node, format!("{kind} needs a nested bsdf")))?;
                if kind != "twosided" {
                    self.warn(node, format!("{kind} is not supported: its nested bsdf is used alone"));
                }
                let inner = self.resolve(inner)?;
                let mut t = self.bsdf(inner)?;
                if kind == "twosided" {
                    t.remove("one_sided");
                }
                return Ok(t);
            }
            "diffuse" => {
                t.insert("type".into(), "diffuse".into());
                let albedo = match p.take("reflectance") {
                    Some(r) => self.colour(r)?,
                    None => Colour::Rgb([0.5; 3]),
                };
                albedo.put_albedo(&mut t);
            }
            "dielectric" | "roughdielectric" | "thindielectric" => {
                t.insert("type".into(), "glass".into());
                if kind == "thindielectric" {
                    t.insert("thin".into(), Value::Boolean(true));
                }
                let int = self.ior(&mut p, "int_ior", 1.5046)?;
                let ext = self.ior(&mut p, "ext_ior", 1.000277)?;
                t.insert("ior".into(), Value::Float(int));
                t.insert("exterior_ior".into(), Value::Float(ext));
                let transmit = match p.take("specular_transmittance") {
                    Some(n) => Some(self.colour(n)?),
                    None => None,
                };
                let reflect = match p.take("specular_reflectance") {
                    Some(n) => Some(self.colour(n)?),
                    None => None,
                };
                let both = reflect.is_some() && transmit.is_some();
                if let Some(c) = transmit.or(reflect) {
                    if both {
                        self.warn(
                            node,
                            "one tint for reflection and transmission: specular_transmittance's",
                        );
                    }
                    c.put_albedo(&mut t);
                }
                if kind == "roughdielectric" {
                    self.roughness(node, &mut p, &mut t)?;
                }
            }
            "conductor" | "roughconductor" => {
                t.insert("type".into(), "conductor".into());
                let material = self.string(&mut p, "material");
                let (eta, k) = (p.take("eta"), p.take("k"));
                match (eta, k, material) {
                    (Some(e), Some(k), _) => {
                        t.insert("eta".into(), vec3(self.rgb(e)?));
                        t.insert("k".into(), vec3(self.rgb(k)?));
                    }
                    (None, None, Some((m, at))) if m != "none" => {
                        let (_, eta, k) = CONDUCTORS.iter().find(|(n, _, _)| *n == m).ok_or_else(|| {
                            self.error(
                                at,
                                format!(
                                    "conductor material `{m}`: give eta and k as rgb (caustica knows {})",
                                    CONDUCTORS.iter().map(|c| c.0).collect::<Vec<_>>().join(", ")
                                ),
                            )
                        })?;
                        t.insert("eta".into(), vec3(*eta));
                        t.insert("k".into(), vec3(*k));
                    }
                    (None, None, None) => {
                        // Mitsuba's default material is "none": F = 1.
                    }
                    (None, None, Some(_)) => {}
                    _ => return Err(self.error(node, "a conductor needs both eta and k")),
                }
                if let Some(r) = p.take("specular_reflectance") {
                    let c = self.colour(r)?;
                    c.put_albedo(&mut t);
                }
                if kind == "roughconductor" {
                    self.roughness(node, &mut p, &mut t)?;
                }
            }
            "plastic" | "roughplastic" => {
                t.insert("type".into(), "plastic".into());
                let albedo = match p.take("diffuse_reflectance") {
                    Some(r) => self.colour(r)?,
                    None => Colour::Rgb([0.5; 3]),
                };
                albedo.put_albedo(&mut t);
                let int = self.ior(&mut p, "int_ior", 1.49)?;
                let ext = self.ior(&mut p, "ext_ior", 1.000277)?;
                t.insert("ior".into(), Value::Float(int));
                t.insert("exterior_ior".into(), Value::Float(ext));
                if self.boolean(&mut p, "nonlinear", false)? {
                    self.warn(node, "nonlinear = true is not supported: read as false");
                }
                if let Some(s) = p.take("specular_reflectance") {
                    let c = self.colour(s)?;
                    if c != Colour::Rgb([1.0; 3]) {
                        self.warn(node, "plastic specular_reflectance other than 1 is not supported");
                    }
                }
                if kind == "roughplastic" {
                    self.roughness(node, &mut p, &mut t)?;
                }
            }
            "principled" => {
                // Disney's BSDF as Mitsuba 3 has it, read as the nearest
                // caustica material: transmissive (spec_trans > 0.5) as
                // glass of index eta tinted by √base_color an interface
                // (Disney's transmission tint), metallic (> 0.5) as a
                // conductor of F = 1 tinted by base_color, else as diffuse
                // base_color; the glossy ones rough by Disney's alpha =
                // roughness² with GGX. Measured beside Mitsuba's principled
                // on a bunny (BENCHMARKS.md, session 17): metallic within
                // 1%, diffuse 5-9% and glass 9% dark; a plastic read
                // 16-25% dark.
                let base = match p.take("base_color") {
                    Some(n) => self.colour(n)?,
                    None => Colour::Rgb([0.5; 3]),
                };
                let metallic = self.float(&mut p, "metallic", 0.0)?;
                let spec_trans = self.float(&mut p, "spec_trans", 0.0)?;
                let roughness = self.float(&mut p, "roughness", 0.5)?;
                let eta = self.float(&mut p, "eta", 1.5)?;
                if !((0.0..=1.0).contains(&roughness) && eta.is_finite() && eta > 0.0) {
                    return Err(self.error(
                        node,
                        format!("principled roughness {roughness} must be in [0, 1] and eta {eta} > 0"),
                    ));
                }
                let alpha = roughness * roughness;
                let read_as = if spec_trans > 0.5 {
                    t.insert("type".into(), "glass".into());
                    t.insert("ior".into(), Value::Float(eta));
                    let tint = match base {
                        Colour::Rgb(c) => Colour::Rgb(c.map(f64::sqrt)),
                        texture => texture,
                    };
                    tint.put_albedo(&mut t);
                    "glass"
                } else if metallic > 0.5 {
                    t.insert("type".into(), "conductor".into());
                    base.put_albedo(&mut t);
                    t.insert("one_sided".into(), Value::Boolean(true));
                    "conductor of F = 1"
                } else {
                    t.insert("type".into(), "diffuse".into());
                    base.put_albedo(&mut t);
                    t.insert("one_sided".into(), Value::Boolean(true));
                    "diffuse"
                };
                if alpha > 0.0 && read_as != "diffuse" {
                    t.insert("alpha".into(), Value::Float(alpha));
                    t.insert("distribution".into(), Value::String("ggx".into()));
                }
                self.warn(
                    node,
                    format!("principled is read approximately, as {read_as} (from base_color, roughness, metallic, spec_trans, eta)"),
                );
            }
            other => {
                self.warn(
                    node,
                    format!("bsdf `{other}` is not supported: read as Mitsuba's default (diffuse, reflectance 0.5)"),
                );
                t.insert("type".into(), "diffuse".into());
                t.insert("albedo".into(), vec3([0.5; 3]));
                return Ok(t);
            }
        }
        // Mitsuba's diffuse, conductors and plastic have no lobe below
        // their surface: black from behind unless wrapped in twosided.
        if matches!(
            kind,
            "diffuse" | "conductor" | "roughconductor" | "plastic" | "roughplastic"
        ) {
            t.insert("one_sided".into(), Value::Boolean(true));
        }
        self.leftovers(node, &p);
        Ok(t)
    }

    fn rgb(&mut self, node: Node<'a>) -> Result<[f64; 3]> {
        match self.colour(node)? {
            Colour::Rgb(c) => Ok(c),
            Colour::Texture { .. } | Colour::Checkerboard { .. } => {
                Err(self.error(node, "a texture is not supported here: give a colour"))
            }
        }
    }

    fn ior(&self, p: &mut Params<'a>, name: &str, default: f64) -> Result<f64> {
        match p.take(name) {
            None => Ok(default),
            Some(n) if n.tag_name().name() == "string" => {
                let v = self.attr(n, "value").unwrap_or_default();
                IORS.iter()
                    .find(|(k, _)| *k == v)
                    .map(|(_, x)| *x)
                    .ok_or_else(|| self.error(n, format!("{name} `{v}` is not one of Mitsuba's named indices")))
            }
            Some(n) => self.number(n),
        }
    }

    /// A rough BSDF's `alpha` (default 0.1; or the mean of `alpha_u` and
    /// `alpha_v`, with a warning) and `distribution` (Mitsuba's default
    /// Beckmann, or GGX) into `t`. `sample_visible` changes only how the
    /// lobe is sampled, not the image: it is read and dropped.
    fn roughness(&mut self, node: Node<'a>, p: &mut Params<'a>, t: &mut Table) -> Result<()> {
        let distribution = match self.string(p, "distribution") {
            None => "beckmann".to_string(),
            Some((d, _)) if d == "beckmann" || d == "ggx" => d,
            Some((d, at)) => {
                return Err(self.error(
                    at,
                    format!("microfacet distribution `{d}`: Mitsuba's are beckmann and ggx"),
                ))
            }
        };
        t.insert("distribution".into(), Value::String(distribution));
        p.take("sample_visible");
        let alpha = if let Some(a) = p.take("alpha") {
            self.number(a)?
        } else {
            match (p.take("alpha_u"), p.take("alpha_v")) {
                (Some(u), Some(v)) => {
                    self.warn(node, "anisotropic roughness is read as the mean of alpha_u and alpha_v");
                    0.5 * (self.number(u)? + self.number(v)?)
                }
                _ => 0.1,
            }
        };
        t.insert("alpha".into(), Value::Float(alpha));
        Ok(())
    }

    /// A shape, placed by `parent` (an instance's transform) after its own.
    fn shape(&mut self, node: Node<'a>, parent: DMat4) -> Result<()> {
        let kind = node.attribute("type").unwrap_or("").to_string();
        let mut p = self.params(node);
        let mut to_world = match p.take("to_world") {
            Some(t) => parent * self.transform(t)?,
            None => parent,
        };
        if kind == "shapegroup" {
            // Declared for instances (its id); drawn only through them.
            return Ok(());
        }
        if kind == "instance" {
            let group = node
                .children()
                .find(|c| c.tag_name().name() == "ref")
                .ok_or_else(|| self.error(node, "an instance needs a <ref> to a shapegroup"))?;
            let group = self.resolve(group)?;
            if group.attribute("type") != Some("shapegroup") {
                return Err(self.error(node, "an instance's ref must name a shapegroup"));
            }
            for c in group.children().filter(|c| c.tag_name().name() == "shape") {
                self.shape(c, to_world)?;
            }
            return Ok(());
        }
        // Its BSDF (nested or a ref; a ref must resolve) and area emitter.
        let mut bsdf = None;
        for c in node.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "bsdf" => bsdf = Some(c),
                "ref" => {
                    let target = self.resolve(c)?;
                    if target.tag_name().name() == "bsdf" {
                        bsdf = Some(c);
                    } else {
                        return Err(self.error(
                            c,
                            format!("a shape's ref names a <{}>, not a bsdf", target.tag_name().name()),
                        ));
                    }
                }
                _ => {}
            }
        }
        let mut emission = None;
        for e in node.children().filter(|c| c.tag_name().name() == "emitter") {
            if e.attribute("type") != Some("area") {
                return Err(self.error(e, "a shape's emitter must be an area light"));
            }
            let mut ep = self.params(e);
            emission = Some(match ep.take("radiance") {
                Some(r) => self.rgb(r)?,
                None => [1.0; 3],
            });
            self.leftovers(e, &ep);
        }
        let material = self.material(bsdf, emission)?;
        let flip = self.boolean(&mut p, "flip_normals", false)?;
        let mut mesh = Table::new();
        match kind.as_str() {
            "obj" | "ply" | "serialized" => {
                let (file, _) = self
                    .string(&mut p, "filename")
                    .ok_or_else(|| self.error(node, format!("a {kind} shape needs a filename")))?;
                let path = self.folder(node).join(&file);
                let face_normals = self.boolean(&mut p, "face_normals", false)?;
                mesh.insert("file".into(), Value::String(absolute(&path)));
                // Mitsuba interpolates vertex normals unless told not to:
                // the file's, or for a file without them its own, angle-
                // weighted (Mesh::recompute_vertex_normals), as caustica's
                // smooth meshes compute them.
                mesh.insert("smooth".into(), Value::Boolean(!face_normals));
                // Mitsuba flips an OBJ's v as it reads it (OBJ counts from
                // the image's bottom, Mitsuba's textures from its top) and
                // takes a PLY's or a serialized file's as it is.
                if kind != "obj" {
                    mesh.insert("flip_v".into(), Value::Boolean(true));
                }
                if kind == "serialized" {
                    let index = self.float(&mut p, "shape_index", 0.0)?;
                    if !(index >= 0.0 && index.fract() == 0.0 && index <= f64::from(u32::MAX)) {
                        return Err(self.error(node, format!("shape_index must be a whole number >= 0, got {index}")));
                    }
                    mesh.insert("shape_index".into(), Value::Integer(index as i64));
                }
            }
            "cylinder" => {
                // Mitsuba's: radius about the segment p0 -> p1, open ends,
                // its local frame about the axis as Mitsuba builds it
                // (Frame3f: Duff et al.'s orthonormal basis), so its uvs'
                // φ starts where Mitsuba's does.
                let p0 = match p.take("p0") {
                    Some(n) => DVec3::from(self.triple(n)?),
                    None => DVec3::ZERO,
                };
                let p1 = match p.take("p1") {
                    Some(n) => DVec3::from(self.triple(n)?),
                    None => DVec3::Z,
                };
                let radius = self.float(&mut p, "radius", 1.0)?;
                let axis = p1 - p0;
                if !(radius.is_finite() && radius > 0.0 && axis.length() > 0.0 && axis.is_finite()) {
                    return Err(self.error(node, "a cylinder needs radius > 0 and p0 != p1"));
                }
                let d = axis.normalize();
                let sign = 1f64.copysign(d.z);
                let a = -1.0 / (sign + d.z);
                let b = d.x * d.y * a;
                let s = DVec3::new(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
                let t = DVec3::new(b, sign + d.y * d.y * a, -d.y);
                let local = DMat4::from_cols(
                    (s * radius).extend(0.0),
                    (t * radius).extend(0.0),
                    axis.extend(0.0),
                    p0.extend(1.0),
                );
                to_world *= local;
                mesh.insert("shape".into(), Value::String(kind.clone()));
                mesh.insert("smooth".into(), Value::Boolean(true));
                mesh.insert("flip_v".into(), Value::Boolean(true));
            }
            "rectangle" | "cube" | "disk" => {
                mesh.insert("shape".into(), Value::String(kind.clone()));
                // Their uvs are Mitsuba's, which its textures read from
                // the image's top.
                mesh.insert("flip_v".into(), Value::Boolean(true));
            }
            "sphere" => {
                let center = match p.take("center") {
                    Some(c) => DVec3::from(self.triple(c)?),
                    None => DVec3::ZERO,
                };
                let radius = self.float(&mut p, "radius", 1.0)?;
                let scale = DVec3::new(
                    to_world.x_axis.truncate().length(),
                    to_world.y_axis.truncate().length(),
                    to_world.z_axis.truncate().length(),
                );
                if (scale.max_element() - scale.min_element()) > 1e-6 * scale.max_element() {
                    return Err(self.error(node, "a sphere's to_world must scale uniformly"));
                }
                if flip {
                    self.warn(node, "flip_normals on a sphere is not supported");
                }
                let mut s = Table::new();
                s.insert("center".into(), vec3(to_world.transform_point3(center).to_array()));
                s.insert("radius".into(), Value::Float(radius * scale.x));
                s.insert("material".into(), Value::String(material));
                self.leftovers(node, &p);
                self.spheres.push(s);
                return Ok(());
            }
            other => {
                return Err(self.error(
                    node,
                    format!("shape `{other}` is not supported (obj, ply, serialized, sphere, rectangle, cube, disk, cylinder, instance are)"),
                ))
            }
        }
        mesh.insert("material".into(), Value::String(material));
        mesh.insert("matrix".into(), matrix(to_world));
        if flip {
            mesh.insert("flip_normals".into(), Value::Boolean(true));
        }
        self.leftovers(node, &p);
        self.meshes.push(mesh);
        Ok(())
    }

    fn emitter(&mut self, node: Node<'a>) -> Result<()> {
        let kind = node.attribute("type").unwrap_or("");
        let mut p = self.params(node);
        match kind {
            "spot" => {
                let to_world = match p.take("to_world") {
                    Some(t) => self.transform(t)?,
                    None => DMat4::IDENTITY,
                };
                let position = to_world.transform_point3(DVec3::ZERO);
                let axis = to_world.transform_vector3(DVec3::Z).normalize();
                let intensity = match p.take("intensity") {
                    Some(i) => self.rgb(i)?,
                    None => [1.0; 3],
                };
                let cutoff = self.float(&mut p, "cutoff_angle", 20.0)?;
                let beam = self.float(&mut p, "beam_width", cutoff * 0.75)?;
                let mut l = Table::new();
                l.insert("type".into(), "spot".into());
                l.insert("position".into(), vec3(position.to_array()));
                l.insert("look_at".into(), vec3((position + axis).to_array()));
                l.insert("intensity".into(), vec3(intensity));
                l.insert("cutoff".into(), Value::Float(cutoff));
                l.insert("beam_width".into(), Value::Float(beam));
                self.lights.push(l);
            }
            "point" => {
                let position = match (p.take("position"), p.take("to_world")) {
                    (Some(n), _) => DVec3::from(self.triple(n)?),
                    (None, Some(t)) => self.transform(t)?.transform_point3(DVec3::ZERO),
                    (None, None) => DVec3::ZERO,
                };
                let intensity = match p.take("intensity") {
                    Some(i) => self.rgb(i)?,
                    None => [1.0; 3],
                };
                let mut l = Table::new();
                l.insert("type".into(), "point".into());
                l.insert("position".into(), vec3(position.to_array()));
                // Mitsuba gives W/sr; caustica the power, 4π times it.
                l.insert("power".into(), vec3(intensity.map(|i| i * 4.0 * std::f64::consts::PI)));
                self.lights.push(l);
            }
            "directional" => {
                // Along `direction`, else along to_world's +z (Mitsuba's
                // default: +z).
                let direction = match (p.take("direction"), p.take("to_world")) {
                    (Some(n), _) => DVec3::from(self.triple(n)?),
                    (None, Some(t)) => self.transform(t)?.transform_vector3(DVec3::Z),
                    (None, None) => DVec3::Z,
                };
                let irradiance = match p.take("irradiance") {
                    Some(i) => self.rgb(i)?,
                    None => [1.0; 3],
                };
                let mut l = Table::new();
                l.insert("type".into(), "directional".into());
                l.insert("direction".into(), vec3(direction.to_array()));
                l.insert("irradiance".into(), vec3(irradiance));
                self.lights.push(l);
            }
            "constant" => {
                let radiance = match p.take("radiance") {
                    Some(r) => self.rgb(r)?,
                    None => [1.0; 3],
                };
                self.background = Some(radiance);
            }
            "envmap" => {
                let (file, _) = self
                    .string(&mut p, "filename")
                    .ok_or_else(|| self.error(node, "an envmap needs a filename"))?;
                let path = self.folder(node).join(file);
                let mut e = Table::new();
                e.insert("file".into(), Value::String(absolute(&path)));
                e.insert("scale".into(), Value::Float(self.float(&mut p, "scale", 1.0)?));
                if let Some(t) = p.take("to_world") {
                    let m = self.transform(t)?;
                    let r = DMat3::from_mat4(m);
                    if !(r.transpose() * r).abs_diff_eq(DMat3::IDENTITY, 1e-4) || r.determinant() < 0.0 {
                        return Err(self.error(t, "an envmap's to_world must be a rotation"));
                    }
                    e.insert("rotate".into(), vec3(euler_xyz(r)));
                }
                self.environment = Some(e);
            }
            "area" => return Err(self.error(node, "an area emitter belongs inside a shape")),
            other => {
                return Err(self.error(
                    node,
                    format!(
                        "emitter `{other}` is not supported (point, spot, directional, area, envmap, constant are)"
                    ),
                ))
            }
        }
        self.leftovers(node, &p);
        Ok(())
    }

    fn finish(&mut self) -> Result<String> {
        let mut doc = Table::new();
        let camera = self.camera.take().ok_or_else(|| Error::Parse {
            path: self.path.clone(),
            message: "the scene has no <sensor>".into(),
        })?;
        doc.insert("camera".into(), Value::Table(camera));
        if !self.film.is_empty() {
            doc.insert("film".into(), Value::Table(std::mem::take(&mut self.film)));
        }
        if let (Some(b), None) = (self.background, &self.environment) {
            self.render.insert("background".into(), vec3(b));
        } else if self.background.is_some() {
            self.warnings.push(format!(
                "{}: a constant emitter beside an envmap is dropped",
                self.path.display()
            ));
        }
        doc.insert("render".into(), Value::Table(std::mem::take(&mut self.render)));
        let mut tables = |key: &str, v: Vec<Table>| {
            if !v.is_empty() {
                doc.insert(key.into(), Value::Array(v.into_iter().map(Value::Table).collect()));
            }
        };
        tables("material", self.materials.drain(..).map(|(_, t)| t).collect());
        tables("sphere", std::mem::take(&mut self.spheres));
        tables("mesh", std::mem::take(&mut self.meshes));
        tables("light", std::mem::take(&mut self.lights));
        if let Some(e) = self.environment.take() {
            doc.insert("environment".into(), Value::Table(e));
        }
        let body = toml::to_string(&doc).map_err(|e| Error::Parse {
            path: self.path.clone(),
            message: format!("cannot write the converted scene: {e}"),
        })?;
        Ok(format!(
            "# Converted by caustica from the Mitsuba scene {}\n{body}",
            self.path.display()
        ))
    }
}

/// A reflectance: a colour, or a texture and how it is read (its uv map as
/// caustica's `uv_transform`, see Converter::uv_map).
#[derive(Clone, Debug, PartialEq)]
enum Colour {
    Rgb([f64; 3]),
    Texture {
        path: PathBuf,
        uv_map: Option<[[f64; 3]; 2]>,
        nearest: bool,
        wrap: Option<String>,
        linear: bool,
    },
    Checkerboard {
        colours: [[f64; 3]; 2],
        uv_map: Option<[[f64; 3]; 2]>,
    },
}

impl Colour {
    /// Sets `albedo` in the material table `t` (and, for a texture, how it
    /// is read).
    fn put_albedo(&self, t: &mut Table) {
        let uv_map = match self {
            Colour::Rgb(c) => {
                t.insert("albedo".into(), vec3(*c));
                None
            }
            Colour::Texture {
                path,
                uv_map,
                nearest,
                wrap,
                linear,
            } => {
                t.insert("albedo".into(), Value::String(absolute(path)));
                if *linear {
                    t.insert("texture_linear".into(), Value::Boolean(true));
                }
                if *nearest {
                    t.insert("texture_filter".into(), "nearest".into());
                }
                if let Some(wrap) = wrap {
                    t.insert("texture_wrap".into(), wrap.as_str().into());
                }
                *uv_map
            }
            Colour::Checkerboard { colours, uv_map } => {
                let mut board = Table::new();
                board.insert(
                    "checkerboard".into(),
                    Value::Array(colours.iter().map(|&c| vec3(c)).collect()),
                );
                t.insert("albedo".into(), Value::Table(board));
                *uv_map
            }
        };
        if let Some(rows) = uv_map {
            t.insert(
                "uv_transform".into(),
                Value::Array(rows.iter().map(|&r| vec3(r)).collect()),
            );
        }
    }
}

fn vec3(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn matrix(m: DMat4) -> Value {
    let rows: Vec<DVec4> = (0..4).map(|r| m.row(r)).collect();
    Value::Array(
        rows.iter()
            .map(|r| Value::Array(r.to_array().iter().map(|&x| Value::Float(x)).collect()))
            .collect(),
    )
}

/// A path as an absolute string (the converted TOML may live elsewhere).
fn absolute(path: &Path) -> String {
    std::fs::canonicalize(path)
        .unwrap_or_else(|_| path.to_owned())
        .display()
        .to_string()
}

/// Degrees about x, then y, then z (caustica's `rotate`: R = Rz·Ry·Rx) of
/// a rotation matrix.
fn euler_xyz(r: DMat3) -> [f64; 3] {
    // R = Rz(c)·Ry(b)·Rx(a): r20 = −sin b.
    let m = |row: usize, col: usize| r.col(col)[row];
    let b = (-m(2, 0)).clamp(-1.0, 1.0).asin();
    let (a, c) = if m(2, 0).abs() < 1.0 - 1e-9 {
        (m(2, 1).atan2(m(2, 2)), m(1, 0).atan2(m(0, 0)))
    } else {
        // Gimbal lock: fold x into z.
        ((-m(1, 2)).atan2(m(1, 1)), 0.0)
    };
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_angles_rebuild_the_rotation() {
        for (a, b, c) in [
            (1.0f64, 1.0f64, 1.0f64),
            (10.0f64, 20.0, 30.0),
            (-70.0, 5.0, 170.0),
            (0.0, 90.0, 0.0),
            (45.0, -30.0, -120.0),
        ] {
            let r = DMat3::from_rotation_z(c.to_radians())
                * DMat3::from_rotation_y(b.to_radians())
                * DMat3::from_rotation_x(a.to_radians());
            let [x, y, z] = euler_xyz(r);
            let back = DMat3::from_rotation_z(z.to_radians())
                * DMat3::from_rotation_y(y.to_radians())
                * DMat3::from_rotation_x(x.to_radians());
            assert!(back.abs_diff_eq(r, 1e-9), "{a} {b} {c}: {x} {y} {z}");
        }
    }

    #[test]
    fn version_0_6_names_are_upgraded() {
        assert_eq!(snake_case("maxDepth"), "max_depth");
        assert_eq!(snake_case("intIOR"), "int_ior");
        assert_eq!(snake_case("toWorld"), "to_world");
        assert_eq!(snake_case("sampleCount"), "sample_count");
    }
}

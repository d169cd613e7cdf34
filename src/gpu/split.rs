//! The arrays that grow with a scene: the triangles, their shading records
//! and the BVH nodes. Each is held in `rgba32uint` 2D textures of 16-byte
//! texels (bound as read-only storage textures), not storage buffers: on lavapipe a storage load whose index
//! varies per lane inside a loop is a per-lane loop per 32-bit word, where
//! a texel fetch is an unrolled gather of whole texels, about ten times
//! cheaper for data in cache and two to three times for data past it
//! (`cargo run --release --example loads`; BENCHMARKS.md, issue 9). A
//! texture holds at most [`TEXEL_ROW`] x `max_texture_dimension_2d` texels
//! (a scene's binding cap may ask for fewer), so an array past that is
//! bound as up to [`MAX_WINDOWS`] windows of 2^shift records, one texture
//! each; the shader's accessors (`triangle_at`, `node_at`, `shading_at`,
//! generated here into the module `bindings`) pick the window by an
//! index's high bits. A scene whose arrays fit one texture each has no
//! window code at all.

use super::bindings::{self, Binding};
use super::constants::TEXEL_ROW;

/// Windows per array: with the record arrays ([`RECORDS`]) a scene binds
/// at most 22 storage textures, most scenes a handful (lavapipe allows 36
/// per stage, desktop GPUs far more; the device's limit is checked when
/// the textures are made).
pub const MAX_WINDOWS: u32 = 4;

/// The most records one window holds: 2^25, so node indices (packed with
/// a count under `LINK_SHIFT`) stay below 2^27 over four windows.
pub const MAX_WINDOW_RECORDS: u64 = 1 << 25;

/// The WGSL type every texel array is bound as.
pub const TEXEL_TEXTURE: &str = "texture_storage_2d<rgba32uint, read>";

/// The bytes one texture of a split array holds on a device whose 2D
/// textures are at most `max_dimension` texels high.
pub fn texture_bytes(max_dimension: u32) -> u64 {
    u64::from(TEXEL_ROW) * u64::from(max_dimension) * 16
}

/// How one array is bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Windows {
    /// How many bindings it takes (1: the whole array in one).
    pub count: u32,
    /// Records per window, as a power of two (31 when it is whole).
    pub shift: u32,
}

impl Windows {
    /// The windows of `records` records of `record` bytes when one window
    /// holds at most `max_binding` bytes and starts at a multiple of
    /// `alignment` records (a power of two).
    pub fn of(records: u64, record: u64, max_binding: u64, alignment: u64) -> Windows {
        let max_binding = max_binding.min(MAX_WINDOW_RECORDS * record);
        if records * record <= max_binding {
            return Windows { count: 1, shift: 31 };
        }
        // The largest power of two of records that fits one binding; at
        // least `alignment` of them, so every window starts aligned.
        let fit = (max_binding / record).max(1);
        let shift = (63 - fit.leading_zeros()).max(alignment.trailing_zeros()).min(31);
        Windows {
            count: records.div_ceil(1 << shift) as u32,
            shift,
        }
    }

    /// Records per window.
    pub fn records(&self) -> u64 {
        1 << self.shift
    }
}

/// An array that may be split: its first binding, the others in order,
/// and the override constant that gives the shader its windows' size.
pub struct SplitArray {
    pub first: Binding,
    pub rest: [Binding; 3],
    pub shift_constant: &'static str,
    /// The WGSL function that reads record i (generated: [`accessors`]).
    pub accessor: &'static str,
}

/// A record array held in one texture ([`bindings::Access::Texels`]) that
/// is never split (a texture holds 2^26 texels, far more than a scene has
/// materials, spheres, lights, emitters, placements, image texels or table
/// entries), and its accessor.
pub struct RecordArray {
    pub binding: Binding,
    pub accessor: &'static str,
}

/// The single-texture record arrays.
pub const RECORDS: [RecordArray; 10] = [
    RecordArray {
        binding: bindings::MATERIALS,
        accessor: "material_at",
    },
    RecordArray {
        binding: bindings::SPHERES,
        accessor: "sphere_at",
    },
    RecordArray {
        binding: bindings::LIGHTS,
        accessor: "light_at",
    },
    RecordArray {
        binding: bindings::EMITTERS,
        accessor: "emitter_at",
    },
    RecordArray {
        binding: bindings::INSTANCES,
        accessor: "instance_at",
    },
    RecordArray {
        binding: bindings::TEXTURES,
        accessor: "texture_at",
    },
    RecordArray {
        binding: bindings::ENV_TEXELS,
        accessor: "env_texel_at",
    },
    RecordArray {
        binding: bindings::ENV_CELLS,
        accessor: "env_cell_at",
    },
    // Words, four to a texel.
    RecordArray {
        binding: bindings::TEXELS,
        accessor: "image_texel_at",
    },
    RecordArray {
        binding: bindings::TABLES,
        accessor: "table_at",
    },
];

/// The struct `record` of types.wgsl by naga's reflection (parsed once):
/// its size in bytes and its members' offsets and types.
fn reflect(record: &str) -> (u32, Vec<(u32, naga::TypeInner)>) {
    use std::sync::OnceLock;
    static TYPES: OnceLock<naga::Module> = OnceLock::new();
    let module = TYPES.get_or_init(|| {
        let types: String = crate::specialise::module_text("types")
            .lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .map(|l| format!("{l}\n"))
            .collect();
        let source = format!("{}{types}", super::constants::wgsl());
        naga::front::wgsl::parse_str(&source).expect("types.wgsl parses")
    });
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(record))
        .unwrap_or_else(|| panic!("no struct {record} in types.wgsl"))
        .1;
    let naga::TypeInner::Struct { ref members, span } = ty.inner else {
        panic!("{record} is not a struct")
    };
    let members = members
        .iter()
        .map(|m| (m.offset, module.types[m.ty].inner.clone()))
        .collect();
    (span, members)
}

/// Texels (16 bytes each) per record of `record` (a struct or `vec4<f32>`).
pub fn texels_of(record: &str) -> u32 {
    if record == "vec4<f32>" {
        return 1;
    }
    let (span, _) = reflect(record);
    assert!(span % 16 == 0, "{record}: {span} bytes is not whole texels");
    span / 16
}

/// The WGSL expression building a `record` from its texels `t0`, `t1`, ...:
/// each member from the words at its offset, bitcast to its type.
pub fn decoder(record: &str) -> String {
    if record == "vec4<f32>" {
        return "bitcast<vec4<f32>>(t0)".into();
    }
    let word = |k: u32| format!("t{}.{}", k / 4, ["x", "y", "z", "w"][(k % 4) as usize]);
    let fields: Vec<String> = reflect(record)
        .1
        .into_iter()
        .map(|(offset, inner)| {
            let k = offset / 4;
            let (n, scalar) = match inner {
                naga::TypeInner::Scalar(s) => (1, s),
                naga::TypeInner::Vector { size, scalar } => (size as u32, scalar),
                other => panic!("{record}: a member of type {other:?} has no texel decoding"),
            };
            assert_eq!(scalar.width, 4, "{record}: 32-bit members only");
            let bits = if n == 1 {
                word(k)
            } else if k % 4 + n <= 4 {
                // Within one texel: a swizzle.
                format!("t{}.{}", k / 4, &"xyzw"[(k % 4) as usize..(k % 4 + n) as usize])
            } else {
                format!("vec{n}<u32>({})", (k..k + n).map(word).collect::<Vec<_>>().join(", "))
            };
            let ty = match scalar.kind {
                naga::ScalarKind::Uint => return bits,
                naga::ScalarKind::Float => "f32",
                naga::ScalarKind::Sint => "i32",
                other => panic!("{record}: {other:?} members have no texel decoding"),
            };
            if n == 1 {
                format!("bitcast<{ty}>({bits})")
            } else {
                format!("bitcast<vec{n}<{ty}>>({bits})")
            }
        })
        .collect();
    format!("{record}({})", fields.join(", "))
}

/// `fn NAME_in(t, j)`: record j of `record` from texture `t`.
fn fetch_function(name: &str, record: &str) -> String {
    let texels = texels_of(record);
    let mut f = format!("fn {name}_in(t: {TEXEL_TEXTURE}, j: u32) -> {record} {{\n");
    f.push_str(&format!("    let k = {texels}u * j;\n"));
    for c in 0..texels {
        f.push_str(&format!("    let t{c} = texel_at(t, k + {c}u);\n"));
    }
    f.push_str(&format!("    return {};\n}}\n", decoder(record)));
    f
}

impl RecordArray {
    /// Its accessor (`fn material_at(i: u32) -> Material`) when `bindings`
    /// declare it.
    pub fn accessor(&self, bindings: &[&Binding]) -> Option<String> {
        if !bindings.iter().any(|d| d.number == self.binding.number) {
            return None;
        }
        let (name, record) = (self.accessor, self.binding.ty);
        if record == "u32" || record == "f32" {
            // Word i: component i mod 4 of texel i / 4.
            let word = format!("texel_at({}, i >> 2u)[i & 3u]", self.binding.name);
            let value = if record == "u32" {
                word
            } else {
                format!("bitcast<f32>({word})")
            };
            return Some(format!("fn {name}(i: u32) -> {record} {{\n    return {value};\n}}\n"));
        }
        Some(format!(
            "{}fn {name}(i: u32) -> {record} {{\n    return {name}_in({}, i);\n}}\n",
            fetch_function(name, record),
            self.binding.name
        ))
    }
}

/// The three, in the order of [`crate::specialise::Features::windows`].
pub const ARRAYS: [SplitArray; 3] = [
    SplitArray {
        first: bindings::TRIANGLES,
        rest: [bindings::TRIANGLES_1, bindings::TRIANGLES_2, bindings::TRIANGLES_3],
        shift_constant: "TRIANGLE_WINDOW_SHIFT",
        accessor: "triangle_at",
    },
    SplitArray {
        first: bindings::NODES,
        rest: [bindings::NODES_1, bindings::NODES_2, bindings::NODES_3],
        shift_constant: "NODE_WINDOW_SHIFT",
        accessor: "node_at",
    },
    SplitArray {
        first: bindings::SHADING,
        rest: [bindings::SHADING_1, bindings::SHADING_2, bindings::SHADING_3],
        shift_constant: "SHADING_WINDOW_SHIFT",
        accessor: "shading_at",
    },
];

impl SplitArray {
    /// The WGSL accessor of this array (`fn triangle_at(i: u32) ->
    /// Triangle`) for a kernel that declares `bindings` (its windows among
    /// them): record i's texels fetched from the one texture when it is
    /// whole, else from the window picked by the index's high bits (a
    /// helper takes the window's texture as its argument). `None` when the
    /// kernel does not bind the array.
    pub fn accessor(&self, bindings: &[&Binding]) -> Option<String> {
        let declared = |b: &Binding| bindings.iter().any(|d| d.number == b.number);
        if !declared(&self.first) {
            return None;
        }
        let record = self.first.ty;
        let name = self.accessor;
        let windows: Vec<&Binding> = std::iter::once(&self.first)
            .chain(self.rest.iter().take_while(|b| declared(b)))
            .collect();
        let fetch = fetch_function(name, record);
        let mut body = String::new();
        if windows.len() == 1 {
            body.push_str(&format!("    return {name}_in({}, i);\n", self.first.name));
        } else {
            let shift = self.shift_constant;
            body.push_str(&format!(
                "    let j = i & ((1u << {shift}) - 1u);\n    let window = i >> {shift};\n"
            ));
            for (k, b) in windows.iter().enumerate().skip(1).rev() {
                body.push_str(&format!(
                    "    if window == {k}u {{\n        return {name}_in({}, j);\n    }}\n",
                    b.name
                ));
            }
            body.push_str(&format!("    return {name}_in({}, j);\n", self.first.name));
        }
        Some(format!("{fetch}fn {name}(i: u32) -> {record} {{\n{body}}}\n"))
    }
}

/// The accessors of every texel array a kernel with `bindings` declares.
pub fn accessors(bindings: &[&Binding]) -> String {
    let mut out = String::from("// Generated by src/gpu/split.rs: the texel arrays' accessors.\n");
    let functions: Vec<String> = ARRAYS
        .iter()
        .filter_map(|a| a.accessor(bindings))
        .chain(RECORDS.iter().filter_map(|r| r.accessor(bindings)))
        .collect();
    if !functions.is_empty() {
        out.push_str(&format!(
            "// Texel k of a texel array's texture: rows of TEXEL_ROW texels.\n\
             fn texel_at(t: {TEXEL_TEXTURE}, k: u32) -> vec4<u32> {{\n    \
             return textureLoad(t, vec2<u32>(k & (TEXEL_ROW - 1u), k >> TEXEL_ROW_SHIFT));\n}}\n"
        ));
    }
    for f in functions {
        out.push_str(&f);
    }
    out
}

/// For a binding, the array it is a window of and which window (0: the
/// array's first binding); `None` for a binding that is never split.
pub fn window_of(binding: &Binding) -> Option<(usize, u32)> {
    ARRAYS.iter().enumerate().find_map(|(a, array)| {
        if array.first.number == binding.number {
            return Some((a, 0));
        }
        array
            .rest
            .iter()
            .position(|b| b.number == binding.number)
            .map(|k| (a, k as u32 + 1))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::*;

    /// Every texel array's record takes whole texels, as many as its `Gpu*`
    /// mirror's bytes (the host uploads the mirrors' bytes).
    #[test]
    fn texel_records_match_their_mirrors() {
        let sizes = [
            ("Triangle", std::mem::size_of::<GpuTriangle>()),
            ("BvhNode", std::mem::size_of::<GpuBvhNode>()),
            ("TriangleShading", std::mem::size_of::<GpuTriangleShading>()),
            ("Material", std::mem::size_of::<GpuMaterial>()),
            ("Sphere", std::mem::size_of::<GpuSphere>()),
            ("PointLight", std::mem::size_of::<GpuPointLight>()),
            ("Emitter", std::mem::size_of::<GpuEmitter>()),
            ("Instance", std::mem::size_of::<GpuInstance>()),
            ("Texture", std::mem::size_of::<GpuTexture>()),
            ("vec4<f32>", 16),
            ("EnvCell", std::mem::size_of::<GpuEnvCell>()),
        ];
        let arrays: Vec<&str> = ARRAYS
            .iter()
            .map(|a| a.first.ty)
            .chain(RECORDS.iter().map(|r| r.binding.ty))
            .filter(|ty| *ty != "u32" && *ty != "f32")
            .collect();
        assert_eq!(arrays.len(), sizes.len());
        for (record, bytes) in sizes {
            assert!(arrays.contains(&record), "{record}");
            assert_eq!(texels_of(record) as usize * 16, bytes, "{record}");
        }
    }

    /// Members come from the words at their offsets, bitcast to their types
    /// (a vector within one texel as a swizzle).
    #[test]
    fn decoders_read_each_member_at_its_offset() {
        assert_eq!(
            decoder("Triangle"),
            "Triangle(bitcast<vec3<f32>>(t0.xyz), t0.w, bitcast<vec3<f32>>(t1.xyz), t1.w, bitcast<vec3<f32>>(t2.xyz), t2.w)"
        );
        assert_eq!(
            decoder("Emitter"),
            "Emitter(t0.x, t0.y, bitcast<f32>(t0.z), bitcast<f32>(t0.w), t1.x, bitcast<f32>(t1.y), t1.z, t1.w)"
        );
        assert_eq!(
            decoder("Instance"),
            "Instance(bitcast<vec4<f32>>(t0.xyzw), bitcast<vec4<f32>>(t1.xyzw), bitcast<vec4<f32>>(t2.xyzw), \
             bitcast<vec4<f32>>(t3.xyzw), bitcast<vec4<f32>>(t4.xyzw), bitcast<vec4<f32>>(t5.xyzw), t6.x, t6.y, t6.z, t6.w)"
        );
    }

    #[test]
    fn windows_cover_the_array_and_fit_a_binding() {
        // 3.5M triangles of 48 bytes under 128 MiB: 2^21 per window, 2.
        let w = Windows::of(3_500_000, 48, 128 << 20, 256);
        assert_eq!(w, Windows { count: 2, shift: 21 });
        assert!(w.records() * 48 <= 128 << 20);
        assert_eq!(Windows::of(1000, 48, 128 << 20, 256), Windows { count: 1, shift: 31 });
        // A tiny forced limit still gives aligned windows: 256 records.
        let w = Windows::of(3674, 48, 4096, 256);
        assert_eq!(w, Windows { count: 15, shift: 8 });
        for records in [1u64, 255, 256, 257, 100_000] {
            for max in [12_288u64, 65_536, 1 << 20] {
                let w = Windows::of(records, 80, max, 256);
                assert!(w.count as u64 * w.records() >= records);
                assert!(w.count == 1 || (w.records() * 80).is_multiple_of(256));
                assert!(w.count == 1 || w.records() * 80 <= max.max(256 * 80));
            }
        }
    }

    #[test]
    fn every_window_binding_is_known() {
        for (a, array) in ARRAYS.iter().enumerate() {
            assert_eq!(window_of(&array.first), Some((a, 0)));
            for (k, b) in array.rest.iter().enumerate() {
                assert_eq!(window_of(b), Some((a, k as u32 + 1)));
            }
        }
        assert_eq!(window_of(&bindings::MATERIALS), None);
    }
}

//! Arrays past one storage binding. A device binds at most
//! `max_storage_buffer_binding_size` bytes per binding (128 MiB on
//! lavapipe, and wgpu's default elsewhere) but holds far larger buffers
//! (2 GiB on lavapipe). The arrays that grow with a scene, the triangles,
//! their shading records and the BVH nodes, are each uploaded as one buffer
//! and bound as up to [`MAX_WINDOWS`] windows of 2^shift records; the
//! shader's accessors (`triangle_at`, `node_at`, `shading_at` in
//! shaders/lib/scene.wgsl) pick the window by an index's high bits. A scene
//! whose arrays fit one binding binds them whole, and its shader has no
//! window code at all.

use super::bindings::{self, Binding};

/// Windows per array: lavapipe allows 32 storage buffers per shader stage,
/// and the trace kernel's other bindings take up to 19 of them.
pub const MAX_WINDOWS: u32 = 4;

/// How one array is bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Windows {
    /// How many bindings it takes (1: the whole array in one).
    pub count: u32,
    /// Records per window, as a power of two (31 when it is whole).
    pub shift: u32,
}

impl Windows {
    /// The windows of `records` records of `record` bytes under a binding
    /// size of `max_binding` bytes whose offsets must be multiples of
    /// `alignment` (a power of two up to 256 in wgpu).
    pub fn of(records: u64, record: u64, max_binding: u64, alignment: u64) -> Windows {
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
}

/// The three, in the order of [`crate::specialise::Features::windows`].
pub const ARRAYS: [SplitArray; 3] = [
    SplitArray {
        first: bindings::TRIANGLES,
        rest: [bindings::TRIANGLES_1, bindings::TRIANGLES_2, bindings::TRIANGLES_3],
        shift_constant: "TRIANGLE_WINDOW_SHIFT",
    },
    SplitArray {
        first: bindings::NODES,
        rest: [bindings::NODES_1, bindings::NODES_2, bindings::NODES_3],
        shift_constant: "NODE_WINDOW_SHIFT",
    },
    SplitArray {
        first: bindings::SHADING,
        rest: [bindings::SHADING_1, bindings::SHADING_2, bindings::SHADING_3],
        shift_constant: "SHADING_WINDOW_SHIFT",
    },
];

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

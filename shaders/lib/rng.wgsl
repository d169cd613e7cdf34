// Random numbers. Every (pixel, sample index, seed) triple starts its own
// stream, so an image depends only on the seed and the sample count, not on
// how samples were split into dispatches.

// PCG-RXS-M-XS hash: Jarzynski & Olano, "Hash Functions for GPU Rendering",
// JCGT 9(3), 2020 (their recommended 32-bit hash).
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

struct Rng {
    state: u32,
}

fn rng_new(pixel: u32, sample: u32, seed: u32) -> Rng {
    return Rng(pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed))));
}

// Uniform in [0, 1): a PCG step, top 24 bits (exactly representable).
fn rand(rng: ptr<function, Rng>) -> f32 {
    (*rng).state = (*rng).state * 747796405u + 2891336453u;
    let s = (*rng).state;
    let word = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return f32(((word >> 22u) ^ word) >> 8u) * (1.0 / 16777216.0);
}

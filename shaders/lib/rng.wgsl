// Random numbers for one sample. Every (pixel, sample index, seed) triple
// starts its own sampler, so an image depends only on the seed and the
// sample count, not on how samples were split into dispatches.
//
// SAMPLER_SOBOL (the default): the first SOBOL_SLOTS requests of a sample
// (the pixel position, then the first bounces) are Owen-scrambled Sobol
// points, one 2D Sobol pattern per request, "padded" (Burley, "Practical
// Hash-based Owen Scrambling", JCGT 9(4), 2020): each request shuffles the
// sample index with its own nested uniform scramble, so requests are
// decorrelated while each stays stratified over a pixel's samples. The even
// and odd samples (the two half streams of src/metrics.rs) are two
// sequences with seeds of their own, so the two estimates stay independent.
// Later requests, and every request with SAMPLER_INDEPENDENT, come from PCG.

#import constants

override SAMPLER: u32 = 1u;
// Requests (1D or 2D) per sample answered by Sobol points: the pixel
// position and about three bounces; later bounces carry little of the
// variance a low-discrepancy pattern can remove.
const SOBOL_SLOTS: u32 = 8u;

// PCG-RXS-M-XS hash: Jarzynski & Olano, "Hash Functions for GPU Rendering",
// JCGT 9(3), 2020 (their recommended 32-bit hash).
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

struct Rng {
    // PCG state (independent numbers).
    state: u32,
    // Index of the sample in its half stream.
    index: u32,
    // Scramble seed of this pixel's half stream.
    scramble: u32,
    // Requests answered so far.
    slot: u32,
}

fn rng_new(pixel: u32, sample: u32, seed: u32) -> Rng {
    let state = pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed)));
    // Half stream `sample & 1`, index `sample >> 1` within it.
    let scramble = pcg_hash(pixel ^ pcg_hash((sample & 1u) ^ pcg_hash(seed ^ 0x9e3779b9u)));
    return Rng(state, sample >> 1u, scramble, 0u);
}

// The next PCG number: a step, the top 24 bits (exactly representable).
fn pcg_next(rng: ptr<function, Rng>) -> f32 {
    (*rng).state = (*rng).state * 747796405u + 2891336453u;
    let s = (*rng).state;
    let word = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return f32(((word >> 22u) ^ word) >> 8u) * (1.0 / 16777216.0);
}

// Burley's Laine-Karras-style permutation (his laine_karras_permutation):
// bit k of the result depends only on bits 0..k of x (the constants are
// even, so each step is a bijection), so applied to bit-reversed values it
// is a nested uniform (Owen) scramble.
fn laine_karras(x: u32, seed: u32) -> u32 {
    var v = x + seed;
    v ^= v * 0x6c50b47cu;
    v ^= v * 0xb82f1e52u;
    v ^= v * 0xc7afe638u;
    v ^= v * 0x8d22f6e6u;
    return v;
}

// The second Sobol dimension's generator matrix is Pascal's triangle mod 2:
// bit i of the (bit-reversed) point is the parity of the index bits j whose
// positions contain i's (Lucas' theorem). That sum over supersets takes five
// masked shifts; no loop, no direction-number table.
fn sobol_pascal(x: u32) -> u32 {
    var y = x;
    y ^= (y >> 1u) & 0x55555555u;
    y ^= (y >> 2u) & 0x33333333u;
    y ^= (y >> 4u) & 0x0f0f0f0fu;
    y ^= (y >> 8u) & 0x00ff00ffu;
    y ^= (y >> 16u) & 0x0000ffffu;
    return y;
}

fn unit_float(bits: u32) -> f32 {
    return f32(bits >> 8u) * (1.0 / 16777216.0);
}

// The 2D Owen-scrambled Sobol point of this sample for request `slot`:
// the index shuffled (nested uniform scramble: an aligned block of 2^m
// indices maps to an aligned block, so every prefix of 2^m samples stays a
// (0,m,2)-net), then Sobol dimensions 0 (van der Corput: the index bits
// reversed) and 1, each Owen-scrambled. Scrambling the bit-reversed value
// and reversing back is Burley's nested_uniform_scramble; the Sobol values
// are bit reversals already, so one reversal each is saved.
fn sobol_2d(rng: ptr<function, Rng>, slot: u32) -> vec2<f32> {
    let seed = pcg_hash((*rng).scramble ^ (slot * 0x68bc21ebu));
    let seed_x = pcg_hash(seed ^ 0x02e5be93u);
    let seed_y = pcg_hash(seed ^ 0x967a889bu);
    let index = reverseBits(laine_karras(reverseBits((*rng).index), seed));
    let x = reverseBits(laine_karras(index, seed_x));
    let y = reverseBits(laine_karras(sobol_pascal(index), seed_y));
    return vec2<f32>(unit_float(x), unit_float(y));
}

// Two uniform numbers in [0, 1) for one 2D decision (a pixel position, a
// direction).
fn rand2(rng: ptr<function, Rng>) -> vec2<f32> {
    let slot = (*rng).slot;
    (*rng).slot = slot + 1u;
    if SAMPLER == SAMPLER_SOBOL && slot < SOBOL_SLOTS {
        return sobol_2d(rng, slot);
    }
    let u = pcg_next(rng);
    return vec2<f32>(u, pcg_next(rng));
}

// One uniform number in [0, 1) (Russian roulette, reflect or refract): the
// first coordinate of a 2D request.
fn rand(rng: ptr<function, Rng>) -> f32 {
    let slot = (*rng).slot;
    (*rng).slot = slot + 1u;
    if SAMPLER == SAMPLER_SOBOL && slot < SOBOL_SLOTS {
        return sobol_2d(rng, slot).x;
    }
    return pcg_next(rng);
}

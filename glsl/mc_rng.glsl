// mc_rng.glsl — per-pixel random numbers for the Monte Carlo reference (PCG, O'Neill 2014;
// the hash is the "pcg" of Jarzynski & Olano 2020). One stream per pixel and frame seed.

uint mc_rng_state;

uint pcg_hash(uint v) {
    uint s = v * 747796405u + 2891336453u;
    uint w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

// Seed from the pixel and a 32-bit frame seed (distinct seeds give independent streams).
void rng_seed(uvec2 pixel, uint seed) {
    mc_rng_state = pcg_hash(pcg_hash(pcg_hash(seed) ^ pixel.x) + pixel.y * 0x9E3779B9u);
}

float rand1() {
    mc_rng_state = mc_rng_state * 747796405u + 2891336453u;
    uint s = mc_rng_state;
    uint w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return float(((w >> 22u) ^ w) >> 8u) * (1.0 / 16777216.0);  // [0, 1)
}

vec2 rand2() { return vec2(rand1(), rand1()); }

// noise.glsl: hashing and 2-D value noise on the surface uv (thesis §6.4).
//
// Pure functions, no globals. Bit-exact twins in hairpass/shading.py (hash_u32, hash01, value_noise),
// which the tests compare at many points.
//
//   hp_hash(x)        Chris Wellons' "lowbias32" integer hash (uint -> uint, full avalanche).
//   hp_hash01(h)      the top 24 bits of a hash as a float in [0, 1).
//   hp_cell_value(c, seed)  one uniform value in [0, 1) per integer lattice cell c, per seed.
//   hp_value_noise(p, seed) value noise: the four cell values around p blended with the quintic
//                     fade 6t^5 - 15t^4 + 10t^3 (C2 across cells). Range [0, 1], mean 1/2.
//                     One lattice cell per unit of p: p = uv * frequency gives `frequency` cells per
//                     unit of uv.
#ifndef HP_NOISE_GLSL
#define HP_NOISE_GLSL

uint hp_hash(uint x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

float hp_hash01(uint h) {
    return float(h >> 8) * (1.0 / 16777216.0);
}

float hp_cell_value(ivec2 c, uint seed) {
    return hp_hash01(hp_hash(uint(c.x) ^ hp_hash(uint(c.y) ^ hp_hash(seed))));
}

float hp_value_noise(vec2 p, uint seed) {
    vec2 i = floor(p);
    vec2 f = p - i;
    ivec2 c = ivec2(i);
    vec2 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    float a = hp_cell_value(c, seed);
    float b = hp_cell_value(c + ivec2(1, 0), seed);
    float d = hp_cell_value(c + ivec2(0, 1), seed);
    float e = hp_cell_value(c + ivec2(1, 1), seed);
    return mix(mix(a, b, u.x), mix(d, e, u.x), u.y);
}

#endif

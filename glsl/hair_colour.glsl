// hair_colour.glsl: the colour of a hair at a point (thesis §6.4 "Colour").
//
//   base      = mix(root_colour, tip_colour, v)                 v = 0 at the root, 1 at the tip
//   noise     = (1 + w_lo (2 n(uv f_lo, seed_lo) - 1)) (1 + w_hi (2 n(uv f_hi, seed_hi) - 1))
//   variation = 1 + r_c (2 r - 1)                               r: the hair's own random in [0, 1)
//   colour    = base * noise * variation
//
// n is the value noise of noise.glsl on the SURFACE uv at the hair's root (so a hair has one noise
// value along its length, and neighbouring hairs share the low frequency): the thesis' two noise
// frequencies, "one high (changes from hair to hair), one low (vast areas the same)". Each factor is
// the mix, weighted by w, of 1 and 2n: a noise colour whose mean is the user's colour, so the weights
// change the spread, not the average. Weights in [0, 1] keep every factor >= 0.
// Seeds: seed_lo = 2 seed, seed_hi = 2 seed + 1 (independent lattices).
//
// numpy twins: hairpass.shading.colour_noise, hair_colour.
#ifndef HP_HAIR_COLOUR_GLSL
#define HP_HAIR_COLOUR_GLSL

#include "noise.glsl"

// The two-frequency noise factor at surface uv: freq = (f_lo, f_hi) cells per unit uv,
// weight = (w_lo, w_hi) in [0, 1].
float hp_colour_noise(vec2 uv, vec2 freq, vec2 weight, uint seed) {
    float lo = hp_value_noise(uv * freq.x, 2u * seed);
    float hi = hp_value_noise(uv * freq.y, 2u * seed + 1u);
    return (1.0 + weight.x * (2.0 * lo - 1.0)) * (1.0 + weight.y * (2.0 * hi - 1.0));
}

// The per-hair variation factor 1 + amount (2 r - 1), r in [0, 1), amount in [0, 1].
float hp_hair_variation(float r, float amount) {
    return 1.0 + amount * (2.0 * r - 1.0);
}

vec3 hp_hair_colour_at(vec3 root_colour, vec3 tip_colour, float v, vec2 uv, float r,
                       vec2 freq, vec2 weight, uint seed, float variation) {
    vec3 base = mix(root_colour, tip_colour, clamp(v, 0.0, 1.0));
    return base * hp_colour_noise(uv, freq, weight, seed) * hp_hair_variation(r, variation);
}

#endif

// hair_colour.glsl: the colour of a hair at a point (thesis §6.4 "Colour").
//
//   base      = mix(root_colour, tip_colour, v)                 v = 0 at the root, 1 at the tip
//   noise_f   = mix(root_colour, tip_colour, n_f)               n_f = n(uv f_f, seed_f) in [0, 1]: a noise colour
//   colour    = mix(mix(base, noise_lo, w_lo), noise_hi, w_hi) * variation
//   variation = 1 + r_c (2 r - 1)                               r: the hair's own random in [0, 1)
//
// The thesis: "These noise functions create colour that is then mixed with hair colour defined by the
// user. The mix is weighted by user defined shader parameters." Each frequency's noise makes a colour
// from the user's own root -> tip palette (the noise value picks where along it), mixed into the hair's
// colour at that frequency's weight: patches and hair-to-hair variation in the groom's hues, never a
// colour the groom does not have. n is the value noise of noise.glsl on the SURFACE uv at the hair's
// root (so a hair has one noise value along its length, and neighbouring hairs share the low
// frequency): "one high (changes from hair to hair), one low (vast areas the same)". Weights 0 leave the
// root -> tip blend; weights in [0, 1] keep the colour inside the palette's span.
// Seeds: seed_lo = 2 seed, seed_hi = 2 seed + 1 (independent lattices).
//
// Along a hair the colour is affine in v, so the renderer computes it per hair (its root and tip
// colours, hairpass.render.ribbons.pack) and blends those per fragment.
// numpy twins: hairpass.shading.colour_noise, hair_colour_at.
#ifndef HP_HAIR_COLOUR_GLSL
#define HP_HAIR_COLOUR_GLSL

#include "noise.glsl"

// The two noise values (low, high) at surface uv: freq = (f_lo, f_hi) cells per unit uv.
vec2 hp_colour_noise(vec2 uv, vec2 freq, uint seed) {
    return vec2(hp_value_noise(uv * freq.x, 2u * seed), hp_value_noise(uv * freq.y, 2u * seed + 1u));
}

// The per-hair variation factor 1 + amount (2 r - 1), r in [0, 1), amount in [0, 1].
float hp_hair_variation(float r, float amount) {
    return 1.0 + amount * (2.0 * r - 1.0);
}

// weight = (w_lo, w_hi) in [0, 1]
vec3 hp_hair_colour_at(vec3 root_colour, vec3 tip_colour, float v, vec2 uv, float r,
                       vec2 freq, vec2 weight, uint seed, float variation) {
    vec2 n = hp_colour_noise(uv, freq, seed);
    vec3 c = mix(root_colour, tip_colour, clamp(v, 0.0, 1.0));
    c = mix(c, mix(root_colour, tip_colour, n.x), weight.x);
    c = mix(c, mix(root_colour, tip_colour, n.y), weight.y);
    return c * hp_hair_variation(r, variation);
}

#endif

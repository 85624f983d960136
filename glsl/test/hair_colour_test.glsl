#version 430
// in: (root, v), (tip, r), (uv, freq), (weight, seed bits, variation); out: (colour, low noise), (high noise)
#define HP_IN 4
#define HP_OUT 2
#include "test/harness.glsl"
#include "hair_colour.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0), b = hp_input(i, 1), c = hp_input(i, 2), d = hp_input(i, 3);
    uint seed = floatBitsToUint(d.z);
    vec3 col = hp_hair_colour_at(a.rgb, b.rgb, a.w, c.xy, b.w, c.zw, d.xy, seed, d.w);
    vec2 n = hp_colour_noise(c.xy, c.zw, seed);
    hp_output(i, 0, vec4(col, n.x));
    hp_output(i, 1, vec4(n.y));
}

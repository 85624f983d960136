#version 430
// in: (P, light index), (N, 0), (uv, 0, 0); out: (shaded skin, 0), (albedo, 0)
#define HP_IN 3
#define HP_OUT 2
#include "test/harness.glsl"
#include "skin_shading.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0), b = hp_input(i, 1), c = hp_input(i, 2);
    hp_output(i, 0, vec4(hp_shade_skin(a.xyz, b.xyz, c.xy, int(a.w)), 0.0));
    hp_output(i, 1, vec4(hp_skin_albedo(c.xy), 0.0));
}

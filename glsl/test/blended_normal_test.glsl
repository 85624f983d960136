#version 430
// in: T, S, L; out: (N_blend, stand weight), (N_cylinder, blended diffuse)
#define HP_IN 3
#define HP_OUT 2
#include "test/harness.glsl"
#include "blended_normal.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec3 T = hp_input(i, 0).xyz, S = hp_input(i, 1).xyz, L = hp_input(i, 2).xyz;
    hp_output(i, 0, vec4(hp_blended_normal(T, S, L), hp_stand_weight(T, S)));
    hp_output(i, 1, vec4(hp_cylinder_normal(T, L, S), hp_blended_diffuse(T, S, L)));
}

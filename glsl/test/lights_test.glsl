#version 430
// in: (P, light index); out: (L, cone factor), (radiance, 0)
#define HP_IN 1
#define HP_OUT 2
#include "test/harness.glsl"
#include "lights.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0);
    int l = int(a.w);
    vec3 L = hp_light_dir(l, a.xyz);
    hp_output(i, 0, vec4(L, hp_light_cone_factor(l, L)));
    hp_output(i, 1, vec4(hp_light_radiance(l, a.xyz, L), 0.0));
}

#version 430
// in: T (w: exponent p), L, E, N (w: shift s); out: (spec, cone cosine, kk diffuse, shifted spec), T'
#define HP_IN 4
#define HP_OUT 2
#include "test/harness.glsl"
#include "kajiya_kay.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 T = hp_input(i, 0), L = hp_input(i, 1), E = hp_input(i, 2), N = hp_input(i, 3);
    vec3 Ts = hp_shift_tangent(T.xyz, N.xyz, N.w);
    hp_output(i, 0, vec4(hp_kk_specular(T.xyz, L.xyz, E.xyz, T.w), hp_kk_cone_cosine(T.xyz, L.xyz, E.xyz),
                         hp_kk_diffuse(T.xyz, L.xyz), hp_kk_specular(Ts, L.xyz, E.xyz, T.w)));
    hp_output(i, 1, vec4(Ts, 0.0));
}

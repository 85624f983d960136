#version 430
// in: (P, v), (T, rand), (S, light index), (uv, 0, 0), root, tip; out: colour, diffuse, specular, E
// (E from hp_hair_sample, i.e. from the hp_eye_position uniform)
#define HP_IN 6
#define HP_OUT 4
#include "test/harness.glsl"
#include "hair_shading.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0), b = hp_input(i, 1), c = hp_input(i, 2), d = hp_input(i, 3);
    HairSample s = hp_hair_sample(a.xyz, b.xyz, a.w, c.xyz, d.xy, b.w,
                                  hp_input(i, 4).rgb, hp_input(i, 5).rgb);
    vec3 diffuse, specular;
    hp_shade_hair(s, int(c.w), diffuse, specular);
    hp_output(i, 0, vec4(hp_hair_colour(s), 0.0));
    hp_output(i, 1, vec4(diffuse, 0.0));
    hp_output(i, 2, vec4(specular, 0.0));
    hp_output(i, 3, vec4(s.E, 0.0));
}

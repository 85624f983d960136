// render_hair.glsl: one hair's record in the renderer's hair texture, and its cubic Bezier.
//
// The host (hairpass/render/ribbons.py) packs each hair into HP_TEXELS_PER_HAIR RGBA32F texels of a
// 2-D texture, HP_HAIRS_PER_ROW hairs per row (a texture, not an SSBO: llvmpipe caps one SSBO at
// 128 MiB, and 3 M hairs need ~340 MiB):
//   texel 0..3  P0..P3 xyz; P0.w = surface u, P1.w = surface v, P2.w = rand, P3.w = the hair's group
//               (its index among the scene's [[hair]] groups; 0 for one [hair])
//   texel 4     root width, tip width, root opacity, tip opacity   (opacity x [hair] opacity)
//   texel 5     root colour rgb, shift offset   (the colours shaded: the `colour` pass at the root and
//   texel 6     tip colour rgb, kd map factor     the tip; the shift offset and map factors per hair:
//   texel 7     surface normal xyz, ks map factor  hairpass.shading.per_hair, HpHair's "shaded" fields)
#ifndef HP_RENDER_HAIR_GLSL
#define HP_RENDER_HAIR_GLSL

#define HP_TEXELS_PER_HAIR 8

uniform sampler2D hp_hairs;

struct HpHair {
    vec3 P[4];
    vec2 width;        // root, tip (world units)
    vec2 opacity;      // root, tip
    vec3 root_colour;
    vec3 tip_colour;
    vec3 surface_normal;
    vec2 surface_uv;
    float rand;
    float shift_offset;   // shaded per hair on the host: hp_shift_offset
    float kd_factor;      // the diffuse map's factor at the root
    float ks_factor;      // the ks map's factor at the root
    uint group;           // the [[hair]] group it belongs to (shading, mattes, lit layers)
};

ivec2 hp_hair_texel(uint id, int k) {
    return ivec2(int(id % uint(HP_HAIRS_PER_ROW)) * HP_TEXELS_PER_HAIR + k, int(id / uint(HP_HAIRS_PER_ROW)));
}

HpHair hp_fetch_hair(uint id) {
    HpHair h;
    vec4 t0 = texelFetch(hp_hairs, hp_hair_texel(id, 0), 0);
    vec4 t1 = texelFetch(hp_hairs, hp_hair_texel(id, 1), 0);
    vec4 t2 = texelFetch(hp_hairs, hp_hair_texel(id, 2), 0);
    vec4 t3 = texelFetch(hp_hairs, hp_hair_texel(id, 3), 0);
    vec4 t4 = texelFetch(hp_hairs, hp_hair_texel(id, 4), 0);
    h.P[0] = t0.xyz; h.P[1] = t1.xyz; h.P[2] = t2.xyz; h.P[3] = t3.xyz;
    h.surface_uv = vec2(t0.w, t1.w);
    h.rand = t2.w;
    h.group = uint(t3.w);
    h.width = t4.xy;
    h.opacity = t4.zw;
    vec4 t5 = texelFetch(hp_hairs, hp_hair_texel(id, 5), 0);
    vec4 t6 = texelFetch(hp_hairs, hp_hair_texel(id, 6), 0);
    vec4 t7 = texelFetch(hp_hairs, hp_hair_texel(id, 7), 0);
    h.root_colour = t5.rgb;
    h.tip_colour = t6.rgb;
    h.surface_normal = t7.xyz;
    h.shift_offset = t5.w;
    h.kd_factor = t6.w;
    h.ks_factor = t7.w;
    return h;
}

#ifdef HP_C_MOTION
// The same hair on the next frame (its control points: HP_TEXELS_NEXT texels a hair, xyz), for the
// motion layer: hairpass/render/ribbons.py MotionTexture.
#define HP_TEXELS_NEXT 4
uniform sampler2D hp_hairs_next;

void hp_fetch_next_cvs(uint id, out vec3 P[4]) {
    ivec2 at = ivec2(int(id % uint(HP_HAIRS_PER_ROW)) * HP_TEXELS_NEXT, int(id / uint(HP_HAIRS_PER_ROW)));
    for (int k = 0; k < 4; ++k) P[k] = texelFetch(hp_hairs_next, at + ivec2(k, 0), 0).xyz;
}
#endif

// Only the control points (the ribbon pass needs nothing else until it emits).
void hp_fetch_cvs(uint id, out vec3 P[4]) {
    for (int k = 0; k < 4; ++k) P[k] = texelFetch(hp_hairs, hp_hair_texel(id, k), 0).xyz;
}

// Cubic Bezier point and exact derivative dB/dt at t (Bernstein form).
vec3 hp_bezier(vec3 P[4], float t) {
    float s = 1.0 - t;
    return s * s * s * P[0] + 3.0 * s * s * t * P[1] + 3.0 * s * t * t * P[2] + t * t * t * P[3];
}

vec3 hp_bezier_d(vec3 P[4], float t) {
    float s = 1.0 - t;
    return 3.0 * (s * s * (P[1] - P[0]) + 2.0 * s * t * (P[2] - P[1]) + t * t * (P[3] - P[2]));
}

// Unit tangent root -> tip; falls back to the chord where the derivative vanishes (coincident CVs).
vec3 hp_bezier_tangent(vec3 P[4], float t) {
    vec3 d = hp_bezier_d(P, t);
    float n = length(d);
    if (n > 1e-12) return d / n;
    d = P[3] - P[0];
    n = length(d);
    return n > 1e-12 ? d / n : vec3(0.0, 1.0, 0.0);
}

#endif

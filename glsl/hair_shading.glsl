// hair_shading.glsl: everything the renderer needs to shade a hair fragment (thesis ch. 6).
//
// HOW TO USE (renderer): in a fragment or compute shader (#version 430+)
//
//     #include hair_shading.glsl (in quotes)  // pulls in lights, kajiya_kay, blended_normal, hair_colour
//
//     HairSample s = hp_hair_sample(P, T, v, S, uv, rand, root_colour, tip_colour);
//     vec3 colour = hp_hair_colour(s);                          // the `colour` pass
//     for (int l = 0; l < hp_n_lights; ++l) {
//         vec3 diffuse, specular;
//         hp_shade_hair_coloured(s, colour, l, diffuse, specular);   // diffuse_<l>, specular_<l>
//         // beauty += (diffuse * colour + specular) * hp_visibility(l, P, true)
//     }
//
// Host side: hairpass.shading.set_uniforms(program, shading, scene.lights, scene.camera, maps)
// fills every uniform below and those of lights.glsl, and binds the maps' textures
// (hairpass.shading.ShadingMaps(ctx, shading)) on texture units from `first_unit`; it returns the
// next free unit (give that to ShadowMaps.bind). Uniforms a program does not use are skipped.
//
// Inputs (HairSample), world space:
//   P     the point on the hair                T  unit tangent, root -> tip (exact Bezier derivative)
//   E     unit vector from P TOWARD the eye    S  unit skin normal at the hair's root (rest pose)
//   v     0 at the root, 1 at the tip          uv the surface uv at the root
//   rand  the hair's random number in [0, 1)   root_colour, tip_colour  linear RGB
//
// Outputs, per light l, unshadowed, linear, NOT premultiplied (the renderer weights them):
//   diffuse  = Lc * kd * kd_map * max(0, N_blend . L)                     no hair colour (DESIGN)
//   specular = Lc * ks_map * ( ks  * KK(T1, L, E, p1)
//                            + ks2 * tint * colour * KK(T2, L, E, p2) )  secondary tinted by the hair
//   Lc = light colour x intensity x spot cone; T1,T2 = tangents shifted along the ribbon normal
//   N = normalize(E - (E.T)T) by s1 = primary_shift + jitter + map, s2 = secondary_shift + jitter + map;
//   jitter = random_shift * (2 r2 - 1), r2 = a hash of the hair's rand; map = shift_map_scale *
//   (shift_map(uv) - 0.5). With s1 > 0 and s2 < 0 (the defaults) the primary (sharp, light coloured)
//   lobe sits toward the root, the secondary (broad, tinted) toward the tip: see kajiya_kay.glsl.
//   colour = hair_colour.glsl's colour * colour_map(uv).
// Maps are looked up by the surface uv at the root, bilinear, level 0, repeating; v = 0 is the
// image's bottom row (OBJ convention).
//
// numpy twin of the whole: hairpass.shading.shade_hair / hair_colour.
#ifndef HP_HAIR_SHADING_GLSL
#define HP_HAIR_SHADING_GLSL

#include "lights.glsl"
#include "kajiya_kay.glsl"
#include "blended_normal.glsl"
#include "hair_colour.glsl"

// [shading] parameters (hairpass.shading.PARAMS documents each: type, default, range, meaning)
uniform float hp_kd;
uniform float hp_ks;
uniform float hp_primary_exponent;
uniform float hp_primary_shift;
uniform float hp_secondary_ks;
uniform float hp_secondary_exponent;
uniform float hp_secondary_shift;
uniform vec3 hp_secondary_tint;
uniform vec2 hp_noise_frequency;   // (low, high), cells per unit of surface uv
uniform vec2 hp_noise_weight;      // (low, high) in [0, 1]
uniform uint hp_noise_seed;
uniform float hp_random_colour;
uniform float hp_random_shift;
uniform float hp_shift_map_scale;
uniform vec3 hp_eye_position;      // the camera, world space

// maps by surface uv (thesis §6.5); a bit per map in hp_map_flags says which are bound
#define HP_MAP_COLOUR 1
#define HP_MAP_KS 2
#define HP_MAP_SHIFT 4
#define HP_MAP_DIFFUSE 8
#ifdef HP_MAP_FLAGS
// fixed when the program is compiled (the renderer does): absent maps' lookups are compiled out
#define hp_map_flags HP_MAP_FLAGS
#else
uniform int hp_map_flags;
#endif
uniform sampler2D hp_colour_map;
uniform sampler2D hp_ks_map;
uniform sampler2D hp_shift_map;
uniform sampler2D hp_diffuse_map;

struct HairSample {
    vec3 P;
    vec3 T;
    vec3 E;
    vec3 S;
    float v;
    vec2 uv;
    float rand;
    vec3 root_colour;
    vec3 tip_colour;
};

HairSample hp_hair_sample(vec3 P, vec3 T, float v, vec3 S, vec2 uv, float rand,
                          vec3 root_colour, vec3 tip_colour) {
    HairSample s;
    s.P = P;
    s.T = T;
    s.E = normalize(hp_eye_position - P);
    s.S = S;
    s.v = v;
    s.uv = uv;
    s.rand = rand;
    s.root_colour = root_colour;
    s.tip_colour = tip_colour;
    return s;
}

vec4 hp_map(sampler2D map, int flag, vec2 uv, vec4 none) {
    return (hp_map_flags & flag) != 0 ? textureLod(map, uv, 0.0) : none;
}

vec3 hp_hair_colour(HairSample s) {
    vec3 c = hp_hair_colour_at(s.root_colour, s.tip_colour, s.v, s.uv, s.rand,
                               hp_noise_frequency, hp_noise_weight, hp_noise_seed, hp_random_colour);
    return c * hp_map(hp_colour_map, HP_MAP_COLOUR, s.uv, vec4(1.0)).rgb;
}

// The normal the tangents are shifted along: the camera-facing ribbon's normal.
vec3 hp_ribbon_normal(HairSample s) {
    vec3 n = s.E - dot(s.E, s.T) * s.T;
    float len = length(n);
    if (len > 1e-6) return n / len;
    return hp_cylinder_normal(s.T, s.S, s.S);   // looking along the hair: the skin side
}

// The per-hair shift offset: random jitter plus the shift map.
float hp_shift_offset(HairSample s) {
    float r2 = hp_hash01(hp_hash(uint(s.rand * 16777216.0)));
    float m = hp_map(hp_shift_map, HP_MAP_SHIFT, s.uv, vec4(0.5)).r;
    return hp_random_shift * (2.0 * r2 - 1.0) + hp_shift_map_scale * (m - 0.5);
}

// The [shading] parameters the per-fragment shading reads: the scene's (hp_lobes), or, with named
// groups of hair each shaded their own way (HP_GROUP_SHADING, HP_NGROUPS groups), a group's (hp_group).
struct HpLobes {
    float kd;
    float ks;
    float primary_exponent;
    float primary_shift;
    float secondary_ks;
    float secondary_exponent;
    float secondary_shift;
    vec3 secondary_tint;
};

HpLobes hp_lobes() {
    HpLobes p;
    p.kd = hp_kd;
    p.ks = hp_ks;
    p.primary_exponent = hp_primary_exponent;
    p.primary_shift = hp_primary_shift;
    p.secondary_ks = hp_secondary_ks;
    p.secondary_exponent = hp_secondary_exponent;
    p.secondary_shift = hp_secondary_shift;
    p.secondary_tint = hp_secondary_tint;
    return p;
}

#ifdef HP_GROUP_SHADING
// per group (hairpass.render.uniforms.set_group_shading): the group's own [hair.shading] over [shading]
uniform vec4 hp_group_lobes[HP_NGROUPS];    // kd, ks, secondary_ks, primary_exponent
uniform vec4 hp_group_shifts[HP_NGROUPS];   // primary_shift, secondary_shift, secondary_exponent, -
uniform vec3 hp_group_tint[HP_NGROUPS];     // secondary_tint

HpLobes hp_group(uint g) {
    HpLobes p;
    vec4 a = hp_group_lobes[g], b = hp_group_shifts[g];
    p.kd = a.x;
    p.ks = a.y;
    p.secondary_ks = a.z;
    p.primary_exponent = a.w;
    p.primary_shift = b.x;
    p.secondary_shift = b.y;
    p.secondary_exponent = b.z;
    p.secondary_tint = hp_group_tint[g];
    return p;
}
#endif

// The shading with the per-hair values given (shift offset, the diffuse and ks maps' factors at the
// root) and the lobes' parameters p: what the renderer calls, the per-hair values computed once per
// hair on the host.
void hp_shade_hair_lobes(in HairSample s, vec3 colour, int light, float offset, float kd_factor,
                         float ks_factor, HpLobes p, out vec3 diffuse, out vec3 specular) {
    vec3 L = hp_light_dir(light, s.P);
    vec3 Lc = hp_light_radiance(light, s.P, L);
    diffuse = Lc * (p.kd * kd_factor * hp_blended_diffuse(s.T, s.S, L));

    vec3 N = hp_ribbon_normal(s);
    vec3 T1 = hp_shift_tangent(s.T, N, p.primary_shift + offset);
    vec3 T2 = hp_shift_tangent(s.T, N, p.secondary_shift + offset);
    vec3 spec = vec3(p.ks * hp_kk_specular(T1, L, s.E, p.primary_exponent))
              + (p.secondary_ks * hp_kk_specular(T2, L, s.E, p.secondary_exponent))
                * p.secondary_tint * colour;
    specular = Lc * (ks_factor * spec);
}

// The same with the scene's [shading].
void hp_shade_hair_with(in HairSample s, vec3 colour, int light, float offset, float kd_factor,
                        float ks_factor, out vec3 diffuse, out vec3 specular) {
    hp_shade_hair_lobes(s, colour, light, offset, kd_factor, ks_factor, hp_lobes(), diffuse, specular);
}

void hp_shade_hair_coloured(in HairSample s, vec3 colour, int light,
                            out vec3 diffuse, out vec3 specular) {
    hp_shade_hair_with(s, colour, light, hp_shift_offset(s),
                       hp_map(hp_diffuse_map, HP_MAP_DIFFUSE, s.uv, vec4(1.0)).r,
                       hp_map(hp_ks_map, HP_MAP_KS, s.uv, vec4(1.0)).r, diffuse, specular);
}

void hp_shade_hair(in HairSample s, int light, out vec3 diffuse, out vec3 specular) {
    hp_shade_hair_coloured(s, hp_hair_colour(s), light, diffuse, specular);
}

#endif

// skin_shading.glsl: the skin, lit (DESIGN pass `skin`: lit, not shadowed by the hair).
//
// Lambert: skin_l = albedo(uv) * Lc_l * max(0, N.L_l), Lc = light colour x intensity x spot cone,
// N the skin's interpolated unit normal (outward), L toward the light (lights.glsl).
// albedo(uv) = [skin] texture looked up by the mesh uv (bilinear, level 0, repeating, v = 0 at the
// image's bottom row; sRGB images decoded to linear on load) when one is given, else [skin] colour.
//
// HOW TO USE (renderer, skin fragment shader):
//     #include skin_shading.glsl (in quotes)
//     vec3 albedo = hp_skin_albedo(uv);
//     for (int l = 0; l < hp_n_lights; ++l) skin_l = albedo * hp_skin_diffuse(P, N, l);
// Host: hairpass.shading.set_uniforms(program, shading, lights, camera, maps) (maps built with the
// scene's [skin] table: ShadingMaps(ctx, shading, skin=scene.skin)).
// numpy twin: hairpass.shading.shade_skin.
#ifndef HP_SKIN_SHADING_GLSL
#define HP_SKIN_SHADING_GLSL

#include "lights.glsl"

uniform vec3 hp_skin_colour;
uniform bool hp_skin_has_texture;
uniform sampler2D hp_skin_texture;

vec3 hp_skin_albedo(vec2 uv) {
    return hp_skin_has_texture ? textureLod(hp_skin_texture, uv, 0.0).rgb : hp_skin_colour;
}

// Lc * max(0, N.L) for light `light`: the skin's diffuse without albedo.
vec3 hp_skin_diffuse(vec3 P, vec3 N, int light) {
    vec3 L = hp_light_dir(light, P);
    return hp_light_radiance(light, P, L) * max(dot(N, L), 0.0);
}

vec3 hp_shade_skin(vec3 P, vec3 N, vec2 uv, int light) {
    return hp_skin_albedo(uv) * hp_skin_diffuse(P, N, light);
}

#endif

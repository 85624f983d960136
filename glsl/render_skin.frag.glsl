#version 430
// render_skin.frag.glsl: the skin, lit (skin_shading.glsl: Lambert, albedo from [skin] colour or
// texture by UV) and unshadowed by the hair, into `skin`; and for HP_SKIN_GROUP lights from
// hp_light_first, the skin lit by that light alone (`skin_<light>`, RGB) with the hair's shadow on it
// (`skin_shadow_<light>`, 1 in shadow, averaged over the pixel's footprint on the skin) in the same
// attachment's alpha.
// One sample a pixel, at its centre (alpha 1 where covered); the outline's coverage is a pass of its own
// (render_skin_cover.frag.glsl), merged by skin.py.
#include "skin_shading.glsl"
#include "shadow_lookup.glsl"

in vec3 s_position;
in vec3 s_normal;
in vec2 s_uv;

uniform vec3 hp_eye;
uniform int hp_light_first;

layout(location = 0) out vec4 out_skin;
layout(location = 1) out vec4 out_light[HP_SKIN_GROUP];

void main() {
    vec3 N = normalize(s_normal);
    // two-sided: the side facing the eye
    if (dot(N, hp_eye - s_position) < 0.0) N = -N;
    vec3 albedo = hp_skin_albedo(s_uv);
    // the pixel's footprint on the skin: the shadow lookup filters over it
    vec3 dPdx = dFdx(s_position), dPdy = dFdy(s_position);
    vec3 total = vec3(0.0);
    for (int i = 0; i < hp_n_lights; ++i) total += albedo * hp_skin_diffuse(s_position, N, i);
    out_skin = vec4(total, 1.0);
    for (int g = 0; g < HP_SKIN_GROUP; ++g) {
        int i = hp_light_first + g;
        if (i >= hp_n_lights) {
            out_light[g] = vec4(0.0);
            continue;
        }
        out_light[g] = vec4(albedo * hp_skin_diffuse(s_position, N, i),
                            1.0 - hp_visibility_area(i, s_position, false, dPdx, dPdy));
    }
}

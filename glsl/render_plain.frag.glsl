#version 430
// render_plain.frag.glsl: the benchmark's baseline, a plain forward renderer: each ribbon fragment
// shaded here and alpha-blended in draw order (not sorted) into an MSAA target, coverage from the
// samples. Only bench/bench_render.py uses it, to measure what the fragment lists buy.
#include "render_hair.glsl"
#include "hair_shading.glsl"
#include "shadow_lookup.glsl"

#include "render_ribbon_in.glsl"

out vec4 out_beauty;

void main() {
    HpHair h = hp_fetch_hair(g_hair);
    vec3 P = hp_bezier(h.P, g_v);
    vec3 T = hp_bezier_tangent(h.P, g_v);
    HairSample s = hp_hair_sample(P, T, g_v, h.surface_normal, h.surface_uv, h.rand, h.root_colour, h.tip_colour);
    vec3 col = mix(h.root_colour, h.tip_colour, g_v);   // shaded per hair, as the resolve reads it
    vec3 rgb = vec3(0.0);
    for (int l = 0; l < hp_n_lights; ++l) {
        vec3 d, sp;
        hp_shade_hair_with(s, col, l, h.shift_offset, h.kd_factor, h.ks_factor, d, sp);
        rgb += (d * col + sp) * hp_visibility(l, P, true);
    }
    float a = clamp(g_alpha, 0.0, 1.0);
    out_beauty = vec4(rgb * a, a);   // premultiplied; blended ONE, ONE_MINUS_SRC_ALPHA
}

#version 430
// shadow_deep_raster.comp.glsl: the deep pass's ribbons without the rasteriser — one invocation per hair
// makes shadow_ribbon.vert.glsl's strip (HP_SM_SEGMENTS quads facing the light, widened for the samples,
// thin hair drawn hp_sm_min_width wide at a lowered opacity) and walks the texels of each quad's two
// triangles itself (raster_triangles.glsl: the rasteriser's fill rule and weights), the values the
// rasteriser interpolates taken with the same weights (all of them linear in the map: the map's
// projection is orthographic, or for a spot light the vertex shader's w is 1 too); the texels of the
// band [hp_sm_row0, hp_sm_row1) only; hair behind the skin culled as the depth test does (window z `<=`
// the cull depth, hp_sm_cull); then the fragment shader's own samples and append (shadow_append.glsl).
// Why: llvmpipe spent the deep pass's raster on setting up 16 triangles of ~2 texels a hair, on the one
// thread that issues the draws (docs/shadows.md).
layout(local_size_x = 64) in;

#include "shadow_frame.glsl"
#include "shadow_append.glsl"
#include "raster_triangles.glsl"

// the hairs' instance rows (raster.Geometry.hair_inst): p0, p1, p2, p3, width (root, tip), opacity
layout(std430, binding = 5) readonly buffer HpSmHairs { float hp_sm_hairs[]; };

uniform uint hp_sm_n_hairs;     // rows in this dispatch (the bound range of hp_sm_hairs)
uniform float hp_sm_dilate;     // texels added each side
uniform float hp_sm_min_width;  // texels
uniform int hp_sm_row1;         // the band's end row (exclusive)
uniform bool hp_sm_culled;      // cull against hp_sm_cull
uniform sampler2D hp_sm_cull;   // the skin's depth + the cull margin, window z (deep._cull_depth)

#include "shadow_ribbon.glsl"

struct HpSmRow {
    vec2 L, R;      // the strip's two vertices (the vertex shader's, through NDC as its gl_Position)
    HpSmVertex v;
    float zn;       // NDC depth
};

vec3 hp_sm_point(uint base, int k) {
    return vec3(hp_sm_hairs[base + uint(3 * k)], hp_sm_hairs[base + uint(3 * k + 1)], hp_sm_hairs[base + uint(3 * k + 2)]);
}

void main() {
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (i >= hp_sm_n_hairs) return;
    uint base = 16u * i;
    vec3 P0 = hp_sm_point(base, 0), P1 = hp_sm_point(base, 1), P2 = hp_sm_point(base, 2), P3 = hp_sm_point(base, 3);
    vec2 width = vec2(hp_sm_hairs[base + 12u], hp_sm_hairs[base + 13u]);
    vec2 opacity = vec2(hp_sm_hairs[base + 14u], hp_sm_hairs[base + 15u]);
    ivec2 clip_lo = ivec2(0, hp_sm_row0), clip_hi = ivec2(hp_sm_ires - 1, hp_sm_row1 - 1);
    HpSmRow prev;
    for (int k = 0; k <= HP_SM_SEGMENTS; ++k) {
        HpSmRow row;
        row.v = hp_sm_vertex(P0, P1, P2, P3, width, opacity, float(k) / float(HP_SM_SEGMENTS));
        vec2 qL = row.v.px - row.v.normal * row.v.extent, qR = row.v.px + row.v.normal * row.v.extent;
        row.L = ((qL / hp_sm_res * 2.0 - 1.0) * 0.5 + 0.5) * hp_sm_res;
        row.R = ((qR / hp_sm_res * 2.0 - 1.0) * 0.5 + 0.5) * hp_sm_res;
        row.zn = hp_sm_ndc_z(row.v.depth);
        if (k > 0 && !prev.v.behind && !row.v.behind) {
            HpWalk walk = hp_walk_begin(prev.L, prev.R, row.L, row.R, clip_lo, clip_hi);
            ivec2 p;
            vec4 q;   // the weights of prev.L, prev.R, row.L, row.R
            while (hp_walk_next(walk, p, q)) {
                float qa = q.x + q.y, qb = q.z + q.w;
                if (hp_sm_culled && 0.5 * (qa * prev.zn + qb * row.zn) + 0.5 > texelFetch(hp_sm_cull, p, 0).r)
                    continue;   // behind the skin
                hp_sm_append(p, (q.y - q.x) * prev.v.extent + (q.w - q.z) * row.v.extent,
                             qa * prev.v.half_w + qb * row.v.half_w, qa * prev.v.normal + qb * row.v.normal,
                             qa * prev.v.alpha + qb * row.v.alpha, qa * prev.v.depth + qb * row.v.depth);
            }
        }
        prev = row;
    }
}

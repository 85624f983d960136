#version 430
// render_ribbon_raster.comp.glsl: the ribbon pass without the rasteriser — one invocation per hair walks
// the pixels of its ribbon and appends their fragments (render_ribbon_cover.glsl), as Unreal's and
// Frostbite's strand rasterisers do for sub-pixel hair.
//
// The ribbon is render_ribbon.geom.glsl's, row for row (render_ribbon_rows.glsl, shared: the same
// tessellation by flatness, the same rows: the curve's point, the screen normal, the drawn and true
// widths, the reach of a pixel's square, the ends lengthened, the depth biased toward the eye); what
// changes is who fills the quad between two rows. On llvmpipe a 1-3 px ribbon made the rasteriser
// shade 4x4 blocks mostly empty and spend more on the geometry shader's emission and the set-up and
// binning of its many small triangles than on the fragments (all on the one thread that issues the
// draws): here each lane has its own hair, on every core.
//
// The quad between rows a and b is the strip's two triangles (a.L, a.R, b.L) and (a.R, b.R, b.L): a
// pixel is in it if its centre is in either, each edge's function evaluated the same way by the two
// triangles that share it (the quad's diagonal; a row's edge with the next quad's) and a centre exactly
// on an edge given to one of them, so that no pixel is counted twice or missed between them, as a
// rasteriser's fill rule does. At the centre, the values the rasteriser interpolates are taken with the
// same barycentric weights: across (-ext, +ext at the two sides), along, widths, opacity and the NDC
// depth linearly in the picture; v and the world point perspective-correct (the weights over w). The
// skin's depth holds hair out as the early depth test does (window z, GL's `<`). What follows, the
// coverage, the mask and the append, is the fragment shader's own code (render_ribbon_cover.glsl).
layout(local_size_x = 64) in;

#include "render_hair.glsl"
#include "render_ribbon_cover.glsl"
#include "render_ribbon_rows.glsl"
#include "raster_triangles.glsl"

layout(std430, binding = 5) readonly buffer HpIds { uint hp_ids[]; };

uniform uint hp_n_hairs;      // hairs in this dispatch
uniform uint hp_first;        // the first of them: an index into hp_ids, or the hair itself
uniform bool hp_use_ids;      // hairs from hp_ids (the tile's, culled on the host), else hp_first + i
uniform sampler2D hp_skin_depth;   // the skin's depth (window z); 1 where there is none

struct HpRow {
    vec2 L, R;     // the strip's two vertices of the row: the centre line's point -/+ the normal x half the
                   // quad's width (half the drawn width + the reach + the bow of the segment ending here),
                   // moved along the hair at the ends (the caps)
    float ext;     // that half width
    float along;   // the centre line's length from the root to the row's line, pixels (the cap included)
    float half_w;  // half the drawn width, pixels
    float true_w;  // half the true width, pixels
    float alpha;   // opacity x width reduction
    float zn;      // NDC depth of the biased point
    float inv_w;   // 1 / clip w
    vec2 perp;     // the centre line's unit normal in the picture
    vec3 P;        // the world point
    float t;       // the curve's parameter
};

float hp_total;   // this invocation's hair: its projected length, pixels

// The fragments of the quad between rows a and b — the strip's two triangles (a.L, a.R, b.L) and
// (a.R, b.R, b.L) — with the values the rasteriser interpolates there (the segment ending at row b:
// its bow, first t, count).
void hp_quad(HpRow a, HpRow b, vec3 bow, uint hair) {
    HpWalk walk = hp_walk_begin(a.L, a.R, b.L, b.R, hp_tile.xy, hp_tile.xy + hp_tile.zw - 1);
    ivec2 px;
    vec4 k;   // the weights of a.L, a.R, b.L, b.R
    while (hp_walk_next(walk, px, k)) {
        float ka = k.x + k.y, kb = k.z + k.w;   // row a's weight, row b's
        float zw = 0.5 * (ka * a.zn + kb * b.zn) + 0.5;
        if (zw >= texelFetch(hp_skin_depth, px, 0).r) continue;   // held out by the skin
        // perspective-correct (the world point, v): the weights over w
        float sp = kb * b.inv_w / (ka * a.inv_w + kb * b.inv_w);
        float along = ka * a.along + kb * b.along;
        hp_ribbon_fragment(px, hair, mix(a.t, b.t, sp), (k.y - k.x) * a.ext + (k.w - k.z) * b.ext,
                           vec2(along, hp_total - along), ka * a.perp + kb * b.perp,
                           ka * a.half_w + kb * b.half_w, ka * a.true_w + kb * b.true_w,
                           ka * a.alpha + kb * b.alpha, mix(a.P, b.P, sp), bow);
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (i >= hp_n_hairs) return;
    uint id = hp_use_ids ? hp_ids[hp_first + i] : hp_first + i;
    HpHair h = hp_fetch_hair(id);
    float total;
    int n = hp_ribbon_segments(h, total);
    if (n == 0) return;
    hp_total = total;
    vec2 prev_scr = vec2(0.0), last_perp = vec2(1.0, 0.0), prev_perp = vec2(1.0, 0.0);
    float along = 0.0;
    HpRow prev;
    for (int k = 0; k <= n; ++k) {
        HpRibbonRow r = hp_ribbon_row(h, k, n, prev_scr, prev_perp, last_perp, along);
        HpRow row;
        row.L = r.scr - r.perp * r.extent + r.tang * r.cap;
        row.R = r.scr + r.perp * r.extent + r.tang * r.cap;
        row.ext = r.extent;
        row.along = r.along + r.cap;
        row.half_w = 0.5 * r.drawn;
        row.true_w = 0.5 * r.w_px;
        row.alpha = r.alpha;
        row.zn = r.zn;
        row.inv_w = 1.0 / r.w;
        row.perp = r.perp;
        row.P = r.P;
        row.t = r.t;
        if (k > 0) hp_quad(prev, row, vec3(r.sag, float(k - 1) / float(n), float(n)), id);
        prev = row;
    }
}

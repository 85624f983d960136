// render_ribbon_cover.glsl: one hair fragment's coverage of its pixel and its append to the pixel's list,
// shared by the ribbon's fragment shader (render_ribbon.frag.glsl, the rasteriser's path) and the
// compute rasteriser (render_ribbon_raster.comp.glsl); see the fragment shader for the coverage (the
// exact area of the pixel's square in the band, the mask of the 32 points) and the lists.
layout(std430, binding = 0) buffer HpHeads { uint hp_heads[]; };
layout(std430, binding = 1) writeonly buffer HpNodes { uvec4 hp_nodes[]; };
layout(std430, binding = 2) buffer HpCounter { uint hp_count; };
layout(std430, binding = 4) writeonly buffer HpMasks { uint hp_masks[]; };

uniform ivec4 hp_tile;        // x0, y0, width, height of the tile (GL pixel coordinates)
uniform uint hp_capacity;     // nodes in the pool
uniform vec3 hp_eye;          // camera position, world

uniform usampler2D hp_mask_table;   // (HP_MASK_OFFSETS, HP_MASK_ANGLES) R32UI, subsamples.half_plane_masks

// The points of {o : o . n + d >= 0}, n at angle index k (n = (cos, sin)(2 pi k / HP_MASK_ANGLES)).
uint hp_half_plane(int k, float d) {
    if (d >= HP_MASK_REACH) return 0xFFFFFFFFu;
    if (d <= -HP_MASK_REACH) return 0u;
    int j = int(floor((d + HP_MASK_REACH) * (float(HP_MASK_OFFSETS - 1) / (2.0 * HP_MASK_REACH)) + 0.5));
    return texelFetch(hp_mask_table, ivec2(j, k & (HP_MASK_ANGLES - 1)), 0).r;
}

// The CDF at x of the unit pixel square projected on a unit direction with |components| p <= q.
float hp_square_cdf(float x, float p, float q) {
    float ax = abs(x);
    float x1 = 0.5 * (q - p), x2 = 0.5 * (q + p);
    float upper;   // F(|x|)
    if (ax <= x1) {
        upper = 0.5 + ax / q;
    } else if (ax < x2) {
        float r = x2 - ax;
        upper = 1.0 - r * r / (2.0 * p * q);
    } else {
        upper = 1.0;
    }
    return x >= 0.0 ? upper : 1.0 - upper;
}

// The fragment at `pixel` (GL pixel coordinates) of hair `hair`: g_* as render_ribbon.geom.glsl hands them
// (render_ribbon_in.glsl). Nothing is appended where the pixel's square misses the band.
void hp_ribbon_fragment(ivec2 pixel, uint g_hair, float g_v, float g_across, vec2 g_along, vec2 g_perp,
                        float g_half, float g_true, float g_alpha, vec3 g_pos, vec3 g_bow) {
    // the pixel centre's distance from the curve: from the chord, less the curve's bow there
    float su = clamp((g_v - g_bow.y) * g_bow.z, 0.0, 1.0);
    g_across -= 4.0 * su * (1.0 - su) * g_bow.x;
    vec2 u = normalize(g_perp);
    vec2 n = abs(u);
    float lo = max(min(n.x, n.y), 1e-4), hi = max(n.x, n.y);
    float cover = hp_square_cdf(g_across + g_half, lo, hi) - hp_square_cdf(g_across - g_half, lo, hi);
    cover *= hp_square_cdf(g_along.x, lo, hi) * hp_square_cdf(g_along.y, lo, hi);
    float a = cover * clamp(g_alpha, 0.0, 1.0);
    if (a <= 0.0) return;
    // the points inside the true band: across and along are affine, so at offset o from the centre they
    // are g_across + o.u and g_along +- o.t, t = (u.y, -u.x) the direction root -> tip, a quarter turn
    // before u: the band is o.(-u) + g_true - g_across >= 0 and o.u + g_true + g_across >= 0, the ends
    // o.t + g_along.x >= 0 and o.(-t) + g_along.y >= 0
#ifdef HP_NO_MASKS
    uint mask = 0u;   // [render] masks = false: every fragment blends as if spread evenly (1 - prod(1 - a))
#else
    int k = int(floor(atan(u.y, u.x) * (float(HP_MASK_ANGLES) / 6.28318530718) + 0.5));
    const int Q = HP_MASK_ANGLES / 4;
    uint ends = hp_half_plane(k - Q, g_along.x) & hp_half_plane(k + Q, g_along.y);
    uint mask = hp_half_plane(k + 2 * Q, g_true - g_across) & hp_half_plane(k, g_true + g_across) & ends;
    if (mask == 0u) {
        // a sliver that holds no point (the spacing of 32 points is ~0.18 px): the points nearest it
        // stand for it, those within HP_MASK_MIN px of its centre line, or, where that line misses the
        // pixel, those within HP_MASK_DEPTH px of the pixel's side it grazes (its square reaches
        // 0.5 (|u.x| + |u.y|) along u), so that thin hair still hides what it covers
        float h = max(g_true, max(HP_MASK_MIN, abs(g_across) - 0.5 * (n.x + n.y) + HP_MASK_DEPTH));
        mask = hp_half_plane(k + 2 * Q, h - g_across) & hp_half_plane(k, h + g_across) & ends;
    }
#endif
    uint idx = atomicAdd(hp_count, 1u);
    if (idx >= hp_capacity) return;
    ivec2 p = pixel - hp_tile.xy;
    uint pix = uint(p.y * hp_tile.z + p.x);
    uint prev = atomicExchange(hp_heads[pix], idx + 1u);
    hp_nodes[idx] = uvec4(floatBitsToUint(distance(g_pos, hp_eye)), g_hair, packUnorm2x16(vec2(clamp(g_v, 0.0, 1.0), a)), prev);
    hp_masks[idx] = mask;
}

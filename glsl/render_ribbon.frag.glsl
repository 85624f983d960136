#version 430
// render_ribbon.frag.glsl: append each hair fragment to its pixel's list (order-independent
// transparency; the lists are sorted and blended by render_resolve.comp.glsl).
//
// Coverage: the area of this pixel's square that the ribbon covers, computed exactly for a straight
// band: projected on the ribbon's normal n, the unit square has the trapezoidal density
// box(|n.x|) * box(|n.y|), whose CDF F is piecewise quadratic; the band [a - h, a + h] (a the pixel
// centre's distance from the centre line, h half the drawn width) covers F(a + h) - F(a - h) of it.
// The squares tile the picture, so a hair's total alpha is its projected area wherever it lies and
// however it is turned, and moving it by a fraction of a pixel does not change it. The ends are cut
// the same way, by the half-planes at the root and at the tip (F of the distance from each end).
//
// Fragment lists: node = (distance bits, hair id, packUnorm2x16(v, alpha), next + 1); heads hold the
// first node + 1 (0 ends a list). A fragment beyond the pool's capacity is still counted, so the host
// sees the overflow and renders the tile again in smaller pieces: nothing is dropped.
layout(early_fragment_tests) in;   // the skin's depth holds hair out before any list is touched

layout(std430, binding = 0) buffer HpHeads { uint hp_heads[]; };
layout(std430, binding = 1) writeonly buffer HpNodes { uvec4 hp_nodes[]; };
layout(std430, binding = 2) buffer HpCounter { uint hp_count; };

uniform ivec4 hp_tile;        // x0, y0, width, height of the tile (GL pixel coordinates)
uniform uint hp_capacity;     // nodes in the pool

#include "render_ribbon_in.glsl"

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

void main() {
    vec2 n = abs(normalize(g_perp));
    float lo = max(min(n.x, n.y), 1e-4), hi = max(n.x, n.y);
    float cover = hp_square_cdf(g_across + g_half, lo, hi) - hp_square_cdf(g_across - g_half, lo, hi);
    cover *= hp_square_cdf(g_along.x, lo, hi) * hp_square_cdf(g_along.y, lo, hi);
    float a = cover * clamp(g_alpha, 0.0, 1.0);
    if (a <= 0.0) discard;
    uint idx = atomicAdd(hp_count, 1u);
    if (idx >= hp_capacity) return;
    ivec2 p = ivec2(gl_FragCoord.xy) - hp_tile.xy;
    uint pix = uint(p.y * hp_tile.z + p.x);
    uint prev = atomicExchange(hp_heads[pix], idx + 1u);
    hp_nodes[idx] = uvec4(floatBitsToUint(g_dist), g_hair, packUnorm2x16(vec2(clamp(g_v, 0.0, 1.0), a)), prev);
}

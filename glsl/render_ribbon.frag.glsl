#version 430
// render_ribbon.frag.glsl: append each hair fragment to its pixel's list (order-independent
// transparency; the lists are sorted and blended by render_resolve.comp.glsl).
//
// Coverage, analytic: the area of this pixel's square that the ribbon covers, computed exactly for a
// straight band: projected on the ribbon's normal n, the unit square has the trapezoidal density
// box(|n.x|) * box(|n.y|), whose CDF F is piecewise quadratic; the band [a - h, a + h] (a the pixel
// centre's distance from the centre line, h half the drawn width) covers F(a + h) - F(a - h) of it.
// The squares tile the picture, so a hair's total alpha is its projected area wherever it lies and
// however it is turned, and moving it by a fraction of a pixel does not change it. The ends are cut
// the same way, by the half-planes at the root and at the tip (F of the distance from each end).
//
// Coverage, where in the pixel: a mask of the 32 points of hairpass/render/subsamples.py the true band
// covers (|across| <= true half width, between the ends) — an A-buffer (Carpenter 1984): the AND of
// four half-planes' masks looked up in hp_mask_table (angle x offset; the band's normal u, -u, its
// direction t and -t are a quarter turn apart, so one atan serves all four). The resolve uses the
// masks only to tell how fragments of one pixel overlap (the same or different parts of it); each
// fragment's own area stays the exact one above. A band too thin to hold a point is widened for its
// mask alone (below); one that still holds none blends as if spread evenly (the resolve).
//
// Fragment lists: node = (distance bits (from the eye to the centre line's point, on the chord), hair id, packUnorm2x16(v, alpha), next + 1), and the mask in
// hp_masks at the same index; heads hold the first node + 1 (0 ends a list). A fragment beyond the
// pool's capacity is still counted, so the host sees the overflow and renders the tile again in
// smaller pieces: nothing is dropped.
layout(early_fragment_tests) in;   // the skin's depth holds hair out before any list is touched

#include "render_ribbon_in.glsl"
#include "render_ribbon_cover.glsl"

void main() {
    hp_ribbon_fragment(ivec2(gl_FragCoord.xy), g_hair, g_v, g_across, g_along, g_perp, g_half, g_true, g_alpha,
                       g_pos, g_bow);
}

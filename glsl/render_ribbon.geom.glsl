#version 430
// render_ribbon.geom.glsl: a cubic Bezier hair -> a camera-facing ribbon (thesis §4.1, RiCurves).
//
// Tessellated here, on the GPU, into n segments chosen by flatness: on a piece of parameter length h
// the chord leaves a curve by at most h^2 / 8 max|B''|, and a cubic Bezier's B'' is at most
// 6 max(|P0 - 2 P1 + P2|, |P1 - 2 P2 + P3|) (its control points' second differences), so
//     n = ceil(sqrt(0.75 max|second difference| / HP_FLATNESS))
// keeps every segment within HP_FLATNESS pixels of the curve ([render] flatness), the differences
// taken in world units and scaled to pixels at the hair's nearest control point (a bound on screen and
// in depth; the projection's own bending is negligible over a hair's length). A straight hair is one
// segment. HP_SEGMENT_PX, if defined, also caps a segment's length (the
// old rule, [render] segment_px); n is clamped to HP_MAX_SEGMENTS.
// The ribbon is expanded in screen space, perpendicular to the projected tangent, so it always faces
// the camera and its width in pixels is exact. Each segment also carries how far the curve bows off
// its chord at the middle (g_bow, flat: a strip's triangles take their last vertex's, the segment's
// end), and the fragment shader bends the band by 4 u (1 - u) of it: the chord's error becomes the
// curve's departure from a parabola, third order in the segment's length.
//
// Thin hair is drawn its true width by default: the fragment shader's exact pixel-square coverage
// handles any width. Widening is an option (hp_min_width_px > 0): a hair narrower than that is drawn
// that wide with its opacity scaled by width_px / hp_min_width_px, which keeps its coverage (Unreal,
// TressFX) but spreads it; the sub-pixel coverage mask is still taken from the true width (g_true).
// The quad is widened (and lengthened at both ends) by the reach of a pixel's square,
// HP_FOOTPRINT = sqrt(2)/2 px, so that every pixel the ribbon touches gets a fragment whose covered
// area the fragment shader computes analytically (render_ribbon.frag.glsl).
//
// Depth: the ribbon's depth is its centre line moved toward the eye by hp_depth_bias x the hair's
// width, i.e. the front of the hair's cylinder: roots lying on the skin are not held out by it.
layout(points) in;
layout(triangle_strip, max_vertices = HP_MAX_VERTICES) out;

#ifdef HP_PLAIN
// the plain baseline (bench/bench_render.py): ribbons of their true width, coverage left to MSAA
#define HP_FOOTPRINT 0.0
#else
#define HP_FOOTPRINT 0.7072
#endif

#include "render_hair.glsl"

flat in uint vs_hair[];

uniform vec3 hp_eye;          // camera position, world

#include "render_ribbon_rows.glsl"

flat out uint g_hair;
out float g_v;
noperspective out float g_across;   // signed distance of this point from the centre line, pixels
noperspective out vec2 g_along;     // distance from the root end and from the tip end, pixels
noperspective out vec2 g_perp;      // unit normal of the ribbon in the picture
noperspective out float g_half;     // half the drawn width, pixels
noperspective out float g_true;     // half the true width, pixels (<= g_half)
noperspective out float g_alpha;    // opacity x width reduction
out vec3 g_pos;                     // the centre line's point, world (the fragment's distance is taken from it)
flat out vec3 g_bow;                // the segment's bow off its chord (px), its first t, the segment count

void main() {
    uint id = vs_hair[0];
    HpHair h = hp_fetch_hair(id);
    float total;
    int n = hp_ribbon_segments(h, total);
    if (n == 0) return;
    vec2 prev_scr = vec2(0.0), last_perp = vec2(1.0, 0.0), prev_perp = vec2(1.0, 0.0);
    float along = 0.0;
    for (int i = 0; i <= n; ++i) {
        HpRibbonRow r = hp_ribbon_row(h, i, n, prev_scr, prev_perp, last_perp, along);
        float z = r.zn * r.w;   // biased NDC depth, at the centre line's w
        for (int side = -1; side <= 1; side += 2) {
            vec2 px = r.scr + r.perp * (float(side) * r.extent) + r.tang * r.cap;
            g_hair = id;
            g_v = r.t;
            g_across = float(side) * r.extent;
            g_along = vec2(r.along + r.cap, total - r.along - r.cap);
            g_perp = r.perp;
            g_half = 0.5 * r.drawn;
            g_true = 0.5 * r.w_px;
            g_alpha = r.alpha;
            g_pos = r.P;
            g_bow = vec3(r.sag, float(i - 1) / float(n), float(n));   // the strip's last vertex: its segment's
            gl_Position = vec4((px / hp_resolution * 2.0 - 1.0) * r.w, z, r.w);
            EmitVertex();
        }
    }
    EndPrimitive();
}

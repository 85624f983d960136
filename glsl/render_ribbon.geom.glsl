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

uniform mat4 hp_view_proj;    // world -> clip
uniform vec3 hp_eye;          // camera position, world
uniform vec2 hp_resolution;   // full frame, pixels
uniform float hp_focal_px;    // pixels per world unit at distance 1 along the view axis
uniform vec2 hp_principal_px; // where the view axis meets the image, pixels
uniform float hp_min_width_px;
uniform float hp_depth_bias;
uniform vec4 hp_tile_ndc;     // the tile being rendered, NDC: xmin, ymin, xmax, ymax (hairs outside: culled)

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

    // cull against the tile (the curve lies in the control points' hull), padded by the widest
    // the ribbon can be there plus the filter's pixel
    vec2 px_ndc = 2.0 / hp_resolution;
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    float wmax = max(h.width.x, h.width.y);
    for (int k = 0; k < 4; ++k) {
        vec4 c = hp_view_proj * vec4(h.P[k], 1.0);
        if (c.w <= 1e-6) return;   // behind the eye: not drawn (hair must not cross the camera plane)
        vec2 s = c.xy / c.w;
        vec2 pad = (0.5 * max(wmax * hp_focal_px / c.w, hp_min_width_px) + 1.0) * px_ndc;
        lo = min(lo, s - pad);
        hi = max(hi, s + pad);
    }
    if (any(greaterThan(lo, hp_tile_ndc.zw)) || any(lessThan(hi, hp_tile_ndc.xy))) return;

    // segment count by flatness, from the control points' second differences in world units scaled to
    // pixels at the hair's nearest point: a bound across the picture and in depth alike (the fragment's
    // distance is taken on the chord too), and the same however the shot is turned
    float w_near = 1e30;
    vec2 s[4];
    for (int k = 0; k < 4; ++k) {
        vec4 c = hp_view_proj * vec4(h.P[k], 1.0);
        s[k] = c.xy / c.w * 0.5 * hp_resolution;
        w_near = min(w_near, c.w);
    }
    float bend = max(length(h.P[0] - 2.0 * h.P[1] + h.P[2]), length(h.P[1] - 2.0 * h.P[2] + h.P[3]))
               * hp_focal_px / w_near;
    float segs = sqrt(0.75 * bend / HP_FLATNESS);
#ifdef HP_SEGMENT_PX
    segs = max(segs, (length(s[1] - s[0]) + length(s[2] - s[1]) + length(s[3] - s[2])) / HP_SEGMENT_PX);
#endif
    int n = clamp(int(ceil(segs)), 1, HP_MAX_SEGMENTS);

    float focal_px = hp_focal_px;
    // the projected length first (the ends' distances need it), then each point again to emit it:
    // recomputing a point is cheaper than keeping them in local arrays, which llvmpipe indexes
    // lane by lane in memory
    float total = 0.0;
    vec2 prev_scr = vec2(0.0);
    for (int i = 0; i <= n; ++i) {
        vec4 c = hp_view_proj * vec4(hp_bezier(h.P, float(i) / float(n)), 1.0);
        vec2 sc = (c.xy / c.w * 0.5 + 0.5) * hp_resolution;
        if (i > 0) total += length(sc - prev_scr);
        prev_scr = sc;
    }

    vec2 last_perp = vec2(1.0, 0.0), prev_perp = vec2(1.0, 0.0);
    float along = 0.0;
    for (int i = 0; i <= n; ++i) {
        float t = float(i) / float(n);
        vec3 P = hp_bezier(h.P, t);
        vec4 c = hp_view_proj * vec4(P, 1.0);
        vec4 dc = hp_view_proj * vec4(hp_bezier_d(h.P, t), 0.0);
        // d(pixels)/dt of the projection, exact
        vec2 ds = (dc.xy * c.w - c.xy * dc.w) / (c.w * c.w) * (0.5 * hp_resolution);
        if (dot(ds, ds) > 1e-12) last_perp = normalize(vec2(-ds.y, ds.x));   // else: hair toward the eye
        vec2 perp = last_perp;
        vec2 scr = (c.xy / c.w * 0.5 + 0.5) * hp_resolution;
        // the segment ending here: how far the curve bows off its chord at the middle, along the normal
        // (the fragment shader bends the band by 4 u (1 - u) of it: the chord's error becomes third order)
        float sag = 0.0;
        if (i > 0) {
            vec4 cm = hp_view_proj * vec4(hp_bezier(h.P, (float(i) - 0.5) / float(n)), 1.0);
            vec2 bow = (cm.xy / cm.w * 0.5 + 0.5) * hp_resolution - 0.5 * (scr + prev_scr);
            vec2 pm = prev_perp + perp;
            sag = dot(bow, dot(pm, pm) > 1e-12 ? normalize(pm) : perp);
            along += length(scr - prev_scr);
        }
        prev_scr = scr;
        prev_perp = perp;

        // a tube's silhouette off the view axis: w f / z across the view's radial direction grows by
        // 1 / cos of the angle off the axis (the image plane's stretch there), so along the ribbon's
        // normal the width is w f / z sqrt(1 + (n . rho)^2), rho = (pixel - principal) / f
        float w = mix(h.width.x, h.width.y, t);
        float off = dot(perp, (scr - hp_principal_px) / focal_px);
        float w_px = w * focal_px / c.w * sqrt(1.0 + off * off);
        float drawn = max(w_px, hp_min_width_px);
        float reduce = drawn > 0.0 ? w_px / drawn : 0.0;
        float opacity = mix(h.opacity.x, h.opacity.y, t);
        // the pixel's square reaches (|n.x| + |n.y|) / 2 px (<= HP_FOOTPRINT) from its centre along n
        float reach = min(0.5 * (abs(perp.x) + abs(perp.y)) + 1e-3, HP_FOOTPRINT);
        float extent = 0.5 * drawn + reach + abs(sag);
        vec2 tang = vec2(perp.y, -perp.x);
        float cap = i == 0 ? -reach : (i == n ? reach : 0.0);   // ends lengthened too

        // the front of the hair's cylinder: depth biased toward the eye
        vec3 toward_eye = hp_eye - P;
        float dist = length(toward_eye);
        vec3 Pd = P + (dist > 0.0 ? toward_eye / dist : vec3(0.0)) * (hp_depth_bias * drawn * c.w / focal_px);
        vec4 cd = hp_view_proj * vec4(Pd, 1.0);
        float z = cd.z / cd.w * c.w;   // biased NDC depth, at the centre line's w

        for (int side = -1; side <= 1; side += 2) {
            vec2 px = scr + perp * (float(side) * extent) + tang * cap;
            g_hair = id;
            g_v = t;
            g_across = float(side) * extent;
            g_along = vec2(along + cap, total - along - cap);
            g_perp = perp;
            g_half = 0.5 * drawn;
            g_true = 0.5 * w_px;
            g_alpha = opacity * reduce;
            g_pos = P;
            g_bow = vec3(sag, float(i - 1) / float(n), float(n));   // the strip's last vertex: its segment's
            gl_Position = vec4((px / hp_resolution * 2.0 - 1.0) * c.w, z, c.w);
            EmitVertex();
        }
    }
    EndPrimitive();
}

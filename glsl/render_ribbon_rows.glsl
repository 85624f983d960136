// render_ribbon_rows.glsl: a hair's ribbon row by row, for the geometry shader (render_ribbon.geom.glsl,
// which emits each row as two strip vertices) and the compute rasteriser (render_ribbon_raster.comp.glsl,
// which fills the quads between rows itself): the tile cull, the segment count by flatness, and at
// each of the n + 1 rows the centre line's point, its normal in the picture, the widths, the bow of the
// segment ending there, the reach of a pixel's square, the caps at the ends and the biased depth (the
// geometry shader's header says why each is what it is).
#ifndef HP_FOOTPRINT
#define HP_FOOTPRINT 0.7072
#endif

uniform mat4 hp_view_proj;    // world -> clip
uniform vec2 hp_resolution;   // full frame, pixels
uniform float hp_focal_px;    // pixels per world unit at distance 1 along the view axis
uniform vec2 hp_principal_px; // where the view axis meets the image, pixels
uniform float hp_min_width_px;
uniform float hp_depth_bias;
uniform vec4 hp_tile_ndc;     // the tile being rendered, NDC: xmin, ymin, xmax, ymax (hairs outside: culled)

struct HpRibbonRow {
    float t;        // the curve's parameter
    vec3 P;         // the centre line's point, world
    float w;        // its clip w
    vec2 scr;       // its window position, pixels
    vec2 perp;      // the unit normal of the projected curve
    vec2 tang;      // (perp.y, -perp.x): root -> tip
    float sag;      // the bow of the segment ending here off its chord, pixels (0 at the root)
    float along;    // the projected length from the root, pixels
    float w_px;     // the true width, pixels
    float drawn;    // the drawn width (at least hp_min_width_px)
    float alpha;    // opacity x the width's reduction
    float extent;   // half the strip's width: half the drawn width + the reach + |sag|
    float cap;      // how far the row is moved along the hair: -reach at the root, +reach at the tip
    float zn;       // NDC depth of the point moved toward the eye by the depth bias
};

// The segment count of hair h (0: culled, behind the eye or outside the tile) and its projected length.
int hp_ribbon_segments(HpHair h, out float total) {
    total = 0.0;
    // cull against the tile (the curve lies in the control points' hull), padded by the widest
    // the ribbon can be there plus the filter's pixel
    vec2 px_ndc = 2.0 / hp_resolution;
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    float wmax = max(h.width.x, h.width.y);
    for (int k = 0; k < 4; ++k) {
        vec4 c = hp_view_proj * vec4(h.P[k], 1.0);
        if (c.w <= 1e-6) return 0;   // behind the eye: not drawn (hair must not cross the camera plane)
        vec2 s = c.xy / c.w;
        vec2 pad = (0.5 * max(wmax * hp_focal_px / c.w, hp_min_width_px) + 1.0) * px_ndc;
        lo = min(lo, s - pad);
        hi = max(hi, s + pad);
    }
    if (any(greaterThan(lo, hp_tile_ndc.zw)) || any(lessThan(hi, hp_tile_ndc.xy))) return 0;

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
    vec2 prev_scr = vec2(0.0);
    for (int i = 0; i <= n; ++i) {
        vec4 c = hp_view_proj * vec4(hp_bezier(h.P, float(i) / float(n)), 1.0);
        vec2 sc = (c.xy / c.w * 0.5 + 0.5) * hp_resolution;
        if (i > 0) total += length(sc - prev_scr);
        prev_scr = sc;
    }
    return n;
}

// Row i of n; prev_scr, prev_perp, last_perp and along carry from one row to the next (start them at
// 0, (1, 0), (1, 0) and 0).
HpRibbonRow hp_ribbon_row(HpHair h, int i, int n, inout vec2 prev_scr, inout vec2 prev_perp, inout vec2 last_perp,
                          inout float along) {
    float focal_px = hp_focal_px;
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

    HpRibbonRow r;
    r.t = t;
    r.P = P;
    r.w = c.w;
    r.scr = scr;
    r.perp = perp;
    r.tang = tang;
    r.sag = sag;
    r.along = along;
    r.w_px = w_px;
    r.drawn = drawn;
    r.alpha = opacity * reduce;
    r.extent = extent;
    r.cap = cap;
    r.zn = cd.z / cd.w;
    return r;
}

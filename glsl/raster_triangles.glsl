// raster_triangles.glsl: a triangle's pixels walked in a compute shader (the compute rasterisers,
// render_ribbon_raster.comp.glsl and shadow_deep_raster.comp.glsl): which pixel centres a triangle
// holds, with a fill rule, their barycentric weights, and a row's span of them.

float hp_cross(vec2 a, vec2 b) { return a.x * b.y - a.y * b.x; }

// The edge function of p -> q at c, evaluated the same way whichever triangle asks (the end points in one
// order): its sign for p -> q is `s` x the value, so two triangles sharing an edge get exactly opposite
// values and a pixel centre on the edge goes to one of them only (the one for which s x the triangle's
// orientation is positive), as a rasteriser's fill rule makes it.
float hp_edge(vec2 p, vec2 q, vec2 c, out float s) {
    bool keep = p.x < q.x || (p.x == q.x && p.y < q.y);
    vec2 a = keep ? p : q, b = keep ? q : p;
    s = keep ? 1.0 : -1.0;
    return hp_cross(b - a, c - a);
}

// c in the triangle (v0, v1, v2) of orientation o (the sign of its area): the barycentric weights
// (unnormalised: sum = |area|), or false
bool hp_in_triangle(vec2 v0, vec2 v1, vec2 v2, float o, vec2 c, out vec3 lam) {
    float s0, s1, s2;
    float e0 = hp_edge(v1, v2, c, s0) * s0 * o;   // opposite v0
    float e1 = hp_edge(v2, v0, c, s1) * s1 * o;
    float e2 = hp_edge(v0, v1, c, s2) * s2 * o;
    lam = vec3(e0, e1, e2);
    return (e0 > 0.0 || (e0 == 0.0 && s0 * o > 0.0)) && (e1 > 0.0 || (e1 == 0.0 && s1 * o > 0.0))
        && (e2 > 0.0 || (e2 == 0.0 && s2 * o > 0.0));
}

// narrow [lo, hi] (x on the row at height cy) to where the triangle's edge p -> q has c on its inner
// side (orientation o), a loose bound: the exact tests decide
void hp_span(inout float lo, inout float hi, vec2 p, vec2 q, float o, float cy) {
    // inner side: o x cross(q - p, c - p) >= 0, linear in c.x: A x + B >= 0
    vec2 e = q - p;
    float A = -o * e.y, B = o * (e.x * (cy - p.y) + e.y * p.x);
    if (abs(A) < 1e-9) {
        if (B < -1e-6) hi = -1e30;
    } else if (A > 0.0) {
        lo = max(lo, -B / A);
    } else {
        hi = min(hi, -B / A);
    }
}

void hp_tri_span(inout float lo, inout float hi, vec2 v0, vec2 v1, vec2 v2, float o, float cy) {
    float l = -1e30, h = 1e30;
    if (o != 0.0) {
        hp_span(l, h, v0, v1, o, cy);
        hp_span(l, h, v1, v2, o, cy);
        hp_span(l, h, v2, v0, o, cy);
    }
    if (l <= h) {
        lo = min(lo, l);
        hi = max(hi, h);
    }
}


// A quad's pixels, walked: the triangles (aL, aR, bL) and (aR, bR, bL) (a triangle strip's two between
// rows a and b), within the pixels [lo, hi]. One loop over rows and their spans, a pixel at a time (not
// a loop in a loop: the lanes of a SIMD register run as long as the longest of them).
struct HpWalk {
    vec2 aL, aR, bL, bR;
    float o1, o2;      // the triangles' orientations (0: degenerate)
    ivec2 lo, hi;      // the pixels that may be in it
    int y, x, x_end;   // where the walk is
};

HpWalk hp_walk_begin(vec2 aL, vec2 aR, vec2 bL, vec2 bR, ivec2 clip_lo, ivec2 clip_hi) {
    HpWalk w;
    w.aL = aL; w.aR = aR; w.bL = bL; w.bR = bR;
    w.o1 = sign(hp_cross(aR - aL, bL - aL));
    w.o2 = sign(hp_cross(bR - aR, bL - aR));
    vec2 lo = min(min(aL, aR), min(bL, bR)), hi = max(max(aL, aR), max(bL, bR));
    w.lo = max(ivec2(ceil(lo - 0.5)), clip_lo);   // pixel centres (x + 0.5) in [lo, hi]
    w.hi = min(ivec2(floor(hi - 0.5)), clip_hi);
    w.y = w.lo.y - 1;
    w.x = 0;
    w.x_end = -1;
    return w;
}

// The next pixel of the quad and the weights of aL, aR, bL, bR at its centre (summing to 1); false at
// the end.
bool hp_walk_next(inout HpWalk w, out ivec2 pixel, out vec4 k) {
    while (true) {
        if (w.x > w.x_end) {
            if (++w.y > w.hi.y) return false;
            // the row's pixels within either triangle (a pixel's margin either way: the tests decide)
            float cy = float(w.y) + 0.5, lo_x = 1e30, hi_x = -1e30;
            hp_tri_span(lo_x, hi_x, w.aL, w.aR, w.bL, w.o1, cy);
            hp_tri_span(lo_x, hi_x, w.aR, w.bR, w.bL, w.o2, cy);
            w.x = max(w.lo.x, int(ceil(max(lo_x, -1e9) - 0.5)) - 1);
            w.x_end = min(w.hi.x, int(floor(min(hi_x, 1e9) - 0.5)) + 1);
            continue;
        }
        pixel = ivec2(w.x++, w.y);
        vec2 c = vec2(pixel) + 0.5;
        vec3 lam;
        if (w.o1 != 0.0 && hp_in_triangle(w.aL, w.aR, w.bL, w.o1, c, lam)) {
            k = vec4(lam.x, lam.y, lam.z, 0.0);
        } else if (w.o2 != 0.0 && hp_in_triangle(w.aR, w.bR, w.bL, w.o2, c, lam)) {
            k = vec4(0.0, lam.x, lam.z, lam.y);
        } else {
            continue;
        }
        k /= k.x + k.y + k.z + k.w;
        return true;
    }
}

#version 430
// shadow_ribbon.vert.glsl: a cubic Bezier hair as a ribbon facing the light, for the shadow passes.
//
// Instanced: one instance per hair (its 4 control points, widths and opacities are per-instance
// attributes), 2 * (HP_SM_SEGMENTS + 1) vertices of a triangle strip along it. The ribbon is expanded
// in texel space perpendicular to the projected tangent (a ribbon facing the light projects to its full
// width), so its width in texels is exact.
//
// Sub-texel coverage: the quad is widened each side by hp_sm_dilate (|n.x| + |n.y|) texels (0.375 for the
// deep and opacity passes: every texel with one of its 16 samples inside the true ribbon gets a fragment)
// and the fragment shader tests its samples against the true half-width (shadow_coverage.glsl).
// Thin hair: narrower than hp_sm_min_width texels it is drawn that wide with its opacity scaled by
// width / min_width, which keeps its coverage (the expected light it stops) and avoids sample aliasing.
#include "shadow_frame.glsl"

in vec3 in_p0;
in vec3 in_p1;
in vec3 in_p2;
in vec3 in_p3;
in vec2 in_width;     // root, tip
in vec2 in_opacity;   // root, tip

uniform float hp_sm_dilate;      // texels added each side
uniform float hp_sm_min_width;   // texels

noperspective out float v_across;   // signed distance from the centre line, texels
noperspective out float v_half;     // half the drawn width, texels
noperspective out vec2 v_normal;    // unit texel-space normal of the centre line
noperspective out float v_alpha;    // opacity x thin-hair reduction
noperspective out float v_depth;    // linear light depth, world units

vec3 bezier(float t) {
    float s = 1.0 - t;
    return s * s * s * in_p0 + 3.0 * s * s * t * in_p1 + 3.0 * s * t * t * in_p2 + t * t * t * in_p3;
}

vec3 bezier_d(float t) {
    float s = 1.0 - t;
    return 3.0 * s * s * (in_p1 - in_p0) + 6.0 * s * t * (in_p2 - in_p1) + 3.0 * t * t * (in_p3 - in_p2);
}

void main() {
    int k = gl_VertexID >> 1;
    float side = (gl_VertexID & 1) == 0 ? -1.0 : 1.0;
    float t = float(k) / float(HP_SM_SEGMENTS);
    vec3 P = bezier(t);
    vec3 D = bezier_d(t);
    vec4 c = hp_sm_M * vec4(P, 1.0);
    vec4 dc = hp_sm_M * vec4(D, 0.0);
    v_depth = c.z;
    if (c.w <= 1e-6) {   // behind a spot light: outside the clip volume
        gl_Position = vec4(0.0, 0.0, 2.0, 1.0);
        v_across = v_half = v_alpha = 0.0;
        v_normal = vec2(0.0);
        return;
    }
    vec2 px = (c.xy / c.w * 0.5 + 0.5) * hp_sm_res;
    vec2 dpx = (dc.xy * c.w - c.xy * dc.w) / (c.w * c.w) * 0.5 * hp_sm_res;
    // a hair pointing at the light has no projected tangent: any normal will do
    vec2 n = dot(dpx, dpx) > 1e-12 ? normalize(vec2(-dpx.y, dpx.x)) : vec2(1.0, 0.0);
    float texel = hp_sm_texel.x + hp_sm_texel.y * c.z;
    float w = mix(in_width.x, in_width.y, t) / texel;
    float drawn = max(w, hp_sm_min_width);
    // dilation: the outermost samples are 0.375 texel from the centre along each axis, so a texel
    // with a sample inside the ribbon has its centre within 0.375 (|n.x| + |n.y|) of the ribbon's edge
    float extent = 0.5 * drawn + hp_sm_dilate * (abs(n.x) + abs(n.y));
    v_across = side * extent;
    v_half = 0.5 * drawn;
    v_normal = n;
    v_alpha = clamp(mix(in_opacity.x, in_opacity.y, t), 0.0, 1.0) * (drawn > 0.0 ? w / drawn : 0.0);
    vec2 q = px + n * (side * extent);
    gl_Position = vec4(q / hp_sm_res * 2.0 - 1.0, hp_sm_ndc_z(c.z), 1.0);
}

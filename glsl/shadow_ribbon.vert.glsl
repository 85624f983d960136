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

#include "shadow_ribbon.glsl"

void main() {
    int k = gl_VertexID >> 1;
    float side = (gl_VertexID & 1) == 0 ? -1.0 : 1.0;
    HpSmVertex v = hp_sm_vertex(in_p0, in_p1, in_p2, in_p3, in_width, in_opacity, float(k) / float(HP_SM_SEGMENTS));
    v_depth = v.depth;
    if (v.behind) {   // behind a spot light: outside the clip volume
        gl_Position = vec4(0.0, 0.0, 2.0, 1.0);
        v_across = v_half = v_alpha = 0.0;
        v_normal = vec2(0.0);
        return;
    }
    v_across = side * v.extent;
    v_half = v.half_w;
    v_normal = v.normal;
    v_alpha = v.alpha;
    vec2 q = v.px + v.normal * (side * v.extent);
    gl_Position = vec4(q / hp_sm_res * 2.0 - 1.0, hp_sm_ndc_z(v.depth), 1.0);
}

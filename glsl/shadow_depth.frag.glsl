#version 430
// shadow_depth.frag.glsl: the nearest depth (linear, world units) per texel; the depth test keeps the
// nearest. Used for the skin's depth, the PCF depth map and the deep opacity map's front.
// HP_SM_RIBBON: hair ribbons (shadow_ribbon.vert.glsl); with HP_SM_COVERAGE a fragment counts only if
// one of its 16 samples is inside the true ribbon (the quad being dilated), as in the deep pass.
#ifdef HP_SM_RIBBON
noperspective in float v_across;
noperspective in float v_half;
noperspective in vec2 v_normal;
noperspective in float v_alpha;
noperspective in float v_depth;
#ifdef HP_SM_COVERAGE
#include "shadow_coverage.glsl"
#endif
#else
in float v_depth;
#endif
out float out_depth;

void main() {
#if defined(HP_SM_RIBBON) && defined(HP_SM_COVERAGE)
    if (hp_sm_coverage(v_across, v_normal, v_half) == 0u) discard;
#endif
    out_depth = v_depth;
}

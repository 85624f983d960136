#version 430
// shadow_cull.frag.glsl: the deep pass's depth buffer, from the skin's nearest depth (shadow cull).
//
// Each texel's depth is the skin's depth there plus a margin, in the window depth the ribbons are drawn
// with (shadow_ribbon.vert.glsl: hp_sm_ndc_z of the linear light depth, mapped to [0, 1]); 1 (the far
// plane) where there is no skin. The deep pass then draws hair with the depth test LEQUAL and no depth
// writes, so a hair fragment behind the skin is culled before its fragment shader runs. The resolve
// still cuts each list exactly at the skin (shadow_resolve.comp.glsl ignores depth >= skin), so the
// margin only has to cover the rounding between the two depths: culling never removes a fragment the
// resolve would keep, and the map's nodes are the same with or without it.
#include "shadow_frame.glsl"

uniform sampler2D hp_sm_skin;   // skin depth (R32F, linear light depth), >= 1e29 where there is none
uniform float hp_sm_margin;     // world units added to the skin's depth

void main() {
    float z = texelFetch(hp_sm_skin, ivec2(gl_FragCoord.xy), 0).r;
    gl_FragDepth = z < 1e29 ? clamp(0.5 * hp_sm_ndc_z(z + hp_sm_margin) + 0.5, 0.0, 1.0) : 1.0;
}

#version 430
// shadow_opacity.frag.glsl: the deep opacity map's layers (Yuksel & Keyser 2008). Each hair fragment
// adds its optical depth -ln(1 - opacity x coverage) to the layer its depth falls in, counted from the
// nearest hair of its texel (hp_sm_front); additive blending sums them. Fragments past the last layer
// go into it, so that far hair still shadows.
#include "shadow_coverage.glsl"

uniform sampler2D hp_sm_front;   // nearest hair depth, R32F
uniform vec4 hp_sm_layers;       // where each layer ends, as depth past the front

noperspective in float v_across;
noperspective in float v_half;
noperspective in vec2 v_normal;
noperspective in float v_alpha;
noperspective in float v_depth;

out vec4 out_tau;

void main() {
    uint mask = hp_sm_coverage(v_across, v_normal, v_half);
    if (mask == 0u) discard;
    float a = v_alpha * float(bitCount(mask)) / 16.0;
    float tau = -log(max(1.0 - a, 1e-6));
    float dz = v_depth - texelFetch(hp_sm_front, ivec2(gl_FragCoord.xy), 0).r;
    vec4 t = vec4(0.0);
    if (dz < hp_sm_layers.x) t.x = tau;
    else if (dz < hp_sm_layers.y) t.y = tau;
    else if (dz < hp_sm_layers.z) t.z = tau;
    else t.w = tau;
    out_tau = t;
}

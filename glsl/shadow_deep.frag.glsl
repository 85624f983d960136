#version 430
// shadow_deep.frag.glsl: every hair fragment seen from the light, appended to its texel's list
// (Lokovic & Veach 2000 §3): depth, opacity and the mask of the texel's 16 samples it covers.
// The list is resolved, sorted and compressed by shadow_resolve.comp.glsl. Fragments past the
// pool's capacity are counted but not stored: the host sees the count and builds again, larger.
//
// Slots are taken from HP_SM_REGIONS regions of the arrays, one counter each (64 bytes apart), chosen
// by the fragment's 64 x 64 tile (llvmpipe's bin: one raster thread at a time): two threads shading
// neighbouring tiles count on different cache lines and store into different ones, instead of sharing
// one counter and interleaving their stores line by line. A region that is full sends the rest to the
// shared spare part after the regions (its own counter). The lists' order is not the map's: the
// resolve sorts them (any order gives the same nodes). HP_SM_REGIONS = 0: one counter for all.
layout(early_fragment_tests) in;

#include "shadow_append.glsl"

noperspective in float v_across;
noperspective in float v_half;
noperspective in vec2 v_normal;
noperspective in float v_alpha;
noperspective in float v_depth;

void main() {
    hp_sm_append(ivec2(gl_FragCoord.xy), v_across, v_half, v_normal, v_alpha, v_depth);
}

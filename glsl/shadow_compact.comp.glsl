#version 430
// shadow_compact.comp.glsl: copy each texel's nodes from the resolve's scratch space into the pool,
// contiguous, at the offsets the host computed (an exclusive prefix sum of the node counts).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer HpSmScratch { uint hp_sm_scratch[]; };
layout(std430, binding = 1) readonly buffer HpSmCounts { uvec2 hp_sm_counts[]; };
layout(std430, binding = 2) readonly buffer HpSmOffsets { uint hp_sm_offsets[]; };
layout(std430, binding = 3) writeonly buffer HpSmPool { uint hp_sm_pool[]; };

uniform uint hp_sm_n;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_sm_n) return;
    uvec2 c = hp_sm_counts[i];
    uint o = hp_sm_offsets[i];
    for (uint k = 0u; k < c.y; ++k) hp_sm_pool[o + k] = hp_sm_scratch[c.x + k];
}

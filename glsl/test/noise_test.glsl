#version 430
// in: (p.x, p.y, seed bits, x bits); out: (value noise, hash01(hash(x)), low 16 bits, high 16 bits of hash(x))
#define HP_IN 1
#define HP_OUT 1
#include "test/harness.glsl"
#include "noise.glsl"
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0);
    uint seed = floatBitsToUint(a.z), x = floatBitsToUint(a.w);
    uint h = hp_hash(x);
    hp_output(i, 0, vec4(hp_value_noise(a.xy, seed), hp_hash01(h), float(h & 0xffffu), float(h >> 16)));
}

// harness.glsl: the common frame of the shader-math test harnesses (tests/test_shading*.py).
// Each harness reads HP_IN vec4s per sample from binding 0 and writes HP_OUT vec4s to binding 1;
// hp_test_n samples, 64 per work group.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer HpTestIn { vec4 hp_in[]; };
layout(std430, binding = 1) writeonly buffer HpTestOut { vec4 hp_out[]; };
uniform uint hp_test_n;

vec4 hp_input(uint i, int k) { return hp_in[i * uint(HP_IN) + uint(k)]; }
void hp_output(uint i, int k, vec4 value) { hp_out[i * uint(HP_OUT) + uint(k)] = value; }

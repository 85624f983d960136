#version 430
// shadow_skin.vert.glsl: the skin's triangles seen from the light (an opaque occluder).
#include "shadow_frame.glsl"

in vec3 in_position;
out float v_depth;   // perspective-correct: linear in world space

void main() {
    vec4 c = hp_sm_M * vec4(in_position, 1.0);
    v_depth = c.z;
    // z chosen so that z / w is the linear depth's NDC: a monotonic depth buffer for both kinds
    gl_Position = vec4(c.xy, hp_sm_ndc_z(c.z) * c.w, c.w);
}

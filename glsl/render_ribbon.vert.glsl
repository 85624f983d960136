#version 430
// render_ribbon.vert.glsl: one point per hair, no attributes; the geometry shader does the work.
// gl_VertexID counts from the draw's `first`, so it is the hair's index in the hair texture.
flat out uint vs_hair;

void main() {
    vs_hair = uint(gl_VertexID);
    gl_Position = vec4(0.0);
}

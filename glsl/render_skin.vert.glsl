#version 430
// render_skin.vert.glsl: the posed skin mesh (unwelded triangles: per-corner UVs survive seams).
// HP_SKIN_MSAA: centroid outputs, as the fragment shader's inputs (the multisampled pass).
#ifdef HP_SKIN_MSAA
#define HP_SKIN_OUT centroid out
#else
#define HP_SKIN_OUT out
#endif
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 hp_view_proj;

HP_SKIN_OUT vec3 s_position;
HP_SKIN_OUT vec3 s_normal;
HP_SKIN_OUT vec2 s_uv;

void main() {
    s_position = in_position;
    s_normal = in_normal;
    s_uv = in_uv;
    gl_Position = hp_view_proj * vec4(in_position, 1.0);
}

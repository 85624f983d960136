#version 430
// render_skin.vert.glsl: the posed skin mesh (unwelded triangles: per-corner UVs survive seams).
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 hp_view_proj;

out vec3 s_position;
out vec3 s_normal;
out vec2 s_uv;

void main() {
    s_position = in_position;
    s_normal = in_normal;
    s_uv = in_uv;
    gl_Position = hp_view_proj * vec4(in_position, 1.0);
}

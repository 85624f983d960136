#version 430
// render_skin_motion.vert.glsl: the skin's part of the motion layer (hairpass/render/skin.py,
// render_motion): each corner where it is now and where it is on the next frame, both projected.
in vec3 in_position;
in vec3 in_next;

uniform mat4 hp_view_proj;

out vec4 s_now;
out vec4 s_next;

void main() {
    s_now = hp_view_proj * vec4(in_position, 1.0);
    s_next = hp_view_proj * vec4(in_next, 1.0);
    gl_Position = s_now;
}

#version 430
// render_skin_motion.frag.glsl: the pixels the skin seen at this pixel moves by to the next frame, as
// the hair's motion is measured (render_resolve.comp.glsl, hp_window: (ndc / 2 + 1/2) x resolution).
// The clip positions are interpolated perspective-correctly, so s_next is the next frame's position of
// the very surface point seen here, projected. B: 1 where the skin covers the pixel's centre.
in vec4 s_now;
in vec4 s_next;

uniform vec2 hp_resolution;

layout(location = 0) out vec4 out_motion;

void main() {
    vec2 now = (s_now.xy / s_now.w * 0.5 + 0.5) * hp_resolution;
    vec2 next = s_next.w > 1e-6 ? (s_next.xy / s_next.w * 0.5 + 0.5) * hp_resolution : now;
    out_motion = vec4(next - now, 1.0, 0.0);
}

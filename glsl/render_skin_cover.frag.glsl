#version 430
// render_skin_cover.frag.glsl: the skin's coverage alone (hairpass/render/skin.py, skin_samples > 1):
// every sample the mesh covers is 1, so the multisampled target's box resolve is the pixel's coverage.
layout(location = 0) out vec4 out_cover;

void main() {
    out_cover = vec4(1.0);
}

// render_ribbon_in.glsl: what render_ribbon.geom.glsl hands each ribbon fragment (see its outputs).
flat in uint g_hair;
in float g_v;
noperspective in float g_across;
noperspective in vec2 g_along;
noperspective in vec2 g_perp;
noperspective in float g_half;
noperspective in float g_true;
noperspective in float g_alpha;
in vec3 g_pos;
flat in vec3 g_bow;

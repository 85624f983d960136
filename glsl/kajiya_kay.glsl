// kajiya_kay.glsl: the Kajiya-Kay specular highlight (Kajiya & Kay 1989, thesis §6.1) with
// Scheuermann's shifted tangents for two lobes (Scheuermann 2004, "Hair rendering and shading").
//
// Conventions (DESIGN "Kajiya-Kay sign"):
//   T  unit hair tangent, pointing root -> tip (the direction v increases)
//   L  unit vector from the hair point TOWARD the light
//   E  unit vector from the hair point TOWARD the eye
//   N  unit hair normal, perpendicular to T (hair_shading.glsl uses the ribbon's normal, the part of
//      E perpendicular to T)
//
// Specular:   spec = max(0, sin(T,L) sin(T,E) - (T.L)(T.E))^p
// Writing θi = asin(T.L), θr = asin(T.E) (longitudinal angles, positive toward the tip), the bracket
// is cos(θi + θr): it is 1 exactly when θr = -θi, i.e. E lies on the cone of mirror directions of L
// around T. (The thesis' "+" holds only for L pointing from the light, the incident direction.)
//
// Shifted tangent:  T' = normalize(T + s N),  a tilt of the tangent toward N by δ = atan(s).
// For L and E on N's side of the hair (in the plane of T and N) θ' = θ + δ for both, so the peak
// moves to θr = -θi - 2δ: s > 0 swings the lobe TOWARD THE ROOT (θr decreases, toward -T) by 2δ,
// s < 0 toward the tip. Out of that plane the swing is smaller (between 0 and 2δ, as the light's
// azimuth goes round) but keeps its sign while N.L > 0: this is Scheuermann's approximation of
// Marschner's longitudinal shifts (R toward the root, TRT toward the tip, Marschner 2003 §4).
// "Toward the root" is said of the lobe's DIRECTION (as Marschner says it). What a picture shows is
// its consequence: on hair combed over a curve the primary's bright band lands on hair turned further
// toward the eye, i.e. nearer the TIPS, and the secondary's nearer the roots (how Scheuermann's
// slides describe it). Both are tested (tests/test_shading.py); docs/img/shading_lobes.png shows it.
//
// numpy twins: hairpass.shading.kk_specular, shift_tangent.
#ifndef HP_KAJIYA_KAY_GLSL
#define HP_KAJIYA_KAY_GLSL

// T' = normalize(T + s N): s > 0 moves the lobe toward the root, s < 0 toward the tip.
vec3 hp_shift_tangent(vec3 T, vec3 N, float s) {
    return normalize(T + s * N);
}

// cos(θi + θr) = sin(T,L) sin(T,E) - (T.L)(T.E), in [-1, 1]; 1 on the specular cone.
float hp_kk_cone_cosine(vec3 T, vec3 L, vec3 E) {
    float tl = clamp(dot(T, L), -1.0, 1.0);
    float te = clamp(dot(T, E), -1.0, 1.0);
    return sqrt(1.0 - tl * tl) * sqrt(1.0 - te * te) - tl * te;
}

// The Kajiya-Kay lobe max(0, cos(θi + θr))^p, p > 0 (larger p: sharper).
float hp_kk_specular(vec3 T, vec3 L, vec3 E, float p) {
    return pow(max(hp_kk_cone_cosine(T, L, E), 0.0), p);
}

// Kajiya-Kay diffuse sin(T, L) (the cylinder's diffuse; blended_normal.glsl gives the same at N_cyl).
float hp_kk_diffuse(vec3 T, vec3 L) {
    float tl = clamp(dot(T, L), -1.0, 1.0);
    return sqrt(1.0 - tl * tl);
}

#endif

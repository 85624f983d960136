// blended_normal.glsl: the diffuse normal of a hair, between the skin's normal and a cylinder's
// (thesis §6.2 after Bredow 2000, as DESIGN "Blended diffuse normal" decides: the thesis' formula
// N = αS + (1-α)(S×T) contradicts its text, since S×T vanishes for hair standing up).
//
// Conventions: T unit tangent root -> tip; S unit skin normal at the root (outward); L unit vector
// from the hair point TOWARD the light.
//
//   cylinder normal  Nc = normalize(L - (L.T) T)      the normal in the plane of T and L, so that
//                                                      Nc.L = sin(T,L) (Kajiya-Kay's diffuse)
//   standing weight  w  = asin(|S.T|) / (π/2)          the hair's angle above the skin, 0 (lying
//                                                      flat) .. 1 (standing straight up), linear in angle
//   blended normal   N  = normalize((1 - w) S + w Nc)
//   diffuse          max(0, N.L)
//
// Limits (tested): w = 0 → N = S (lit like the skin); w = 1 → N = Nc, N.L = sin(T,L).
// (1-w)S + wNc never vanishes: for 0 < w < 1, S has a component along T and Nc has none.
// Where L is parallel to T, Nc is undefined and sin(T,L) = 0: Nc falls back to the part of S
// perpendicular to T (any normal gives N.L = 0 there).
//
// numpy twins: hairpass.shading.stand_weight, cylinder_normal, blended_normal.
#ifndef HP_BLENDED_NORMAL_GLSL
#define HP_BLENDED_NORMAL_GLSL

// asin(x) for x in [0, 1] to 2e-8 (Abramowitz & Stegun 4.4.46): drivers' own asin differ (llvmpipe's
// is ~2.5e-4 off), this one gives the same weight everywhere.
float hp_asin01(float x) {
    float p = -0.0012624911;
    p = p * x + 0.0066700901;
    p = p * x - 0.0170881256;
    p = p * x + 0.0308918810;
    p = p * x - 0.0501743046;
    p = p * x + 0.0889789874;
    p = p * x - 0.2145988016;
    p = p * x + 1.5707963050;
    return 1.57079632679 - sqrt(1.0 - x) * p;
}

float hp_stand_weight(vec3 T, vec3 S) {
    return hp_asin01(clamp(abs(dot(T, S)), 0.0, 1.0)) * (2.0 / 3.14159265358979);
}

vec3 hp_cylinder_normal(vec3 T, vec3 L, vec3 S) {
    vec3 n = L - dot(L, T) * T;
    float len = length(n);
    if (len > 1e-6) return n / len;
    n = S - dot(S, T) * T;
    len = length(n);
    if (len > 1e-6) return n / len;
    // T is along both L and S: any perpendicular will do
    n = abs(T.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    return normalize(n - dot(n, T) * T);
}

vec3 hp_blended_normal(vec3 T, vec3 S, vec3 L) {
    float w = hp_stand_weight(T, S);
    return normalize(mix(S, hp_cylinder_normal(T, L, S), w));
}

// max(0, N.L) with the blended normal: the hair's diffuse term (no colour, no light colour).
float hp_blended_diffuse(vec3 T, vec3 S, vec3 L) {
    return max(dot(hp_blended_normal(T, S, L), L), 0.0);
}

#endif

/* pm_math.h — small inline vector maths for the renderer: float3, RGB colours, orthonormal
 * bases and 4x4 affine transforms. Everything here is header-only and allocation-free. */
#ifndef PM_MATH_H
#define PM_MATH_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#define PM_PI 3.14159265358979323846f
#define PM_INV_PI 0.31830988618379067154f
#define PM_INV_2PI 0.15915494309189533577f
#define PM_INV_4PI 0.07957747154594766788f

typedef struct { float x, y, z; } float3;
typedef float3 rgb; /* linear RGB radiometric quantity */

static inline float3 f3(float x, float y, float z) { float3 r = {x, y, z}; return r; }
static inline float3 f3s(float s) { return f3(s, s, s); }
static inline float3 f3_add(float3 a, float3 b) { return f3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline float3 f3_sub(float3 a, float3 b) { return f3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline float3 f3_mul(float3 a, float3 b) { return f3(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline float3 f3_div(float3 a, float3 b) { return f3(a.x / b.x, a.y / b.y, a.z / b.z); }
static inline float3 f3_scale(float3 a, float s) { return f3(a.x * s, a.y * s, a.z * s); }
static inline float3 f3_neg(float3 a) { return f3(-a.x, -a.y, -a.z); }
static inline float3 f3_madd(float3 a, float3 b, float s) { return f3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s); }
static inline float f3_dot(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline float3 f3_cross(float3 a, float3 b)
{
    return f3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline float f3_len2(float3 a) { return f3_dot(a, a); }
static inline float f3_len(float3 a) { return sqrtf(f3_dot(a, a)); }
static inline float3 f3_norm(float3 a)
{
    float l = f3_len(a);
    return l > 0.0f ? f3_scale(a, 1.0f / l) : a;
}
static inline float3 f3_min(float3 a, float3 b) { return f3(fminf(a.x, b.x), fminf(a.y, b.y), fminf(a.z, b.z)); }
static inline float3 f3_max(float3 a, float3 b) { return f3(fmaxf(a.x, b.x), fmaxf(a.y, b.y), fmaxf(a.z, b.z)); }
static inline float3 f3_abs(float3 a) { return f3(fabsf(a.x), fabsf(a.y), fabsf(a.z)); }
static inline float f3_maxc(float3 a) { return fmaxf(a.x, fmaxf(a.y, a.z)); }
static inline float f3_avg(float3 a) { return (a.x + a.y + a.z) * (1.0f / 3.0f); }
static inline float f3_get(float3 a, int i) { return i == 0 ? a.x : (i == 1 ? a.y : a.z); }
static inline bool f3_is_zero(float3 a) { return a.x == 0.0f && a.y == 0.0f && a.z == 0.0f; }
static inline bool f3_is_finite(float3 a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }
static inline float rgb_luminance(rgb c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

static inline float pm_clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
static inline float pm_sqr(float v) { return v * v; }
static inline float pm_safe_sqrt(float v) { return sqrtf(fmaxf(v, 0.0f)); }

/* Reflect wo about n (both pointing away from the surface). */
static inline float3 f3_reflect(float3 wo, float3 n) { return f3_sub(f3_scale(n, 2.0f * f3_dot(wo, n)), wo); }

/* Orthonormal basis around a unit normal (Duff et al. 2017, branchless). */
typedef struct { float3 s, t, n; } pm_frame;
static inline pm_frame pm_frame_from_normal(float3 n)
{
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    pm_frame f;
    f.s = f3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.t = f3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}
static inline float3 pm_frame_to_local(const pm_frame *f, float3 v)
{
    return f3(f3_dot(v, f->s), f3_dot(v, f->t), f3_dot(v, f->n));
}
static inline float3 pm_frame_to_world(const pm_frame *f, float3 v)
{
    return f3_add(f3_add(f3_scale(f->s, v.x), f3_scale(f->t, v.y)), f3_scale(f->n, v.z));
}

/* Affine transform: row-major 3x4 matrix, p' = M p + t. */
typedef struct { float m[3][4]; } pm_xform;
static inline pm_xform pm_xform_identity(void)
{
    pm_xform x = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};
    return x;
}
static inline float3 pm_xform_point(const pm_xform *x, float3 p)
{
    return f3(x->m[0][0] * p.x + x->m[0][1] * p.y + x->m[0][2] * p.z + x->m[0][3],
              x->m[1][0] * p.x + x->m[1][1] * p.y + x->m[1][2] * p.z + x->m[1][3],
              x->m[2][0] * p.x + x->m[2][1] * p.y + x->m[2][2] * p.z + x->m[2][3]);
}
static inline float3 pm_xform_vector(const pm_xform *x, float3 v)
{
    return f3(x->m[0][0] * v.x + x->m[0][1] * v.y + x->m[0][2] * v.z,
              x->m[1][0] * v.x + x->m[1][1] * v.y + x->m[1][2] * v.z,
              x->m[2][0] * v.x + x->m[2][1] * v.y + x->m[2][2] * v.z);
}
/* Compose a = a * b (apply b first). */
static inline pm_xform pm_xform_mul(const pm_xform *a, const pm_xform *b)
{
    pm_xform r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) {
            float v = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] + a->m[i][2] * b->m[2][j];
            if (j == 3) v += a->m[i][3];
            r.m[i][j] = v;
        }
    }
    return r;
}
/* Build scale, then rotate about x, then y, then z (degrees), then translate. */
static inline pm_xform pm_xform_trs(float3 translate, float3 rotate_deg, float3 scale)
{
    float d2r = PM_PI / 180.0f;
    float cx = cosf(rotate_deg.x * d2r), sx = sinf(rotate_deg.x * d2r);
    float cy = cosf(rotate_deg.y * d2r), sy = sinf(rotate_deg.y * d2r);
    float cz = cosf(rotate_deg.z * d2r), sz = sinf(rotate_deg.z * d2r);
    pm_xform S = {{{scale.x, 0, 0, 0}, {0, scale.y, 0, 0}, {0, 0, scale.z, 0}}};
    pm_xform Rx = {{{1, 0, 0, 0}, {0, cx, -sx, 0}, {0, sx, cx, 0}}};
    pm_xform Ry = {{{cy, 0, sy, 0}, {0, 1, 0, 0}, {-sy, 0, cy, 0}}};
    pm_xform Rz = {{{cz, -sz, 0, 0}, {sz, cz, 0, 0}, {0, 0, 1, 0}}};
    pm_xform T = {{{1, 0, 0, translate.x}, {0, 1, 0, translate.y}, {0, 0, 1, translate.z}}};
    pm_xform r = pm_xform_mul(&Rx, &S);
    r = pm_xform_mul(&Ry, &r);
    r = pm_xform_mul(&Rz, &r);
    return pm_xform_mul(&T, &r);
}
static inline float pm_xform_det3(const pm_xform *x)
{
    const float(*m)[4] = x->m;
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}
/* Normals transform by the inverse transpose: the cofactor matrix (up to scale). */
static inline float3 pm_xform_normal(const pm_xform *x, float3 n)
{
    const float(*m)[4] = x->m;
    float c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1], c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2],
          c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    float c10 = m[0][2] * m[2][1] - m[0][1] * m[2][2], c11 = m[0][0] * m[2][2] - m[0][2] * m[2][0],
          c12 = m[0][1] * m[2][0] - m[0][0] * m[2][1];
    float c20 = m[0][1] * m[1][2] - m[0][2] * m[1][1], c21 = m[0][2] * m[1][0] - m[0][0] * m[1][2],
          c22 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    float s = pm_xform_det3(x) < 0 ? -1.0f : 1.0f;
    return f3_norm(f3(s * (c00 * n.x + c01 * n.y + c02 * n.z), s * (c10 * n.x + c11 * n.y + c12 * n.z),
                      s * (c20 * n.x + c21 * n.y + c22 * n.z)));
}

#endif

/* photon_record.c — encoders of the 20-byte photon record (pm_photon_map.h): shared-exponent
 * RGBE power, the 2-byte (theta, phi) direction and the 1-byte octahedral surface normal.
 * Decoders are inline in the header.
 * Encoding runs once per stored photon, so it favours exactness over speed (double maths). */
#include <string.h>
#include <math.h>

#include "pm_photon_map.h"

/* Ward's RGBE (Graphics Gems II, "Real pixels") but rounding to nearest instead of truncating,
 * so the decoder uses the mantissa itself (no +0.5) and the largest channel's relative error
 * is at most 0.5/128. */
void pm_rgbe_encode(rgb c, uint8_t out[4]) { pm_rgbe_encode_dither(c, 0.5f, out); }

/* Mantissas are floor(v * scale + u): u = 0.5 rounds to nearest, u uniform in [0, 1) rounds
 * stochastically (E[floor(x + u)] = x). */
void pm_rgbe_encode_dither(rgb c, float u, uint8_t out[4])
{
    double du = u >= 0.0f && u < 1.0f ? (double)u : 0.5; /* also NaN */
    double v[3] = {c.x, c.y, c.z};
    double m = 0.0;
    for (int i = 0; i < 3; i++) {
        if (!(v[i] > 0.0)) v[i] = 0.0; /* negative and NaN */
        if (v[i] > 3.4e38) v[i] = 3.4e38; /* +inf */
        if (v[i] > m) m = v[i];
    }
    out[0] = out[1] = out[2] = out[3] = 0;
    if (m <= 0.0) return;
    int e;
    (void)frexp(m, &e);             /* m = f 2^e, f in [0.5, 1) */
    double scale = ldexp(1.0, 8 - e); /* m * scale in [128, 256) */
    if (floor(m * scale + du) >= 256.0) { /* rounding carried into the exponent */
        e++;
        scale *= 0.5;
    }
    if (e < -127) return; /* below the format: black */
    if (e > 127) {        /* above it: saturate */
        e = 127;
        scale = ldexp(1.0, 8 - e);
    }
    for (int i = 0; i < 3; i++) {
        double q = floor(v[i] * scale + du);
        out[i] = (uint8_t)(q > 255.0 ? 255.0 : q);
    }
    out[3] = (uint8_t)(e + 128);
}

/* theta = acos(z) in [0, pi] and phi = atan2(y, x) in [-pi, pi], each cut into 256 equal bins;
 * the decoder returns the bin centre (photon_dir_table.c). */
void pm_dir_encode(float3 w, uint8_t *theta, uint8_t *phi)
{
    double x = w.x, y = w.y, z = w.z;
    double len = sqrt(x * x + y * y + z * z);
    if (!(len > 0.0) || !isfinite(len)) {
        *theta = 0;
        *phi = 0;
        return;
    }
    z /= len;
    if (z > 1.0) z = 1.0;
    if (z < -1.0) z = -1.0;
    double t = acos(z) * (256.0 / M_PI);
    double p = (atan2(y, x) + M_PI) * (256.0 / (2.0 * M_PI));
    int ti = (int)t, pi = (int)p;
    *theta = (uint8_t)(ti > 255 ? 255 : ti);
    *phi = (uint8_t)(pi & 255); /* phi = pi wraps onto bin 0, the same meridian */
}

pm_photon pm_photon_make_rgbe(float3 pos, const uint8_t rgbe[4], float3 wi, unsigned flags)
{
    pm_photon p;
    p.pos[0] = pos.x;
    p.pos[1] = pos.y;
    p.pos[2] = pos.z;
    memcpy(p.rgbe, rgbe, sizeof p.rgbe);
    pm_dir_encode(wi, &p.theta, &p.phi);
    p.flags = (uint8_t)(flags & PM_PHOTON_USER_MASK & ~(PM_PHOTON_NORMAL | PM_PHOTON_NORMAL_HI));
    p.normal = 0;
    return p;
}

pm_photon pm_photon_make(float3 pos, rgb power, float3 wi, unsigned flags)
{
    uint8_t rgbe[4];
    pm_rgbe_encode(power, rgbe);
    return pm_photon_make_rgbe(pos, rgbe, wi, flags);
}

/* Octahedral map (Meyer et al. 2010): project onto |x| + |y| + |z| = 1, fold the lower half
 * over the diagonals, and cut the square [-1, 1]^2 into 32 x 32 cells. */
uint16_t pm_normal_encode(float3 n)
{
    double x = n.x, y = n.y, z = n.z;
    double l1 = fabs(x) + fabs(y) + fabs(z);
    if (!(l1 > 0.0) || !isfinite(l1)) return 0;
    double u = x / l1, v = y / l1;
    if (z < 0.0) {
        double uu = (1.0 - fabs(v)) * (u < 0.0 ? -1.0 : 1.0);
        double vv = (1.0 - fabs(u)) * (v < 0.0 ? -1.0 : 1.0);
        u = uu;
        v = vv;
    }
    int i = (int)floor((u + 1.0) * 16.0), j = (int)floor((v + 1.0) * 16.0);
    i = i < 0 ? 0 : i > 31 ? 31 : i;
    j = j < 0 ? 0 : j > 31 ? 31 : j;
    return (uint16_t)(i | (j << 5));
}

/* From the table (photon_dir_table.c; the raw decoder reads only these 10 bits): the
 * estimates' per-photon cosine paid ~55 instructions for f3_norm(pm_normal_decode_raw(c)). */
float3 pm_normal_decode(unsigned c) { return pm_normal_unit_table[c & 1023u]; }

void pm_photon_set_normal(pm_photon *p, float3 n)
{
    double l1 = fabs((double)n.x) + fabs((double)n.y) + fabs((double)n.z);
    p->flags &= (uint8_t)~(PM_PHOTON_NORMAL | PM_PHOTON_NORMAL_HI);
    p->normal = 0;
    if (!(l1 > 0.0) || !isfinite(l1)) return;
    unsigned c = pm_normal_encode(n);
    p->normal = (uint8_t)(c & 0xff);
    p->flags |= (uint8_t)(PM_PHOTON_NORMAL | ((c >> 2) & PM_PHOTON_NORMAL_HI));
}

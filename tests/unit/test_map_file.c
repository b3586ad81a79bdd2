/* test_map_file.c — the photon-map file (.pmaps, core/photon/photon_map_file.c): a round trip
 * keeps every record and fact bit for bit and renders the same pixels as tracing; truncated,
 * corrupted, foreign (version, layout, byte order) and lying files (counts larger than the
 * file, records not in kd-tree order, NaN radii and positions, bad split axes) are rejected
 * with a message saying why, never loaded. Lying headers get their checksums recomputed, so
 * the deeper checks (not only the checksum) are what rejects them. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "photon/pm_photon_map_file.h"
#include "pm_render.h"
#include "test_bundled.h"

static const char *const SETS[] = {"render.integrator=photonmap", "image.width=24", "image.height=24", "render.spp=1",
                                   "render.seed=3", "render.photons.global=4000", "render.photons.caustic=2000",
                                   "render.final_gather.rays=4", NULL};

typedef struct {
    pm_scene *scene;
    pm_pool *pool;
    pm_render_settings rs;
    struct pm_photon_maps *maps; /* traced */
    void *buf;                   /* its encoding */
    size_t len;
} fixture;

static fixture F;

static int setup(void **state)
{
    F.scene = ts_load_bundled("cornell-specular", SETS, &F.rs);
    F.pool = pm_pool_new(2);
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = F.scene;
    job.settings = F.rs;
    job.pool = F.pool;
    pm_error err;
    pm_error_clear(&err);
    if (pm_render_build_photon_maps(&job, &err) != PM_OK) fail_msg("build: %s", err.message);
    assert_non_null(job.maps);
    assert_non_null(job.maps->global);
    assert_non_null(job.maps->caustic);
    F.maps = job.maps;
    F.rs = job.settings; /* resolved */
    if (pm_photon_maps_encode(F.maps, "k-test", "decided\n", &F.buf, &F.len, &err) != PM_OK) fail_msg("%s", err.message);
    return 0;
}

static int teardown(void **state)
{
    pm_photon_maps_free(F.maps);
    free(F.buf);
    pm_pool_free(F.pool);
    pm_scene_free(F.scene);
    return 0;
}

/* A copy of the encoding to lie in; fix() recomputes both checksums. */
static unsigned char *copy(void)
{
    unsigned char *b = malloc(F.len);
    memcpy(b, F.buf, F.len);
    return b;
}
static void fix(unsigned char *b, size_t len)
{
    uint64_t p = pm_maps_checksum(b + 256, len - 256);
    memcpy(b + 240, &p, 8);
    uint64_t h = pm_maps_checksum(b, 248);
    memcpy(b + 248, &h, 8);
}
static size_t records_at(const unsigned char *b)
{
    uint32_t dl;
    memcpy(&dl, b + 36, 4);
    return 256 + ((dl + 7u) & ~7u);
}

/* Decode must fail with PM_ERR_INVALID and a message containing `why`. */
static void rejects(const unsigned char *b, size_t len, const char *why)
{
    struct pm_photon_maps *m = (void *)1;
    pm_error err;
    pm_error_clear(&err);
    pm_status s = pm_photon_maps_decode(b, len, NULL, &m, NULL, &err);
    if (s != PM_ERR_INVALID || !strstr(err.message, why))
        fail_msg("expected rejection \"%s\", got status %d: %s", why, (int)s, err.message);
    assert_null(m);
}

static void same_map(const pm_photon_map *a, const pm_photon_map *b)
{
    assert_int_equal(pm_photon_map_count(a), pm_photon_map_count(b));
    if (pm_photon_map_count(a))
        assert_memory_equal(pm_photon_map_photons(a), pm_photon_map_photons(b), pm_photon_map_count(a) * sizeof(pm_photon));
    float3 lo1, hi1, lo2, hi2;
    pm_photon_map_bounds(a, &lo1, &hi1);
    pm_photon_map_bounds(b, &lo2, &hi2);
    assert_memory_equal(&lo1, &lo2, sizeof lo1);
    assert_memory_equal(&hi1, &hi2, sizeof hi1);
}

static void test_round_trip(void **state)
{
    struct pm_photon_maps *m = NULL;
    pm_maps_file_info info;
    pm_error err;
    pm_error_clear(&err);
    assert_int_equal(pm_photon_maps_decode(F.buf, F.len, "k-test", &m, &info, &err), PM_OK);
    assert_string_equal(info.key, "k-test");
    assert_string_equal(info.decisions, "decided\n");
    assert_int_equal(info.version, PM_MAPS_FILE_VERSION);
    same_map(F.maps->global, m->global);
    same_map(F.maps->caustic, m->caustic);
    assert_true((F.maps->irradiance == NULL) == (m->irradiance == NULL));
    if (m->irradiance) same_map(F.maps->irradiance, m->irradiance);
    assert_true((F.maps->shadow == NULL) == (m->shadow == NULL));
    assert_int_equal(m->emitted, F.maps->emitted);
    assert_int_equal(m->emitted_global, F.maps->emitted_global);
    assert_int_equal(m->emitted_caustic, F.maps->emitted_caustic);
    assert_memory_equal(&m->global_radius, &F.maps->global_radius, sizeof(float));
    assert_memory_equal(&m->caustic_radius, &F.maps->caustic_radius, sizeof(float));
    /* encode(decode(x)) == x: nothing lost or added */
    void *again;
    size_t alen;
    assert_int_equal(pm_photon_maps_encode(m, "k-test", "decided\n", &again, &alen, &err), PM_OK);
    assert_int_equal(alen, F.len);
    /* the build times are kept too, so the whole file is identical */
    assert_memory_equal(again, F.buf, F.len);
    free(again);
    pm_maps_file_info_free(&info);
    pm_photon_maps_free(m);
}

/* Rendering with loaded maps gives exactly the pixels of a render that traces its own. */
static void test_render_identical(void **state)
{
    struct pm_photon_maps *m = NULL;
    pm_error err;
    pm_error_clear(&err);
    assert_int_equal(pm_photon_maps_decode(F.buf, F.len, NULL, &m, NULL, &err), PM_OK);
    pm_render_job a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    a.scene = b.scene = F.scene;
    a.settings = b.settings = F.rs;
    a.pool = b.pool = F.pool;
    b.maps = m;
    b.maps_origin = "a file";
    if (pm_render_run(&a, &err) != PM_OK) fail_msg("traced render: %s", err.message);
    if (pm_render_run(&b, &err) != PM_OK) fail_msg("loaded render: %s", err.message);
    assert_ptr_equal(b.maps, m); /* the loaded maps were used, not rebuilt */
    assert_true(a.stats.photons_s > 0 || a.maps != NULL);
    assert_int_equal(a.film.width, b.film.width);
    assert_int_equal(a.film.nlayers, b.film.nlayers);
    size_t n = (size_t)a.film.width * a.film.height * 3;
    double sum = 0;
    for (int l = 0; l < a.film.nlayers; l++) {
        assert_memory_equal(a.film.layers[l], b.film.layers[l], n * sizeof(float));
    }
    for (size_t i = 0; i < n; i++) sum += a.film.layers[0][i];
    assert_true(sum > 0); /* not two black images */
    pm_film_free(&a.film);
    pm_film_free(&b.film);
    pm_photon_maps_free(a.maps);
    pm_photon_maps_free(m);
}

static void test_truncated(void **state)
{
    size_t cuts[] = {0, 1, 8, 255, 256, 257, F.len / 2, F.len - 20, F.len - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++)
        rejects(F.buf, cuts[i], cuts[i] < 256 ? "truncated" : "truncated or lying counts");
    /* also with a valid checksum over the shorter payload: the size check still sees it */
    unsigned char *b = copy();
    fix(b, F.len - 20);
    rejects(b, F.len - 20, "truncated or lying counts");
    free(b);
}

static void test_corrupt(void **state)
{
    size_t at[] = {9, 50, 130, 300, records_at(F.buf) + 3, F.len / 2, F.len - 1};
    for (size_t i = 0; i < sizeof at / sizeof at[0]; i++) {
        unsigned char *b = copy();
        b[at[i]] ^= 0x10;
        struct pm_photon_maps *m = (void *)1;
        pm_error err;
        pm_error_clear(&err);
        if (pm_photon_maps_decode(b, F.len, NULL, &m, NULL, &err) != PM_ERR_INVALID)
            fail_msg("a flipped bit at byte %zu was accepted", at[i]);
        assert_null(m);
        free(b);
    }
    unsigned char *b = copy();
    b[F.len / 2] ^= 1;
    rejects(b, F.len, "payload checksum");
    free(b);
    b = copy();
    b[130] ^= 1;
    rejects(b, F.len, "header checksum");
    free(b);
    /* trailing bytes */
    b = malloc(F.len + 8);
    memcpy(b, F.buf, F.len);
    memset(b + F.len, 0, 8);
    fix(b, F.len + 8);
    rejects(b, F.len + 8, "trailing bytes");
    free(b);
}

static void put32(unsigned char *b, size_t at, uint32_t v) { memcpy(b + at, &v, 4); }

static void test_foreign(void **state)
{
    unsigned char *b = copy();
    memcpy(b, "PHOTMAPX", 8);
    rejects(b, F.len, "bad magic");
    memcpy(b, F.buf, F.len);
    put32(b, 8, 2);
    fix(b, F.len);
    rejects(b, F.len, "format version 2");
    memcpy(b, F.buf, F.len);
    put32(b, 12, 0x04030201u);
    fix(b, F.len);
    rejects(b, F.len, "byte order");
    memcpy(b, F.buf, F.len);
    put32(b, 16, PM_PHOTON_LAYOUT + 1);
    fix(b, F.len);
    rejects(b, F.len, "record layout");
    memcpy(b, F.buf, F.len);
    put32(b, 20, 24);
    fix(b, F.len);
    rejects(b, F.len, "record layout");
    free(b);
}

static void test_lying_counts(void **state)
{
    unsigned char *b = copy();
    uint64_t c;
    memcpy(&c, b + 128, 8);
    c += 1000;
    memcpy(b + 128, &c, 8);
    fix(b, F.len);
    rejects(b, F.len, "truncated or lying counts");
    memcpy(b, F.buf, F.len);
    c = (uint64_t)1 << 60; /* would overflow a size computation */
    memcpy(b + 128 + 8, &c, 8);
    fix(b, F.len);
    rejects(b, F.len, "at most");
    memcpy(b, F.buf, F.len);
    c = 5; /* shadow map absent but counted */
    memcpy(b + 128 + 24, &c, 8);
    fix(b, F.len);
    rejects(b, F.len, "absent");
    memcpy(b, F.buf, F.len);
    put32(b, 36, 1u << 30); /* decisions longer than allowed */
    fix(b, F.len);
    rejects(b, F.len, "decisions");
    free(b);
}

static void test_radii(void **state)
{
    float bad[] = {NAN, INFINITY, -1.0f};
    for (int i = 0; i < 3; i++)
        for (int which = 0; which < 2; which++) {
            unsigned char *b = copy();
            memcpy(b + 200 + 4 * which, &bad[i], 4);
            fix(b, F.len);
            rejects(b, F.len, "radii");
            free(b);
        }
}

/* The records of the global map: first photon at records_at(). */
static void test_not_kd_order(void **state)
{
    size_t r = records_at(F.buf);
    size_t n = pm_photon_map_count(F.maps->global);
    assert_true(n > 100);
    unsigned char *b = copy();
    /* swap the root with the last photon: a permutation, but not the tree's order */
    unsigned char t[sizeof(pm_photon)];
    memcpy(t, b + r, sizeof t);
    memcpy(b + r, b + r + (n - 1) * sizeof t, sizeof t);
    memcpy(b + r + (n - 1) * sizeof t, t, sizeof t);
    fix(b, F.len);
    rejects(b, F.len, "kd-tree order");
    /* a leaf moved across its grandparent's split: not the permutation the tree needs */
    memcpy(b, F.buf, F.len);
    pm_photon p;
    size_t leaf = n - 1, par = (leaf - 1) / 2;
    memcpy(&p, b + r + leaf * sizeof p, sizeof p);
    pm_photon q;
    memcpy(&q, b + r + par * sizeof q, sizeof q);
    int a = q.flags & PM_PHOTON_AXIS_MASK;
    p.pos[a] = leaf == 2 * par + 1 ? q.pos[a] + 1.0f : q.pos[a] - 1.0f;
    memcpy(b + r + leaf * sizeof p, &p, sizeof p);
    fix(b, F.len);
    rejects(b, F.len, "kd-tree order");
    /* a NaN position */
    memcpy(b, F.buf, F.len);
    float nan = NAN;
    memcpy(b + r + 7 * sizeof(pm_photon) + 4, &nan, 4);
    fix(b, F.len);
    rejects(b, F.len, "non-finite position");
    /* split axis 3 at the root */
    memcpy(b, F.buf, F.len);
    b[r + 18] |= 3;
    fix(b, F.len);
    rejects(b, F.len, "split axis");
    free(b);
}

static void test_key_and_files(void **state)
{
    struct pm_photon_maps *m = (void *)1;
    pm_maps_file_info info;
    pm_error err;
    pm_error_clear(&err);
    assert_int_equal(pm_photon_maps_decode(F.buf, F.len, "other", &m, &info, &err), PM_ERR_INVALID);
    assert_null(m);
    assert_non_null(strstr(err.message, "photon key k-test"));
    assert_string_equal(info.key, "k-test"); /* the facts are there even so */
    pm_maps_file_info_free(&info);
    char path[64];
    snprintf(path, sizeof path, "/tmp/pm-test-maps-%d.pmaps", (int)getpid());
    assert_int_equal(pm_photon_maps_write_file(path, F.maps, "k-test", NULL, &err), PM_OK);
    assert_int_equal(pm_photon_maps_read_file(path, "k-test", &m, &info, &err), PM_OK);
    assert_int_equal(info.file_bytes, F.len - 8); /* no decisions: 8 bytes less */
    same_map(F.maps->global, m->global);
    pm_photon_maps_free(m);
    pm_maps_file_info_free(&info);
    /* a file cut short on disk */
    assert_int_equal(truncate(path, 300), 0);
    assert_int_equal(pm_photon_maps_read_file(path, "k-test", &m, NULL, &err), PM_ERR_INVALID);
    assert_non_null(strstr(err.message, path));
    unlink(path);
    assert_int_equal(pm_photon_maps_read_file(path, NULL, &m, NULL, &err), PM_ERR_NOT_FOUND);
    /* key too long for the header */
    char longkey[200];
    memset(longkey, 'a', sizeof longkey - 1);
    longkey[sizeof longkey - 1] = 0;
    void *buf;
    size_t len;
    assert_int_equal(pm_photon_maps_encode(F.maps, longkey, NULL, &buf, &len, &err), PM_ERR_INVALID);
}

/* Empty maps and absent maps are both valid and stay what they were. */
static void test_empty(void **state)
{
    struct pm_photon_maps e;
    memset(&e, 0, sizeof e);
    e.global = pm_photon_map_build(NULL, 0);
    assert_non_null(e.global);
    void *buf;
    size_t len;
    pm_error err;
    pm_error_clear(&err);
    assert_int_equal(pm_photon_maps_encode(&e, "empty", NULL, &buf, &len, &err), PM_OK);
    assert_int_equal(len, 256);
    struct pm_photon_maps *m = NULL;
    assert_int_equal(pm_photon_maps_decode(buf, len, "empty", &m, NULL, &err), PM_OK);
    assert_non_null(m->global);
    assert_int_equal(pm_photon_map_count(m->global), 0);
    assert_null(m->caustic);
    pm_photon_maps_free(m);
    free(buf);
    pm_photon_map_free(e.global);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),   cmocka_unit_test(test_render_identical), cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_corrupt),      cmocka_unit_test(test_foreign),          cmocka_unit_test(test_lying_counts),
        cmocka_unit_test(test_radii),        cmocka_unit_test(test_not_kd_order),     cmocka_unit_test(test_key_and_files),
        cmocka_unit_test(test_empty),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}

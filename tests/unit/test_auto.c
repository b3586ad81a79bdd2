/* test_auto.c — the `auto` integrator (core/integrators/auto.c): on a diffuse scene lit by a
 * big area light it keeps path; on a caustic scene (light reaching the room through glass) it
 * picks a photon method; the choice and its explanation are in the decisions; and the choice
 * (and the predictions behind it) do not depend on the thread count. Only pm_render_resolve
 * runs (it makes the choice); rendering the chosen integrator is tested elsewhere.
 * Run from the repository root (or set PM_SOURCE_DIR). */
#include <limits.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pm_proto.h"
#include "pm_render.h"

static pm_pool *g_pool1, *g_pool2;

static int setup(void **state)
{
    g_pool1 = pm_pool_new(1);
    g_pool2 = pm_pool_new(2);
    return g_pool1 && g_pool2 ? 0 : -1;
}

static int teardown(void **state)
{
    pm_pool_free(g_pool1);
    pm_pool_free(g_pool2);
    return 0;
}

static pm_scene *load(const char *rel, pm_render_settings *rs)
{
    const char *root = getenv("PM_SOURCE_DIR") ? getenv("PM_SOURCE_DIR") : ".";
    char path[PATH_MAX], dir[PATH_MAX];
    snprintf(path, sizeof path, "%s/%s", root, rel);
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    char *text = NULL;
    pm_error err = {0};
    if (pm_read_file(path, &text, NULL, 64 << 20, &err) != PM_OK) fail_msg("cannot read %s: %s", path, err.message);
    pm_scene_desc d;
    if (pm_proto_parse_scene(text, strlen(text), dir, &d, rs, &err) != PM_OK) fail_msg("%s: %s (%s)", rel, err.message, err.field);
    free(text);
    pm_scene *s = NULL;
    if (pm_scene_build(&d, &s, &err) != PM_OK) fail_msg("build %s: %s", rel, err.message);
    pm_scene_desc_free(&d);
    return s;
}

static const char *chose(const pm_render_job *job)
{
    for (int i = 0; i < job->stats.ndecisions; i++)
        if (strncmp(job->stats.decisions[i], "auto: chose ", 12) == 0) return job->stats.decisions[i];
    return NULL;
}

/* Resolve the scene's job with integrator auto; returns the chosen integrator in out. */
static void choose(const char *rel, pm_pool *pool, float budget, char *out, size_t nout, char *why, size_t nwhy)
{
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = load(rel, &job.settings);
    snprintf(job.settings.integrator, sizeof job.settings.integrator, "auto");
    job.settings.stop.max_seconds = budget;
    job.pool = pool;
    job.reserve_s = -1.0;
    pm_error err = {0};
    if (pm_render_resolve(&job, &err) != PM_OK) fail_msg("resolve %s: %s", rel, err.message);
    const char *d = chose(&job);
    if (!d) fail_msg("%s: no \"auto: chose\" decision", rel);
    assert_non_null(strstr(d, "predicted rel. error"));
    assert_non_null(strstr(d, "path "));
    assert_non_null(strstr(d, "photonmap "));
    assert_non_null(strstr(d, "sppm "));
    snprintf(out, nout, "%s", job.settings.integrator);
    snprintf(why, nwhy, "%s", d);
    print_message("%s: %s\n", rel, d);
    pm_scene_free((pm_scene *)job.scene);
}

static void test_diffuse_picks_path(void **state)
{
    char it[32], why[200];
    choose("scenes/bench-real/floor.json", g_pool2, 5.0f, it, sizeof it, why, sizeof why);
    assert_string_equal(it, "path");
}

static void test_caustic_picks_photon_method(void **state)
{
    char it[32], why[200];
    choose("scenes/cornell-refraction.json", g_pool2, 5.0f, it, sizeof it, why, sizeof why);
    if (strcmp(it, "photonmap") != 0 && strcmp(it, "sppm") != 0) fail_msg("chose %s: %s", it, why);
}

static void test_choice_independent_of_threads(void **state)
{
    char a[32], b[32], wa[200], wb[200];
    /* no budget: every prediction is from counted work and deterministic pilots */
    choose("scenes/cornell-refraction.json", g_pool1, 0.0f, a, sizeof a, wa, sizeof wa);
    choose("scenes/cornell-refraction.json", g_pool2, 0.0f, b, sizeof b, wb, sizeof wb);
    assert_string_equal(a, b);
    assert_string_equal(wa, wb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_diffuse_picks_path),
        cmocka_unit_test(test_caustic_picks_photon_method),
        cmocka_unit_test(test_choice_independent_of_threads),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}

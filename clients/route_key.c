/* route_key.c — the farm routing key `photon submit` sends as the X-Photon-Key header, so that
 * an nginx in front of several photond nodes (deploy/nginx/, `hash $http_x_photon_key
 * consistent`) sends the jobs of one scene to the node holding its photon maps. For an inline
 * scene it is the scene's canonical photon key (pm_proto_photon_key: geometry, materials,
 * lights, photon settings, seed); for a bundled scene (only the daemon has the file) a SHA-256
 * of its name and the overrides that reach the photon maps (render.seed, render.photons.*).
 * Only routing depends on it: a wrong or missing key costs a cache miss, never a wrong image. */
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_proto.h"
#include "remote.h"

static void hex(const uint8_t *d, size_t n, char *out)
{
    for (size_t i = 0; i < n; i++) snprintf(out + 2 * i, 3, "%02x", d[i]);
}

void pm_remote_route_key(const json_t *req, char out[PM_ROUTE_KEY_LEN])
{
    out[0] = '\0';
    const json_t *scene = json_object_get(req, "scene"), *render = json_object_get(req, "render");
    const char *name = json_string_value(json_object_get(req, "scene_name"));
    if (json_is_object(scene)) {
        pm_scene_desc desc;
        memset(&desc, 0, sizeof desc);
        pm_render_settings rs;
        pm_error err;
        if (pm_proto_scene_from_json(scene, NULL, &desc, &rs, &err) == PM_OK &&
            pm_proto_apply_render(render, "render", &rs, &err) == PM_OK)
            pm_proto_photon_key(&desc, &rs, out);
        pm_scene_desc_free(&desc);
        return;
    }
    if (!name) return;
    struct sha256_ctx c;
    sha256_init(&c);
    sha256_update(&c, strlen("photond route v1") + 1, (const uint8_t *)"photond route v1");
    sha256_update(&c, strlen(name) + 1, (const uint8_t *)name);
    const char *keys[] = {"seed", "photons"};
    for (int i = 0; i < 2; i++) {
        const json_t *v = json_is_object(render) ? json_object_get(render, keys[i]) : NULL;
        char *s = v ? json_dumps(v, JSON_COMPACT | JSON_SORT_KEYS | JSON_ENCODE_ANY) : NULL;
        sha256_update(&c, strlen(keys[i]) + 1, (const uint8_t *)keys[i]);
        if (s) sha256_update(&c, strlen(s) + 1, (const uint8_t *)s);
        free(s);
    }
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_digest(&c, sizeof d, d);
    hex(d, sizeof d, out);
}

/* cache.c — LRU photon-map cache with reference counts. A doubly linked list in recency order
 * (head = most recent); lookups are linear, which is fine for the handful of map sets a few GB
 * can hold. An entry leaves the list when evicted; its maps are freed once no job holds them. */
#include "cache.h"

#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "pm_render.h"

struct pm_cache_ref {
    char key[160];
    char origin[192];
    struct pm_photon_maps *maps;
    size_t bytes;
    int refs;
    bool listed;                   /* in the LRU list (counted in bytes) */
    struct pm_cache_ref *prev, *next;
};

static struct {
    pthread_mutex_t mu;
    pm_cache_ref *head, *tail;
    size_t bytes, budget;
    int entries;
    uint64_t hits, misses, insertions, evictions;
} C = {.mu = PTHREAD_MUTEX_INITIALIZER};

void pm_cache_init(size_t budget_bytes) { C.budget = budget_bytes; }

static void unlink_entry(pm_cache_ref *e)
{
    if (e->prev)
        e->prev->next = e->next;
    else
        C.head = e->next;
    if (e->next)
        e->next->prev = e->prev;
    else
        C.tail = e->prev;
    e->prev = e->next = NULL;
    e->listed = false;
    C.bytes -= e->bytes;
    C.entries--;
}

static void push_front(pm_cache_ref *e)
{
    e->prev = NULL;
    e->next = C.head;
    if (C.head)
        C.head->prev = e;
    C.head = e;
    if (!C.tail)
        C.tail = e;
    e->listed = true;
    C.bytes += e->bytes;
    C.entries++;
}

/* Drop least recently used entries until `need` more bytes fit. Entries in use leave the list
 * but keep their maps until released. Returns entries to free now (refs == 0). */
static pm_cache_ref *evict_for(size_t need)
{
    pm_cache_ref *dead = NULL;
    while (C.tail && C.bytes + need > C.budget) {
        pm_cache_ref *e = C.tail;
        unlink_entry(e);
        C.evictions++;
        pm_log("photon cache: evicted %.16s... (%.1f MB)", e->key, (double)e->bytes / 1048576.0);
        if (e->refs == 0) {
            e->next = dead;
            dead = e;
        }
    }
    return dead;
}

static void free_list(pm_cache_ref *dead)
{
    while (dead) {
        pm_cache_ref *n = dead->next;
        pm_photon_maps_free(dead->maps);
        free(dead);
        dead = n;
    }
}

pm_cache_ref *pm_cache_get(const char *key)
{
    pthread_mutex_lock(&C.mu);
    pm_cache_ref *e = C.head;
    while (e && strcmp(e->key, key) != 0)
        e = e->next;
    if (e) {
        /* most recently used goes to the front */
        unlink_entry(e);
        push_front(e);
        e->refs++;
        C.hits++;
    } else {
        C.misses++;
    }
    pthread_mutex_unlock(&C.mu);
    return e;
}

pm_cache_ref *pm_cache_put(const char *key, struct pm_photon_maps *maps, const char *origin)
{
    pm_cache_ref *e = calloc(1, sizeof *e);
    if (!e) {
        pm_photon_maps_free(maps);
        return NULL;
    }
    snprintf(e->key, sizeof e->key, "%s", key);
    snprintf(e->origin, sizeof e->origin, "%s", origin ? origin : "");
    e->maps = maps;
    e->bytes = pm_photon_maps_bytes(maps);
    e->refs = 1;
    pm_cache_ref *dead = NULL;
    pthread_mutex_lock(&C.mu);
    if (e->bytes <= C.budget) {
        /* replace an older entry with the same key (two jobs built the same maps) */
        for (pm_cache_ref *o = C.head; o; o = o->next)
            if (!strcmp(o->key, key)) {
                unlink_entry(o);
                if (o->refs == 0) {
                    o->next = dead;
                    dead = o;
                }
                break;
            }
        pm_cache_ref *more = evict_for(e->bytes);
        while (more) {
            pm_cache_ref *n = more->next;
            more->next = dead;
            dead = more;
            more = n;
        }
        push_front(e);
        C.insertions++;
    } else {
        pm_log("photon cache: maps of %.1f MB exceed the budget of %.1f MB; not kept",
               (double)e->bytes / 1048576.0, (double)C.budget / 1048576.0);
    }
    pthread_mutex_unlock(&C.mu);
    free_list(dead);
    return e;
}

struct pm_photon_maps *pm_cache_maps(const pm_cache_ref *r) { return r ? r->maps : NULL; }
const char *pm_cache_origin(const pm_cache_ref *r) { return r && r->origin[0] ? r->origin : NULL; }

void pm_cache_release(pm_cache_ref *r)
{
    if (!r)
        return;
    bool free_now = false;
    pthread_mutex_lock(&C.mu);
    r->refs--;
    free_now = r->refs == 0 && !r->listed;
    pthread_mutex_unlock(&C.mu);
    if (free_now) {
        r->next = NULL;
        free_list(r);
    }
}

void pm_cache_get_stats(pm_cache_stats *st)
{
    pthread_mutex_lock(&C.mu);
    st->hits = C.hits;
    st->misses = C.misses;
    st->insertions = C.insertions;
    st->evictions = C.evictions;
    st->bytes = C.bytes;
    st->budget = C.budget;
    st->entries = C.entries;
    pthread_mutex_unlock(&C.mu);
}

void pm_cache_clear(void)
{
    pm_cache_ref *dead = NULL;
    pthread_mutex_lock(&C.mu);
    while (C.tail) {
        pm_cache_ref *e = C.tail;
        unlink_entry(e);
        if (e->refs == 0) {
            e->next = dead;
            dead = e;
        }
    }
    pthread_mutex_unlock(&C.mu);
    free_list(dead);
}

/* pool.c — the render thread pool: persistent workers that pull item indices from an atomic
 * counter. pm_pool_run publishes one batch, the caller works too, and returns when every item
 * has been processed (or skipped after cancellation). */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

#include "pm_pool.h"

#include <string.h>

void *pm_alloc_lines(size_t n, size_t size)
{
    if (n == 0) n = 1;
    if (size == 0 || n > SIZE_MAX / size) return NULL;
    size_t bytes = n * size;
    bytes = (bytes + PM_CACHE_LINE - 1) / PM_CACHE_LINE * PM_CACHE_LINE; /* aligned_alloc wants a multiple */
    void *p = aligned_alloc(PM_CACHE_LINE, bytes);
    if (p) memset(p, 0, bytes);
    return p;
}

struct pm_pool {
    int nthreads;           /* including the caller */
    pthread_t *threads;
    pthread_mutex_t mu;
    pthread_cond_t cv_work, cv_done;
    uint64_t generation;    /* bumped for each batch */
    int active;             /* workers still inside the current batch */
    int quit;
    /* the current batch */
    pm_pool_fn fn;
    void *ctx;
    int64_t count;
    const atomic_int *cancel;
    atomic_llong next;
};

typedef struct { pm_pool *p; int index; } worker_arg;

static void run_items(pm_pool *p, int thread_index)
{
    for (;;) {
        if (p->cancel && *p->cancel) break;
        int64_t i = atomic_fetch_add(&p->next, 1);
        if (i >= p->count) break;
        p->fn(p->ctx, i, thread_index);
    }
}

static void *worker_main(void *arg)
{
    worker_arg *wa = arg;
    pm_pool *p = wa->p;
    int index = wa->index;
    free(wa);
    uint64_t seen = 0;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (!p->quit && p->generation == seen) pthread_cond_wait(&p->cv_work, &p->mu);
        if (p->quit) break;
        seen = p->generation;
        pthread_mutex_unlock(&p->mu);
        run_items(p, index);
        pthread_mutex_lock(&p->mu);
        if (--p->active == 0) pthread_cond_broadcast(&p->cv_done);
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

int pm_cpu_count(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

pm_pool *pm_pool_new(int nthreads)
{
    if (nthreads <= 0) nthreads = pm_cpu_count();
    pm_pool *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->nthreads = nthreads;
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->cv_work, NULL);
    pthread_cond_init(&p->cv_done, NULL);
    if (nthreads > 1) {
        p->threads = calloc((size_t)(nthreads - 1), sizeof(pthread_t));
        if (!p->threads) goto err;
        for (int i = 0; i < nthreads - 1; i++) {
            worker_arg *wa = malloc(sizeof *wa);
            if (!wa) goto err_threads;
            wa->p = p;
            wa->index = i + 1;
            if (pthread_create(&p->threads[i], NULL, worker_main, wa) != 0) {
                free(wa);
                p->nthreads = i + 1;
                goto err_threads;
            }
        }
    }
    return p;
err_threads:
    pm_pool_free(p);
    return NULL;
err:
    free(p);
    return NULL;
}

void pm_pool_free(pm_pool *p)
{
    if (!p) return;
    pthread_mutex_lock(&p->mu);
    p->quit = 1;
    pthread_cond_broadcast(&p->cv_work);
    pthread_mutex_unlock(&p->mu);
    for (int i = 0; i < p->nthreads - 1; i++)
        if (p->threads) pthread_join(p->threads[i], NULL);
    free(p->threads);
    pthread_mutex_destroy(&p->mu);
    pthread_cond_destroy(&p->cv_work);
    pthread_cond_destroy(&p->cv_done);
    free(p);
}

int pm_pool_size(const pm_pool *p) { return p->nthreads; }

void pm_pool_run(pm_pool *p, int64_t count, pm_pool_fn fn, void *ctx, const atomic_int *cancel)
{
    if (count <= 0) return;
    pthread_mutex_lock(&p->mu);
    p->fn = fn;
    p->ctx = ctx;
    p->count = count;
    p->cancel = cancel;
    atomic_store(&p->next, 0);
    p->active = p->nthreads - 1;
    p->generation++;
    pthread_cond_broadcast(&p->cv_work);
    pthread_mutex_unlock(&p->mu);

    run_items(p, 0);

    pthread_mutex_lock(&p->mu);
    while (p->active > 0) pthread_cond_wait(&p->cv_done, &p->mu);
    pthread_mutex_unlock(&p->mu);
}

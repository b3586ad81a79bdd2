/* pm_pool.h — the render thread pool. Work is a range of items pulled from an atomic counter;
 * each item writes only its own output, so results never depend on scheduling. One pool is
 * shared by photon tracing, precomputation and tiles. */
#ifndef PM_POOL_H
#define PM_POOL_H

#include <stdatomic.h>
#include <stdint.h>

typedef struct pm_pool pm_pool;

/* fn(ctx, item, thread_index) for item in [0, count). thread_index < pm_pool_size(). */
typedef void (*pm_pool_fn)(void *ctx, int64_t item, int thread_index);

/* nthreads <= 0 means the number of online CPUs. */
pm_pool *pm_pool_new(int nthreads);
void pm_pool_free(pm_pool *p);
int pm_pool_size(const pm_pool *p);
/* Runs all items and returns when they are done. The calling thread takes part. One call at a
 * time per pool (callers serialise). If *cancel becomes non-zero, remaining items are skipped. */
void pm_pool_run(pm_pool *p, int64_t count, pm_pool_fn fn, void *ctx, const atomic_int *cancel);
int pm_cpu_count(void);

/* Per-thread state written on every ray or query lives on its own cache line(s), so threads do
 * not invalidate each other's lines (false sharing). Types meant for per-thread arrays declare
 * their first member _Alignas(PM_CACHE_LINE), which makes their size a multiple of it too;
 * pm_alloc_lines returns zeroed storage for n of them aligned to PM_CACHE_LINE (release with
 * free), or NULL. */
#define PM_CACHE_LINE 64
#include <stddef.h>
void *pm_alloc_lines(size_t n, size_t size);

#endif

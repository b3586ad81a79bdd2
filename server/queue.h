/* queue.h — the job queue: highest priority first, then first in, first out (by creation
 * sequence). A plain sorted array; not thread-safe by itself (the job store's lock guards it). */
#ifndef PM_SRV_QUEUE_H
#define PM_SRV_QUEUE_H

#include <stdbool.h>

struct pm_job;

typedef struct {
    struct pm_job **items;
    int len, cap;
} pm_queue;

bool pm_queue_push(pm_queue *q, struct pm_job *j);  /* false on out of memory */
struct pm_job *pm_queue_pop(pm_queue *q);           /* NULL if empty */
bool pm_queue_remove(pm_queue *q, struct pm_job *j);
int pm_queue_position(const pm_queue *q, const struct pm_job *j); /* 0-based, -1 if absent */
void pm_queue_free(pm_queue *q);

#endif

/* queue.c — priority-then-FIFO job queue as a sorted array (queues are short: --max-queue). */
#include "queue.h"

#include <stdlib.h>
#include <string.h>

#include "jobs.h"

/* True if a runs before b. */
static bool before(const pm_job *a, const pm_job *b)
{
    if (a->priority != b->priority)
        return a->priority > b->priority;
    return a->seq < b->seq;
}

bool pm_queue_push(pm_queue *q, pm_job *j)
{
    if (q->len == q->cap) {
        int cap = q->cap ? q->cap * 2 : 16;
        pm_job **items = realloc(q->items, (size_t)cap * sizeof *items);
        if (!items)
            return false;
        q->items = items;
        q->cap = cap;
    }
    int i = q->len;
    while (i > 0 && before(j, q->items[i - 1]))
        i--;
    memmove(q->items + i + 1, q->items + i, (size_t)(q->len - i) * sizeof *q->items);
    q->items[i] = j;
    q->len++;
    return true;
}

pm_job *pm_queue_pop(pm_queue *q)
{
    if (q->len == 0)
        return NULL;
    pm_job *j = q->items[0];
    memmove(q->items, q->items + 1, (size_t)(q->len - 1) * sizeof *q->items);
    q->len--;
    return j;
}

int pm_queue_position(const pm_queue *q, const pm_job *j)
{
    for (int i = 0; i < q->len; i++)
        if (q->items[i] == j)
            return i;
    return -1;
}

bool pm_queue_remove(pm_queue *q, pm_job *j)
{
    int i = pm_queue_position(q, j);
    if (i < 0)
        return false;
    memmove(q->items + i, q->items + i + 1, (size_t)(q->len - i - 1) * sizeof *q->items);
    q->len--;
    return true;
}

void pm_queue_free(pm_queue *q)
{
    free(q->items);
    memset(q, 0, sizeof *q);
}

/* Running window of sample vectors: the mean and the peak |value| of each column over the last n samples.
 *
 * The C twin of components/tail/window.py (RunningWindow), which cannot be traced (its length is set by the
 * first step, its queues by the data). Same algorithm, so the results are the same to the last bit:
 * n = max(1, round(duration / h)) with round half to even (Python's round; nearbyint in the default rounding
 * mode); the running sum adds each sample, then subtracts the one that leaves; the peak of a column is the
 * head of a monotonic queue of (index, |value|). Part of the biouuv native runtime (generated FMUs' sources).
 */
#ifndef BIOUUV_WINDOW_H
#define BIOUUV_WINDOW_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int width;         /* columns */
    double duration;   /* [s] */
    long size;         /* n, 0 until the first sample */
    long count;        /* samples held (<= size) */
    long head;         /* ring position of the oldest sample held */
    long counter;      /* index of the next sample */
    double *samples;   /* size x width ring */
    double *total;     /* width */
    long *q_index;     /* width x (size + 1) rings of the monotonic queues */
    double *q_value;
    long *q_head, *q_len; /* width */
} BiouuvWindow;

static void biouuv_window_free(BiouuvWindow *w) {
    free(w->samples); free(w->total); free(w->q_index); free(w->q_value); free(w->q_head); free(w->q_len);
    w->samples = w->total = w->q_value = NULL; w->q_index = w->q_head = w->q_len = NULL;
}

/* (Re)start an empty window; returns 0 on success. */
static int biouuv_window_reset(BiouuvWindow *w, int width, double duration) {
    biouuv_window_free(w);
    w->width = width; w->duration = duration; w->size = 0; w->count = 0; w->head = 0; w->counter = 0;
    w->total = (double *)calloc((size_t)(width > 0 ? width : 1), sizeof(double));
    w->q_head = (long *)calloc((size_t)(width > 0 ? width : 1), sizeof(long));
    w->q_len = (long *)calloc((size_t)(width > 0 ? width : 1), sizeof(long));
    return (w->total && w->q_head && w->q_len) ? 0 : -1;
}

static int biouuv_window_add(BiouuvWindow *w, const double *sample, double h) {
    int c;
    if (w->size == 0) {
        double n = nearbyint(w->duration / h);
        w->size = n < 1.0 ? 1 : (long)n;
        w->samples = (double *)calloc((size_t)w->size * (size_t)(w->width > 0 ? w->width : 1), sizeof(double));
        w->q_index = (long *)calloc((size_t)(w->size + 1) * (size_t)(w->width > 0 ? w->width : 1), sizeof(long));
        w->q_value = (double *)calloc((size_t)(w->size + 1) * (size_t)(w->width > 0 ? w->width : 1), sizeof(double));
        if (!w->samples || !w->q_index || !w->q_value) return -1;
    }
    long index = w->counter++;
    long slot;
    if (w->count < w->size) {
        slot = (w->head + w->count) % w->size;
        w->count++;
        for (c = 0; c < w->width; c++) w->total[c] += sample[c];
    } else { /* full: the new sample is added, then the oldest (in this slot) removed */
        slot = w->head;
        w->head = (w->head + 1) % w->size;
        for (c = 0; c < w->width; c++) w->total[c] += sample[c];
        for (c = 0; c < w->width; c++) w->total[c] -= w->samples[slot * w->width + c];
    }
    memcpy(&w->samples[slot * w->width], sample, (size_t)w->width * sizeof(double));
    long cap = w->size + 1, oldest = index - w->size;
    for (c = 0; c < w->width; c++) {
        long *qi = &w->q_index[c * cap];
        double *qv = &w->q_value[c * cap];
        double value = fabs(sample[c]);
        while (w->q_len[c] > 0 && qv[(w->q_head[c] + w->q_len[c] - 1) % cap] <= value) w->q_len[c]--;
        long tail = (w->q_head[c] + w->q_len[c]) % cap;
        qi[tail] = index; qv[tail] = value; w->q_len[c]++;
        while (qi[w->q_head[c]] <= oldest) { w->q_head[c] = (w->q_head[c] + 1) % cap; w->q_len[c]--; }
    }
    return 0;
}

static void biouuv_window_mean(const BiouuvWindow *w, double *out) {
    int c;
    for (c = 0; c < w->width; c++) out[c] = w->count ? w->total[c] / (double)w->count : 0.0;
}

static void biouuv_window_amplitude(const BiouuvWindow *w, double *out) {
    int c;
    long cap = w->size + 1;
    for (c = 0; c < w->width; c++) out[c] = (w->q_value && w->q_len[c]) ? w->q_value[c * cap + w->q_head[c]] : 0.0;
}

#endif

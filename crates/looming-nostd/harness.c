/*
 * harness.c: links the no_std static library into a C program, runs its demo
 * (the vision pipeline on a generated frame pair, true divergence -0.3 1/s)
 * at several frame sizes, and reports what it used:
 *
 * - heap: the arena's high-water mark (bytes),
 * - stack: the demo runs on a thread whose stack this program allocated and
 *   painted with a known byte; afterwards the bytes no longer holding it are
 *   the deepest the stack went. An empty thread's use (glibc keeps its
 *   thread control block and TLS on a user-given stack) is subtracted.
 *
 * Fails (exit 1) unless every divergence is within 0.05 1/s of -0.3 and the
 * EKF's velocity after one update from 2 m is within 0.1 m/s of D*Z = -0.6.
 * Build and run: crates/looming-nostd/check.sh
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int32_t looming_nostd_demo(uint32_t width, uint32_t height, double *divergence_per_s,
                           double *velocity_mps);
size_t looming_nostd_heap_high_water(void);
size_t looming_nostd_arena_capacity(void);

#define STACK_BYTES ((size_t)1 << 20)
#define PAINT 0xA5

struct job {
    uint32_t width, height;
    int32_t status;
    double divergence_per_s, velocity_mps;
};

static void *run_demo(void *arg) {
    struct job *job = arg;
    job->status = looming_nostd_demo(job->width, job->height, &job->divergence_per_s, &job->velocity_mps);
    return NULL;
}

static void *run_nothing(void *arg) { return arg; }

/* Runs `body(job)` on a painted stack; returns the bytes of it touched, or 0. */
static size_t stack_used(void *(*body)(void *), struct job *job) {
    void *stack = NULL;
    if (posix_memalign(&stack, 4096, STACK_BYTES) != 0) return 0;
    memset(stack, PAINT, STACK_BYTES);
    pthread_attr_t attr;
    pthread_t thread;
    size_t used = 0;
    if (pthread_attr_init(&attr) == 0 && pthread_attr_setstack(&attr, stack, STACK_BYTES) == 0 &&
        pthread_create(&thread, &attr, body, job) == 0) {
        pthread_join(thread, NULL);
        /* The stack grows down: untouched paint is at the low end. */
        const unsigned char *bytes = stack;
        size_t untouched = 0;
        while (untouched < STACK_BYTES && bytes[untouched] == PAINT) untouched++;
        used = STACK_BYTES - untouched;
    }
    pthread_attr_destroy(&attr);
    free(stack);
    return used;
}

int main(void) {
    static const uint32_t sizes[][2] = {{160, 120}, {320, 240}, {640, 480}};
    int failures = 0;
    size_t baseline = stack_used(run_nothing, NULL);
    printf("arena capacity %zu bytes; an empty thread uses %zu bytes of its stack\n",
           looming_nostd_arena_capacity(), baseline);
    printf("size,divergence_per_s,ekf_velocity_mps,heap_high_water_bytes,stack_bytes\n");
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        struct job job = {sizes[i][0], sizes[i][1], 1, NAN, NAN};
        size_t used = stack_used(run_demo, &job);
        if (job.status != 0 || used == 0 || !(fabs(job.divergence_per_s + 0.3) < 0.05) ||
            !(fabs(job.velocity_mps + 0.6) < 0.1)) {
            fprintf(stderr, "%ux%u: status %d, divergence %g (expected -0.3 +- 0.05), velocity %g\n",
                    job.width, job.height, job.status, job.divergence_per_s, job.velocity_mps);
            failures++;
            continue;
        }
        printf("%ux%u,%.6f,%.6f,%zu,%zu\n", job.width, job.height, job.divergence_per_s,
               job.velocity_mps, looming_nostd_heap_high_water(), used - baseline);
    }
    /* A frame too large for the arena is refused, not an abort. */
    double d = 0.0;
    if (looming_nostd_demo(8192, 8192, &d, NULL) != -2) {
        fprintf(stderr, "8192x8192: expected LOOMING_NOSTD_OUT_OF_MEMORY (-2)\n");
        failures++;
    }
    return failures == 0 ? 0 : 1;
}

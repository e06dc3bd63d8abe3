/*
 * harness.c: links the no_std static library into a C program, runs its demo
 * (the vision pipeline on a generated frame pair, true divergence -0.3 1/s)
 * at several frame sizes, and reports what it used:
 *
 * - heap: the arena's high-water mark (bytes) over prepare + second frame,
 * - stack: the second frame alone (one pipeline frame that tracks and
 *   estimates, plus one EKF update), and the whole demo, each run on a thread
 *   whose stack this program allocated and painted with a known byte;
 *   afterwards the bytes no longer holding it are the deepest the stack went.
 *   An empty thread's use (glibc keeps its thread control block and TLS on a
 *   user-given stack) is subtracted.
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
int32_t looming_nostd_prepare(uint32_t width, uint32_t height);
int32_t looming_nostd_second_frame(double *divergence_per_s, double *velocity_mps);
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

static void *run_second_frame(void *arg) {
    struct job *job = arg;
    job->status = looming_nostd_second_frame(&job->divergence_per_s, &job->velocity_mps);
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
    printf("size,divergence_per_s,ekf_velocity_mps,heap_high_water_bytes,"
           "frame_stack_bytes,demo_stack_bytes\n");
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        /* One pipeline frame (the tracking one) and an EKF update alone... */
        struct job frame = {sizes[i][0], sizes[i][1], 1, NAN, NAN};
        frame.status = looming_nostd_prepare(frame.width, frame.height);
        size_t frame_used = frame.status == 0 ? stack_used(run_second_frame, &frame) : 0;
        size_t heap = looming_nostd_heap_high_water();
        /* ...and the whole demo: rendering, a new pipeline, both frames. */
        struct job job = {sizes[i][0], sizes[i][1], 1, NAN, NAN};
        size_t used = stack_used(run_demo, &job);
        int ok = 1;
        for (int j = 0; j < 2; j++) {
            const struct job *run = j == 0 ? &frame : &job;
            if (run->status != 0 || !(fabs(run->divergence_per_s + 0.3) < 0.05) ||
                !(fabs(run->velocity_mps + 0.6) < 0.1)) {
                fprintf(stderr,
                        "%ux%u: status %d, divergence %g (expected -0.3 +- 0.05), velocity %g\n",
                        run->width, run->height, run->status, run->divergence_per_s,
                        run->velocity_mps);
                ok = 0;
            }
        }
        if (!ok || frame_used <= baseline || used <= baseline) {
            failures++;
            continue;
        }
        printf("%ux%u,%.6f,%.6f,%zu,%zu,%zu\n", job.width, job.height, job.divergence_per_s,
               job.velocity_mps, heap, frame_used - baseline, used - baseline);
    }
    /* The second frame needs a prepared pipeline. */
    if (looming_nostd_second_frame(NULL, NULL) != -6) {
        fprintf(stderr, "second frame without prepare: expected LOOMING_NOSTD_NOT_PREPARED (-6)\n");
        failures++;
    }
    /* A frame too large for the arena is refused, not an abort. */
    double d = 0.0;
    if (looming_nostd_demo(8192, 8192, &d, NULL) != -2) {
        fprintf(stderr, "8192x8192: expected LOOMING_NOSTD_OUT_OF_MEMORY (-2)\n");
        failures++;
    }
    return failures == 0 ? 0 : 1;
}

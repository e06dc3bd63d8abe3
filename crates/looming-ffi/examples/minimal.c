/*
 * minimal.c: frames -> divergence -> the paper's EKF -> height, in C.
 *
 * A camera descends at constant divergence D = -0.3 1/s from 2 m over a
 * procedural texture (drawn here, 30 frames per second); each frame goes
 * through the vision pipeline, and each divergence through the EKF (with a
 * zero acceleration input: a constant-divergence descent decelerates, so
 * the height is only weakly observable; the point is the calls).
 *
 * Build (repository root):
 *   cargo build --release -p looming-ffi
 *   cc crates/looming-ffi/examples/minimal.c -Icrates/looming-ffi/include \
 *      target/release/liblooming_ffi.a -lgcc_s -lpthread -lm -ldl -o minimal
 * Exit code 1 if any call fails or the divergence is off by more than 0.05.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "looming.h"

#define WIDTH 320
#define HEIGHT 240
#define FRAMES 30
#define FPS 30.0
#define DIVERGENCE (-0.3)

/* A smooth, cornery gray pattern of the ground, in texture pixels. */
static uint8_t ground(double u, double v) {
    double value = 128.0 + 50.0 * sin(0.21 * u) * cos(0.17 * v) + 40.0 * sin(0.05 * u + 0.09 * v) +
                   25.0 * cos(0.43 * u - 0.31 * v);
    return (uint8_t)fmax(0.0, fmin(255.0, round(value)));
}

/* The ground seen `scale` times larger about the image centre. */
static void draw(uint8_t *pixels, double scale) {
    for (int y = 0; y < HEIGHT; y++) {
        for (int x = 0; x < WIDTH; x++) {
            double u = (x - 0.5 * (WIDTH - 1)) / scale, v = (y - 0.5 * (HEIGHT - 1)) / scale;
            pixels[y * WIDTH + x] = ground(u, v);
        }
    }
}

int main(void) {
    static uint8_t pixels[WIDTH * HEIGHT];
    looming_pipeline *pipeline = looming_pipeline_new();
    looming_ekf *ekf = looming_ekf_new(NULL, 2.0, 0.0, 4.0, 1.0); /* NULL: default tuning */
    /* The flight loop: a constant-divergence landing on the same frames
       (its commands are printed; this example does not fly them). */
    looming_autopilot_config config;
    looming_autopilot_config_default(&config);
    config.setpoint_per_s = DIVERGENCE;
    config.first_step_s = 1.0 / FPS;
    looming_autopilot *autopilot = looming_autopilot_new(&config);
    if (pipeline == NULL || ekf == NULL || autopilot == NULL) return 1;
    int failed = 0;
    for (int k = 0; k < FRAMES && !failed; k++) {
        double t_s = k / FPS;
        draw(pixels, exp(-DIVERGENCE * t_s)); /* Z0 / Z(t) */
        looming_measurement m;
        int status = looming_pipeline_process(pipeline, pixels, WIDTH, HEIGHT, WIDTH, t_s, &m);
        if (status != LOOMING_OK) {
            fprintf(stderr, "frame %d: %s\n", k, looming_status_message(status));
            failed = 1;
            break;
        }
        if (k > 0 && !(fabs(m.divergence_per_s - DIVERGENCE) < 0.05)) {
            fprintf(stderr, "frame %d: divergence %g, quality %d\n", k, m.divergence_per_s, m.quality);
            failed = 1;
        }
        looming_ekf_estimate e;
        status = looming_ekf_step(ekf, t_s, 0.0, m.divergence_per_s, &e); /* NaN = no measurement */
        if (status != LOOMING_OK) {
            fprintf(stderr, "frame %d: %s\n", k, looming_status_message(status));
            failed = 1;
        }
        looming_command command;
        status = looming_autopilot_on_sample(autopilot, t_s, m.divergence_per_s, &command);
        if (status != LOOMING_OK) {
            fprintf(stderr, "frame %d: %s\n", k, looming_status_message(status));
            failed = 1;
        }
        printf("t %.3f s  D %+.4f 1/s  (%u of %u corners tracked)  Z %.3f m  Vz %+.3f m/s"
               "  command %+.3f m/s2\n", t_s, m.divergence_per_s, m.tracked, m.corners,
               e.height_m, e.velocity_mps, command.accel_mps2);
    }
    looming_autopilot_free(autopilot);
    looming_ekf_free(ekf);
    looming_pipeline_free(pipeline);
    return failed;
}

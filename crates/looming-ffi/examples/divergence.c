/*
 * divergence.c: the flow divergence of a rendered sequence through the C API.
 *
 * Reads a sequence directory (frames.csv with columns `file,t`, extra columns
 * ignored, and the PNG frames it names), runs every frame through
 * looming_pipeline_process with the frames' own time stamps, and prints
 * `t,divergence` (s, 1/s) for every frame from the second on, with %.17g so
 * that the values round-trip; the divergence cell is empty when it was not
 * measured (NaN), as in `looming divergence`.
 *
 * PNG frames are decoded with libpng's simplified API to 8-bit gray. For
 * 8-bit gray PNGs (what `looming render` writes) these are the file's bytes;
 * colour or 16-bit files go through libpng's own conversion, which may round
 * differently from the `looming` command line's.
 *
 * Build (from the repository root, after `cargo build --release -p looming-ffi`):
 *   cc -std=c11 -O2 -Icrates/looming-ffi/include crates/looming-ffi/examples/divergence.c \
 *      target/release/liblooming_ffi.a $(pkg-config --libs libpng) -lgcc_s -lpthread -lm -ldl \
 *      -o divergence
 * Run:  ./divergence SEQUENCE_DIR
 * Exit: 0 on success, 2 on bad input (with one line on stderr naming the file).
 */
#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "looming.h"

#define MAX_LINE 4096
#define MAX_PATH 4096

/* Splits `line` in place at commas (no quoting: frames.csv has none) and
 * returns the index-th cell, or NULL. */
static char *csv_cell(char *line, int index) {
    char *cell = line;
    for (int i = 0; i < index; i++) {
        cell = strchr(cell, ',');
        if (cell == NULL) return NULL;
        cell++;
    }
    cell[strcspn(cell, ",\r\n")] = '\0';
    return cell;
}

/* The column index of `name` in the header row, or -1. */
static int column_index(const char *header, const char *name) {
    char copy[MAX_LINE];
    snprintf(copy, sizeof copy, "%s", header);
    copy[strcspn(copy, "\r\n")] = '\0';
    int index = 0;
    for (char *cell = strtok(copy, ","); cell != NULL; cell = strtok(NULL, ","), index++) {
        if (strcmp(cell, name) == 0) return index;
    }
    return -1;
}

/* Decodes `path` to 8-bit gray into `*pixels` (grown with realloc). Returns 0
 * on success. */
static int load_gray_png(const char *path, png_bytep *pixels, size_t *capacity, uint32_t *width,
                         uint32_t *height) {
    png_image image;
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path)) {
        fprintf(stderr, "%s: cannot read PNG: %s\n", path, image.message);
        return -1;
    }
    image.format = PNG_FORMAT_GRAY;
    size_t size = PNG_IMAGE_SIZE(image);
    if (size > *capacity) {
        png_bytep grown = realloc(*pixels, size);
        if (grown == NULL) {
            png_image_free(&image);
            fprintf(stderr, "%s: out of memory\n", path);
            return -1;
        }
        *pixels = grown;
        *capacity = size;
    }
    if (!png_image_finish_read(&image, NULL, *pixels, 0, NULL)) {
        fprintf(stderr, "%s: cannot decode PNG: %s\n", path, image.message);
        return -1;
    }
    *width = image.width;
    *height = image.height;
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s SEQUENCE_DIR   (looming %s)\n", argv[0], looming_version());
        return 2;
    }
    const char *dir = argv[1];
    char path[MAX_PATH];
    int length = snprintf(path, sizeof path, "%s/frames.csv", dir);
    if (length < 0 || (size_t)length >= sizeof path) {
        fprintf(stderr, "%s: path too long\n", dir);
        return 2;
    }
    FILE *index = fopen(path, "r");
    if (index == NULL) {
        fprintf(stderr, "%s: %s\n", path, strerror(errno));
        return 2;
    }
    char line[MAX_LINE];
    if (fgets(line, sizeof line, index) == NULL) {
        fprintf(stderr, "%s: empty file, expected a header row file,t\n", path);
        fclose(index);
        return 2;
    }
    int file_column = column_index(line, "file");
    int t_column = column_index(line, "t");
    if (file_column < 0 || t_column < 0) {
        fprintf(stderr, "%s line 1: the header needs columns file and t\n", path);
        fclose(index);
        return 2;
    }

    looming_pipeline *pipeline = looming_pipeline_new();
    if (pipeline == NULL) {
        fprintf(stderr, "looming_pipeline_new failed\n");
        fclose(index);
        return 1;
    }
    png_bytep pixels = NULL;
    size_t capacity = 0;
    int exit_code = 0;
    long line_number = 1;
    int frames = 0;
    puts("t,divergence");
    while (fgets(line, sizeof line, index) != NULL) {
        line_number++;
        if (line[strspn(line, " \r\n")] == '\0') continue; /* blank line */
        char row[MAX_LINE];
        snprintf(row, sizeof row, "%s", line);
        char *t_cell = csv_cell(row, t_column);
        char *end = NULL;
        double t_s = t_cell != NULL ? strtod(t_cell, &end) : NAN;
        if (t_cell == NULL || end == t_cell || *end != '\0') {
            fprintf(stderr, "%s line %ld: no valid time in column t\n", path, line_number);
            exit_code = 2;
            break;
        }
        snprintf(row, sizeof row, "%s", line);
        char *file = csv_cell(row, file_column);
        if (file == NULL || *file == '\0') {
            fprintf(stderr, "%s line %ld: no file name\n", path, line_number);
            exit_code = 2;
            break;
        }
        char frame_path[MAX_PATH];
        length = snprintf(frame_path, sizeof frame_path, "%s/%s", dir, file);
        if (length < 0 || (size_t)length >= sizeof frame_path) {
            fprintf(stderr, "%s line %ld: path too long\n", path, line_number);
            exit_code = 2;
            break;
        }
        uint32_t width = 0, height = 0;
        if (load_gray_png(frame_path, &pixels, &capacity, &width, &height) != 0) {
            exit_code = 2;
            break;
        }
        looming_measurement m;
        int status = looming_pipeline_process(pipeline, pixels, width, height, width, t_s, &m);
        if (status != LOOMING_OK) {
            fprintf(stderr, "%s line %ld: %s (status %d)\n", path, line_number,
                    looming_status_message(status), status);
            exit_code = 2;
            break;
        }
        if (frames++ == 0) continue; /* the first frame has nothing to compare with */
        if (isnan(m.divergence_per_s)) {
            printf("%.17g,\n", m.t_s);
        } else {
            printf("%.17g,%.17g\n", m.t_s, m.divergence_per_s);
        }
    }
    fclose(index);
    free(pixels);
    looming_pipeline_free(pipeline);
    return exit_code;
}

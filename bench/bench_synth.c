/* Synthetic sequence speed: for every motion, makes FRAMES frames at the
 * default resolution on one thread (mf_synth_frame) and prints ms per frame,
 * seconds per 100 frames and the vertex counts; then writes the whole folder
 * (mf_synth_write, one thread, PLY files included) to a temporary folder,
 * reads its joints.json back and prints each segment's largest rotation over
 * the clip (degrees, relative to frame 0). Figures only, no pass/fail.
 * usage: bench_synth [FRAMES] [RESOLUTION] (defaults 100 and 160) */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/mathx.h"
#include "midframe_tools.h"
#include "tools/synth_internal.h"

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const mf_error *err)
{
    fprintf(stderr, "bench_synth: %s\n", err->message);
    exit(1);
}

int main(int argc, char **argv)
{
    int frames = argc > 1 ? atoi(argv[1]) : 100;
    int resolution = argc > 2 ? atoi(argv[2]) : 160;
    if (frames < 1)
        frames = 1;
    omp_set_num_threads(1);
    char base[] = "/tmp/bench_synth-XXXXXX";
    if (!mkdtemp(base)) {
        perror("mkdtemp");
        return 1;
    }
    double largest[MF_SYNTH_MOTION_COUNT][MF_SEGMENT_COUNT];
    printf("%d frames, %d cells along 1.7 m, one thread\n\n", frames, resolution);
    printf("%-6s %9s %9s %10s %10s %8s %8s %8s %10s\n", "motion", "ms/frame", "cpu ms", "s/100 fr", "write s",
           "V min", "V mean", "V max", "T mean");
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++) {
        mf_synth_options o;
        mf_synth_options_default(&o);
        o.motion = (mf_synth_motion)m;
        o.frames = frames;
        o.resolution = resolution;
        mf_synth *synth = NULL;
        mf_error err;
        if (mf_synth_create(&o, &synth, &err) != MF_OK)
            die(&err);
        uint32_t v_min = UINT32_MAX, v_max = 0;
        double v_sum = 0, t_sum = 0;
        double wall = now_seconds(), cpu = cpu_seconds();
        for (int f = 0; f < frames; f++) {
            mf_mesh *mesh = NULL;
            if (mf_synth_frame(synth, f, &mesh, NULL, &err) != MF_OK)
                die(&err);
            v_min = mesh->vertex_count < v_min ? mesh->vertex_count : v_min;
            v_max = mesh->vertex_count > v_max ? mesh->vertex_count : v_max;
            v_sum += mesh->vertex_count;
            t_sum += mesh->triangle_count;
            mf_mesh_free(mesh);
        }
        wall = now_seconds() - wall;
        cpu = cpu_seconds() - cpu;

        char dir[256];
        snprintf(dir, sizeof dir, "%s/%s", base, mf_synth_motion_name((mf_synth_motion)m));
        double write = now_seconds();
        if (mf_synth_write(synth, dir, NULL, NULL, &err) != MF_OK)
            die(&err);
        write = now_seconds() - write;
        printf("%-6s %9.1f %9.1f %10.2f %10.2f %8u %8.0f %8u %10.0f\n", mf_synth_motion_name((mf_synth_motion)m),
               1e3 * wall / frames, 1e3 * cpu / frames, 100 * wall / frames, write, v_min, v_sum / frames, v_max,
               t_sum / frames);

        char path[320];
        snprintf(path, sizeof path, "%s/joints.json", dir);
        mf_motion *truth = NULL;
        if (mf_motion_read(path, &truth, &err) != MF_OK)
            die(&err);
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            largest[m][s] = 0;
            for (size_t f = 0; f < truth->frame_count; f++) {
                double q[4];
                memcpy(q, truth->frames[f].pose.rotations[s], sizeof q);
                mf_quat_normalize(q);
                largest[m][s] = fmax(largest[m][s], mf_quat_angle(q) * 180 / MF_PI);
            }
        }
        mf_motion_free(truth);
        mf_synth_free(synth);
    }
    printf("\nlargest rotation per segment over the clip (deg, from joints.json)\n%-16s", "segment");
    for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++)
        printf(" %7s", mf_synth_motion_name((mf_synth_motion)m));
    printf("\n");
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        printf("%-16s", mf_segment_name(s));
        for (int m = 0; m < MF_SYNTH_MOTION_COUNT; m++)
            printf(" %7.1f", largest[m][s]);
        printf("\n");
    }
    char command[300];
    snprintf(command, sizeof command, "rm -rf '%s'", base);
    if (system(command) != 0)
        fprintf(stderr, "bench_synth: could not remove %s\n", base);
    return 0;
}

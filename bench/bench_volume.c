/* Volume stage speed on one core: voxelization (parity count, 3 directions,
 * surface voxels, lists), the L1 distance field and the Euclidean one, on a
 * human mesh at several grid resolutions, then the same L1 field through
 * scipy.ndimage.distance_transform_cdt(metric='taxicab') for comparison (run
 * by bench/scipy_distance.py with /usr/bin/python3 when it has scipy).
 * Prints a table resolution x triangles x stage x ms (median of the runs).
 * Figures only, no pass/fail.
 *
 * usage: bench_volume [MESH] [--no-scipy]
 *   MESH defaults to ../shared/data/cesiumman-walk/frames/frame_000.ply (beside
 *   the repository); without it a generated ellipsoid of ~50k triangles is used.
 *   A small mesh is also refined (x4, x12, x16 triangles) to show the scaling;
 *   the scipy comparison uses the 256 grid and the x12 (~56k triangle) mesh,
 *   the same statistic (median CPU time of 7 runs, one thread) of the same
 *   work (the output allocated in each run) on both sides. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "midframe.h"

/* The analytic shapes (for the subdivision and the fallback mesh): test
 * support, linked into the benches too. */
#include "shapes.h"
#include "volume/volume_internal.h"

#define REPEATS 7
#define EUCLIDEAN_REPEATS 3

/* CPU time of this thread: on one core it equals the wall time of a quiet
 * machine, and stays meaningful on a busy, shared one. */
static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, compare_doubles);
    return v[n / 2];
}

static void fail(const char *what, const mf_error *err)
{
    fprintf(stderr, "bench_volume: %s: %s\n", what, err->message);
    exit(1);
}

/* Directory of this source file, to find the shared data and the script. */
static void source_dir(char *out, size_t size)
{
    snprintf(out, size, "%s", __FILE__);
    char *slash = strrchr(out, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(out, size, ".");
}

typedef struct timing {
    double voxelize, l1, euclidean;
    size_t occupied;
} timing;

static timing measure(const mf_mesh *mesh, const mf_grid *grid, mf_volume **keep_volume, uint16_t **keep_l1)
{
    timing t = {0, 0, 0, 0};
    double v[REPEATS], d1[REPEATS], d2[REPEATS];
    mf_error err;
    mf_volume *vol = NULL;
    for (int r = 0; r < REPEATS; r++) {
        mf_volume_free(vol);
        double start = now_ms();
        if (mf_volume_build(mesh, grid, NULL, &vol, &err) != MF_OK)
            fail("voxelize", &err);
        v[r] = now_ms() - start;
    }
    size_t n = mf_grid_voxel_count(grid);
    uint16_t *l1 = malloc(n * sizeof *l1);
    float *eu = malloc(n * sizeof *eu);
    if (!l1 || !eu) {
        fprintf(stderr, "bench_volume: out of memory\n");
        exit(1);
    }
    for (int r = 0; r < REPEATS; r++) {
        double start = now_ms();
        mf_distance_compute_l1(vol->occupancy, grid->dims, l1);
        d1[r] = now_ms() - start;
    }
    for (int r = 0; r < EUCLIDEAN_REPEATS; r++) {
        double start = now_ms();
        if (mf_distance_compute_euclidean(vol->occupancy, grid->dims, eu, &err) != MF_OK)
            fail("euclidean", &err);
        d2[r] = now_ms() - start;
    }
    t.voxelize = median(v, REPEATS);
    t.l1 = median(d1, REPEATS);
    t.euclidean = median(d2, EUCLIDEAN_REPEATS);
    t.occupied = vol->occupied_count;
    free(eu);
    if (keep_volume && keep_l1) {
        mf_volume_free(*keep_volume);
        free(*keep_l1);
        *keep_volume = vol;
        *keep_l1 = l1;
    } else {
        mf_volume_free(vol);
        free(l1);
    }
    return t;
}

static int write_raw(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    size_t written = fwrite(data, 1, size, f);
    return (fclose(f) == 0 && written == size) ? 0 : -1;
}

/* The work scipy's distance_transform_cdt does, timed the way the script
 * times it: the output allocated (and freed) in each run, median CPU time of
 * REPEATS runs on one thread. */
static double l1_with_allocation_ms(const mf_volume *vol)
{
    size_t n = mf_grid_voxel_count(&vol->grid);
    double runs[REPEATS];
    for (int r = 0; r < REPEATS; r++) {
        double start = now_ms();
        uint16_t *field = malloc(n * sizeof *field);
        if (!field) {
            fprintf(stderr, "bench_volume: out of memory\n");
            exit(1);
        }
        mf_distance_compute_l1(vol->occupancy, vol->grid.dims, field);
        free(field);
        runs[r] = now_ms() - start;
    }
    return median(runs, REPEATS);
}

/* Dumps the occupancy and our field, and lets the script time scipy on them
 * (the same statistic of the same work on both sides). */
static void compare_with_scipy(const char *dir, const mf_volume *vol, const uint16_t *l1)
{
    if (access("/usr/bin/python3", X_OK) != 0 ||
        system("/usr/bin/python3 -c 'import scipy.ndimage' 2>/dev/null") != 0) {
        printf("scipy comparison skipped: /usr/bin/python3 with scipy not available\n");
        return;
    }
    char tmp[] = "/tmp/bench_volume_XXXXXX";
    if (!mkdtemp(tmp)) {
        printf("scipy comparison skipped: no temporary folder\n");
        return;
    }
    char occ_path[64], l1_path[64], command[2048];
    snprintf(occ_path, sizeof occ_path, "%s/occupancy.raw", tmp);
    snprintf(l1_path, sizeof l1_path, "%s/l1.raw", tmp);
    size_t n = mf_grid_voxel_count(&vol->grid);
    /* uint16 in the machine's order: the script reads little-endian (x86, arm). */
    if (write_raw(occ_path, vol->occupancy, n) == 0 && write_raw(l1_path, l1, n * sizeof *l1) == 0) {
        double ours_ms = l1_with_allocation_ms(vol);
        snprintf(command, sizeof command, "OMP_NUM_THREADS=1 /usr/bin/python3 '%s/scipy_distance.py' %s %s %d %d %d %.3f %d",
                 dir, occ_path, l1_path, (int)vol->grid.dims[0], (int)vol->grid.dims[1], (int)vol->grid.dims[2],
                 ours_ms, REPEATS);
        fflush(stdout);
        if (system(command) != 0)
            printf("scipy comparison: the script failed or the values differ\n");
    } else {
        printf("scipy comparison skipped: cannot write %s\n", tmp);
    }
    remove(occ_path);
    remove(l1_path);
    rmdir(tmp);
}

static mf_mesh *load_mesh(const char *path, const char **label)
{
    mf_mesh *mesh = NULL;
    mf_error err;
    if (path && mf_mesh_read(path, &mesh, NULL, &err) == MF_OK) {
        *label = path;
        return mesh;
    }
    if (path)
        fprintf(stderr, "bench_volume: %s not readable (%s); using a generated mesh\n", path, err.message);
    /* A person-sized ellipsoid of 2 * 224 * 111 = 49728 triangles. */
    const double centre[3] = {0, 0, 0};
    mf_mesh *sphere = mf_shape_uv_sphere(centre, 1.0, 224, 112);
    const double scale[3] = {0.25, 0.15, 0.8}, offset[3] = {0, 0, 0.8};
    mesh = sphere ? mf_shape_transform(sphere, scale, offset) : NULL;
    mf_mesh_free(sphere);
    if (!mesh) {
        fprintf(stderr, "bench_volume: out of memory\n");
        exit(1);
    }
    *label = "generated ellipsoid 0.5 x 0.3 x 1.6";
    return mesh;
}

int main(int argc, char **argv)
{
    const char *mesh_arg = NULL;
    int scipy = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--no-scipy") == 0)
            scipy = 0;
        else
            mesh_arg = argv[i];
    }
    char dir[1024], default_mesh[1100];
    source_dir(dir, sizeof dir);
    snprintf(default_mesh, sizeof default_mesh, "%s/../../shared/data/cesiumman-walk/frames/frame_000.ply", dir);
    if (!mesh_arg && access(default_mesh, R_OK) == 0)
        mesh_arg = default_mesh;
    omp_set_num_threads(1);

    const char *label = NULL;
    /* The mesh, then for a small one (CesiumMan: 4672 triangles) finer copies
     * of the same surface: x4, x12 (~56k, the benchmark's size) and x16. */
    mf_mesh *meshes[4] = {load_mesh(mesh_arg, &label), NULL, NULL, NULL};
    int variants = 1, headline = 0;
    if (meshes[0]->triangle_count < 20000) {
        meshes[1] = mf_shape_subdivide(meshes[0]);
        meshes[2] = meshes[1] ? mf_shape_split_centroids(meshes[1]) : NULL;
        meshes[3] = meshes[1] ? mf_shape_subdivide(meshes[1]) : NULL;
        if (meshes[3]) {
            variants = 4;
            headline = 2;
        }
    }
    float lo[3], hi[3];
    mf_mesh_compute_bounds(meshes[0], lo, hi);
    printf("mesh: %s\n", label);
    printf("threads: 1 (omp_set_num_threads); thread CPU ms, median of %d runs (Euclidean %d); margin 8\n\n", REPEATS,
           EUCLIDEAN_REPEATS);
    printf("%10s %9s %15s %9s %12s %8s %13s\n", "resolution", "triangles", "grid", "occupied", "voxelize_ms",
           "l1_ms", "euclidean_ms");

    mf_volume *keep_volume = NULL;
    uint16_t *keep_l1 = NULL;
    static const int resolutions[] = {64, 128, 256, 512};
    for (size_t r = 0; r < sizeof resolutions / sizeof resolutions[0]; r++) {
        mf_grid_options opt;
        mf_grid_options_default(&opt);
        opt.resolution = resolutions[r];
        mf_grid grid;
        mf_error err;
        if (mf_grid_fit(lo, hi, &opt, &grid, &err) != MF_OK)
            fail("grid", &err);
        for (int m = 0; m < variants; m++) {
            if (resolutions[r] == 512 && m != headline)
                continue; /* the largest grid once, to keep the run short */
            int keep = resolutions[r] == 256 && m == headline;
            timing t = measure(meshes[m], &grid, keep ? &keep_volume : NULL, keep ? &keep_l1 : NULL);
            char dims[48];
            snprintf(dims, sizeof dims, "%dx%dx%d", (int)grid.dims[0], (int)grid.dims[1], (int)grid.dims[2]);
            printf("%10d %9u %15s %9zu %12.2f %8.2f %13.2f\n", resolutions[r], meshes[m]->triangle_count, dims,
                   t.occupied, t.voxelize, t.l1, t.euclidean);
            fflush(stdout);
        }
    }
    /* The same body in a full 256^3 grid (its box made a cube), the worst case
     * for the passes that visit every voxel. */
    {
        float clo[3], chi[3], side = 0;
        for (int a = 0; a < 3; a++)
            side = hi[a] - lo[a] > side ? hi[a] - lo[a] : side;
        for (int a = 0; a < 3; a++) {
            float mid = 0.5f * (lo[a] + hi[a]);
            clo[a] = mid - 0.5f * side;
            chi[a] = mid + 0.5f * side;
        }
        mf_grid_options opt;
        mf_grid_options_default(&opt);
        opt.resolution = 256;
        mf_grid grid;
        mf_error err;
        if (mf_grid_fit(clo, chi, &opt, &grid, &err) != MF_OK)
            fail("grid", &err);
        timing t = measure(meshes[headline], &grid, NULL, NULL);
        char dims[48];
        snprintf(dims, sizeof dims, "%dx%dx%d", (int)grid.dims[0], (int)grid.dims[1], (int)grid.dims[2]);
        printf("%10s %9u %15s %9zu %12.2f %8.2f %13.2f\n", "256 cube", meshes[headline]->triangle_count, dims,
               t.occupied, t.voxelize, t.l1, t.euclidean);
    }
    printf("\n");
    if (scipy && keep_volume)
        compare_with_scipy(dir, keep_volume, keep_l1);
    mf_volume_free(keep_volume);
    free(keep_l1);
    for (int m = 0; m < 4; m++)
        mf_mesh_free(meshes[m]);
    return 0;
}

/* Distance fields of a voxelized frame: for every voxel, the distance to the
 * nearest occupied voxel (0 on and inside the body), as the tracker's cost
 * function needs it (Xu, Yamasaki and Aizawa: distance of each moved model
 * voxel to the next frame's body).
 *
 * L1 (city block, the length of the shortest 6-neighbour path): L1 is
 * separable, D(p) = min_q sum_a |p_a - q_a|, so three 1-D passes compute it
 * exactly; each is the two-sweep chamfer recurrence d[i] = min(d[i], d[i-1] + 1)
 * forwards and backwards (Rosenfeld and Pfaltz, "Sequential Operations in
 * Digital Picture Processing", JACM 1966), which is the exact 1-D min-plus
 * convolution with |x|. Linear time, saturating uint16 arithmetic.
 *
 * Euclidean: the exact separable transform of Felzenszwalb and Huttenlocher,
 * "Distance Transforms of Sampled Functions", Theory of Computing 8, 2012:
 * squared distances per axis as the lower envelope of parabolas, then sqrt.
 * Squared distances are kept in float, exact up to 2^24 (4096 voxels). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "volume/sample.h"
#include "volume/volume_internal.h"

#define L1_INFINITY 0xFFFFu
#define SATURATION 65535.0

static inline uint16_t step_up(uint16_t d)
{
    return d == L1_INFINITY ? d : (uint16_t)(d + 1);
}

static int row_is_empty(const uint8_t *row, size_t n)
{
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        uint64_t word;
        memcpy(&word, row + i, sizeof word);
        if (word)
            return 0;
    }
    for (; i < n; i++)
        if (row[i])
            return 0;
    return 1;
}

/* 1-D distance along a row to its nearest occupied voxel (saturating). */
static void row_distance(const uint8_t *occ, size_t n, uint16_t *out)
{
    if (row_is_empty(occ, n)) {
        for (size_t i = 0; i < n; i++)
            out[i] = L1_INFINITY;
        return;
    }
    uint16_t d = L1_INFINITY;
    for (size_t i = 0; i < n; i++) {
        d = occ[i] ? 0 : step_up(d);
        out[i] = d;
    }
    d = L1_INFINITY;
    for (size_t i = n; i-- > 0;) {
        d = occ[i] ? 0 : step_up(d);
        if (d < out[i])
            out[i] = d;
    }
}

/* dst[i] = min(dst[i], src[i] + 1): one chamfer step between two parallel rows. */
static void relax_rows(uint16_t *restrict dst, const uint16_t *restrict src, size_t n)
{
#pragma omp simd
    for (size_t i = 0; i < n; i++) {
        uint16_t t = step_up(src[i]);
        dst[i] = dst[i] < t ? dst[i] : t;
    }
}

void mf__distance_compute_l1_threads(const uint8_t *occupancy, const int32_t dims[3], uint16_t *out, int threads)
{
    const int team = mf__thread_team(threads);
    const size_t nx = (size_t)dims[0], ny = (size_t)dims[1], nz = (size_t)dims[2];
    const size_t plane = nx * ny;
    const long rows = (long)(ny * nz);

    /* Along x: each row on its own. */
#pragma omp parallel for num_threads(team) schedule(static)
    for (long r = 0; r < rows; r++)
        row_distance(occupancy + (size_t)r * nx, nx, out + (size_t)r * nx);

    /* Along y: whole rows at once inside each plane. */
#pragma omp parallel for num_threads(team) schedule(static)
    for (long k = 0; k < (long)nz; k++) {
        uint16_t *p = out + (size_t)k * plane;
        for (size_t j = 1; j < ny; j++)
            relax_rows(p + j * nx, p + (j - 1) * nx, nx);
        for (size_t j = ny - 1; j-- > 0;)
            relax_rows(p + j * nx, p + (j + 1) * nx, nx);
    }

    /* Along z: whole planes at once, split into column blocks between threads. */
    const size_t block = 4096;
    const long blocks = (long)((plane + block - 1) / block);
#pragma omp parallel for num_threads(team) schedule(static)
    for (long b = 0; b < blocks; b++) {
        size_t begin = (size_t)b * block, n = plane - begin < block ? plane - begin : block;
        for (size_t k = 1; k < nz; k++)
            relax_rows(out + k * plane + begin, out + (k - 1) * plane + begin, n);
        for (size_t k = nz - 1; k-- > 0;)
            relax_rows(out + k * plane + begin, out + (k + 1) * plane + begin, n);
    }
}

/* Felzenszwalb-Huttenlocher 1-D squared distance transform of the sampled
 * function f (INFINITY = no sample), in place. Scratch of n + 1 entries:
 * the envelope's parabolas (vertex position, height, height + position^2)
 * and their left bounds z. */
typedef struct envelope_scratch {
    double *position, *height, *lifted, *z;
} envelope_scratch;

static void envelope_1d(double *f, size_t n, const envelope_scratch *e)
{
    double *position = e->position, *height = e->height, *lifted = e->lifted, *z = e->z;
    size_t k = 0, q = 0;
    while (q < n && isinf(f[q]))
        q++;
    if (q == n)
        return; /* no sample: stays infinite */
    position[0] = (double)q;
    height[0] = f[q];
    lifted[0] = f[q] + (double)q * (double)q;
    z[0] = -INFINITY;
    z[1] = INFINITY;
    for (q++; q < n; q++) {
        if (isinf(f[q]))
            continue;
        const double x = (double)q, fq = f[q] + x * x;
        double s;
        for (;;) {
            /* z[0] = -inf stops this at k = 0 at the latest */
            s = (fq - lifted[k]) / (2.0 * (x - position[k]));
            if (s > z[k])
                break;
            k--;
        }
        k++;
        position[k] = x;
        height[k] = f[q];
        lifted[k] = fq;
        z[k] = s;
        z[k + 1] = INFINITY;
    }
    k = 0;
    for (q = 0; q < n; q++) {
        const double x = (double)q;
        while (z[k + 1] < x)
            k++;
        const double dq = x - position[k];
        f[q] = dq * dq + height[k];
    }
}

/* One Euclidean pass along the axis with line_stride, for every line of
 * every outer slice: lines are gathered nx at a time so reads stay contiguous. */
static int envelope_pass(float *sq, size_t nx, size_t n, size_t line_stride, size_t outer_count, size_t outer_stride,
                         int team)
{
    int failed = 0;
#pragma omp parallel num_threads(team)
    {
        double *block = malloc(nx * n * sizeof *block);
        double *scratch = malloc(4 * (n + 1) * sizeof *scratch);
        envelope_scratch e = {scratch, scratch + (n + 1), scratch + 2 * (n + 1), scratch + 3 * (n + 1)};
        if (!block || !scratch) {
#pragma omp atomic write
            failed = 1;
        }
#pragma omp for schedule(static)
        for (long o = 0; o < (long)outer_count; o++) {
            if (!block || !scratch)
                continue;
            float *base = sq + (size_t)o * outer_stride;
            for (size_t m = 0; m < n; m++)
                for (size_t i = 0; i < nx; i++)
                    block[i * n + m] = base[m * line_stride + i];
            for (size_t i = 0; i < nx; i++)
                envelope_1d(block + i * n, n, &e);
            for (size_t m = 0; m < n; m++)
                for (size_t i = 0; i < nx; i++)
                    base[m * line_stride + i] = (float)block[i * n + m];
        }
        free(block);
        free(scratch);
    }
    return failed ? -1 : 0;
}

mf_status mf__distance_compute_euclidean_threads(const uint8_t *occupancy, const int32_t dims[3], float *out,
                                                 int threads, mf_error *err)
{
    const int team = mf__thread_team(threads);
    const size_t nx = (size_t)dims[0], ny = (size_t)dims[1], nz = (size_t)dims[2];
    const size_t plane = nx * ny, total = plane * nz;
    const long rows = (long)(ny * nz);
    int failed = 0;

    /* Along x the input is binary: the squared 1-D distance to the nearest sample. */
#pragma omp parallel num_threads(team)
    {
        uint16_t *row = malloc(nx * sizeof *row);
        if (!row) {
#pragma omp atomic write
            failed = 1;
        }
#pragma omp for schedule(static)
        for (long r = 0; r < rows; r++) {
            if (!row)
                continue;
            row_distance(occupancy + (size_t)r * nx, nx, row);
            float *o = out + (size_t)r * nx;
            for (size_t i = 0; i < nx; i++)
                o[i] = row[i] == L1_INFINITY ? INFINITY : (float)row[i] * (float)row[i];
        }
        free(row);
    }
    if (failed || envelope_pass(out, nx, ny, nx, nz, plane, team) != 0 ||
        envelope_pass(out, nx, nz, plane, ny, nx, team) != 0)
        return mf__error_set(err, MF_ERROR_NOMEM, "distance: out of memory for line buffers");

#pragma omp parallel for num_threads(team) schedule(static)
    for (long i = 0; i < (long)total; i++) {
        float s = out[i];
        out[i] = s < (float)(SATURATION * SATURATION) ? sqrtf(s) : (float)SATURATION;
    }
    return MF_OK;
}

void mf_distance_compute_l1(const uint8_t *occupancy, const int32_t dims[3], uint16_t *out)
{
    mf__distance_compute_l1_threads(occupancy, dims, out, 0);
}

mf_status mf_distance_compute_euclidean(const uint8_t *occupancy, const int32_t dims[3], float *out,
                                        mf_error *err)
{
    return mf__distance_compute_euclidean_threads(occupancy, dims, out, 0, err);
}

mf_status mf_distance_build(const mf_volume *volume, mf_distance_metric metric, mf_distance_field **out_field,
                            mf_error *err)
{
    *out_field = NULL;
    mf_status status = mf__grid_check(&volume->grid, err);
    if (status != MF_OK)
        return status;
    if (metric != MF_DISTANCE_L1 && metric != MF_DISTANCE_EUCLIDEAN)
        return mf__error_set(err, MF_ERROR_INVALID, "distance: unknown metric %d", (int)metric);
    mf_distance_field *field = calloc(1, sizeof *field);
    if (!field)
        return mf__error_set(err, MF_ERROR_NOMEM, "distance: out of memory");
    field->grid = volume->grid;
    field->metric = metric;
    const size_t total = mf_grid_voxel_count(&volume->grid);
    if (metric == MF_DISTANCE_L1) {
        field->l1 = mf__volume_alloc(total * sizeof *field->l1, 0);
        if (!field->l1) {
            status = mf__error_set(err, MF_ERROR_NOMEM, "distance: out of memory for %zu voxels", total);
            goto cleanup;
        }
        mf_distance_compute_l1(volume->occupancy, volume->grid.dims, field->l1);
    } else {
        field->euclidean = mf__volume_alloc(total * sizeof *field->euclidean, 0);
        if (!field->euclidean) {
            status = mf__error_set(err, MF_ERROR_NOMEM, "distance: out of memory for %zu voxels", total);
            goto cleanup;
        }
        status = mf_distance_compute_euclidean(volume->occupancy, volume->grid.dims, field->euclidean, err);
    }
cleanup:
    if (status != MF_OK) {
        mf_distance_free(field);
        return status;
    }
    *out_field = field;
    return MF_OK;
}

void mf_distance_free(mf_distance_field *field)
{
    if (!field)
        return;
    free(field->l1);
    free(field->euclidean);
    free(field);
}

/* Whether every coordinate of p lies in [-1, dims]: where the samplers of
 * sample.h are defined (and not NaN); beyond, the point is outside anyway. */
static int near_grid(const mf_grid *grid, const double p[3])
{
    for (int a = 0; a < 3; a++)
        if (!(p[a] >= -1 && p[a] <= (double)grid->dims[a]))
            return 0;
    return 1;
}

double mf_distance_sample_nearest(const mf_distance_field *field, const double voxel[3], double outside_value)
{
    if (!near_grid(&field->grid, voxel))
        return outside_value;
    mf__field_view view;
    mf__field_view_of(field, &view);
    return mf__field_sample_nearest(&view, voxel, outside_value, field->metric == MF_DISTANCE_L1);
}

double mf_distance_sample_trilinear(const mf_distance_field *field, const double voxel[3], double outside_value)
{
    mf__field_view view;
    mf__field_view_of(field, &view);
    return mf__field_sample_trilinear(&view, voxel, outside_value, field->metric == MF_DISTANCE_L1);
}

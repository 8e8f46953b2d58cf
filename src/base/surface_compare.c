/*
 * How far apart two triangle surfaces are (for --endpoint-stats and
 * `midframe eval`), from area-weighted samples of each surface and their
 * exact distances to the other (spatial.c):
 * - Symmetric Chamfer distance: the mean of the two directed mean
 *   point-to-surface distances.
 * - 95th-percentile Hausdorff distance: the larger of the two directed 95th
 *   percentiles (nearest rank), which keeps the max-of-directed form of the
 *   Hausdorff distance itself.
 */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/spatial_internal.h"

#define DEFAULT_SAMPLES 20000u
/* Samples on the second surface use a seed derived from the first's. */
#define SECOND_SURFACE_SEED_XOR 0xD1B54A32D192ED03ull

static double max_of(double x, double y) { return y > x ? y : x; }

/* Distances from count samples of from (seeded) to the surface of to; then
 * their mean (summed in sample order), nearest-rank 95th percentile and max. */
static mf_status directed_distance(const mf_surface_index *from, const mf_surface_index *to, uint32_t count,
                                   uint64_t seed, double *points, double *distances, mf_directed_distance *out)
{
    mf_surface_index_sample(from, count, seed, points);
    long n = (long)count;
#pragma omp parallel for schedule(dynamic, 256)
    for (long i = 0; i < n; i++) {
        mf_surface_hit hit;
        int found = mf_surface_index_nearest(to, points + 3 * i, INFINITY, &hit);
        distances[i] = found ? hit.distance : NAN;
    }
    double sum = 0, max = 0;
    for (long i = 0; i < n; i++) {
        if (!(distances[i] >= 0))
            return MF_ERROR_INTERNAL;
        sum += distances[i];
        max = max_of(max, distances[i]);
    }
    out->mean = sum / (double)n;
    out->p95 = mf_percentile(distances, (size_t)n, 0.95);
    out->max = max;
    return MF_OK;
}

void mf_metrics_options_default(mf_metrics_options *options)
{
    assert(options);
    *options = (mf_metrics_options){.samples = DEFAULT_SAMPLES, .seed = 0};
}

mf_status mf_surface_compare_indexed(const mf_surface_index *a, const mf_surface_index *b,
                                     const mf_metrics_options *options, mf_surface_distance *out, mf_error *err)
{
    assert(a && b && out);
    mf_metrics_options o;
    if (options)
        o = *options;
    else
        mf_metrics_options_default(&o);
    if (o.samples == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "surface comparison: 0 samples");
    uint32_t count = o.samples;
    uint64_t seed = o.seed;
    size_t point_bytes;
    if (mf__mul_size(count, 3 * sizeof(double), &point_bytes))
        return mf__error_set(err, MF_ERROR_LIMIT, "too many samples (%u)", count);
    double *points = malloc(point_bytes);
    double *distances = malloc((size_t)count * sizeof *distances);
    mf_status status = MF_OK;
    if (!points || !distances) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory for %u surface samples", count);
        goto cleanup;
    }
    memset(out, 0, sizeof *out);
    out->samples = count;
    if (directed_distance(a, b, count, seed, points, distances, &out->a_to_b) != MF_OK ||
        directed_distance(b, a, count, seed ^ SECOND_SURFACE_SEED_XOR, points, distances, &out->b_to_a) != MF_OK) {
        status = mf__error_set(err, MF_ERROR_INTERNAL, "a surface sample found no nearest point");
        goto cleanup;
    }
    out->chamfer = 0.5 * (out->a_to_b.mean + out->b_to_a.mean);
    out->hausdorff95 = fmax(out->a_to_b.p95, out->b_to_a.p95);

cleanup:
    free(points);
    free(distances);
    return status;
}

mf_status mf_surface_compare(const mf_mesh *a, const mf_mesh *b, const mf_metrics_options *options,
                             mf_surface_distance *out, mf_error *err)
{
    assert(a && b && out);
    mf_surface_index *index_a = NULL, *index_b = NULL;
    mf_status status = mf_surface_index_build(a, &index_a, err);
    if (status == MF_OK)
        status = mf_surface_index_build(b, &index_b, err);
    if (status == MF_OK)
        status = mf_surface_compare_indexed(index_a, index_b, options, out, err);
    mf_surface_index_free(index_a);
    mf_surface_index_free(index_b);
    return status;
}

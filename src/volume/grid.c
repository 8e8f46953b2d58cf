/* The sequence grid: one regular grid of cubic voxels around the union of all
 * frames' bounding boxes (plus a margin for the motion search), shared by every
 * volume of a sequence so that voxel positions map back to mesh coordinates
 * through one origin and one voxel size. Before fitting, mf_grid_fit_frames
 * compares each frame's box with the median frame's (a robust reference: a
 * few bad frames cannot move it), so a frame in other units or another
 * coordinate system is named instead of silently inflating the grid.
 *
 * Voxel (i, j, k) covers [origin + i*s, origin + (i+1)*s) per axis; its centre
 * is at the integer voxel coordinates (i, j, k), so
 *   voxel = (world - origin) / s - 0.5,   world = origin + (voxel + 0.5) * s. */
#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "base/internal.h"
#include "volume/volume_internal.h"

void mf_grid_options_default(mf_grid_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->resolution = 128;
    out_options->margin = 8;
    out_options->outlier_ratio = 10.0;
}

/* The options' own ranges and how they combine; the messages name the
 * fields in backquotes so that the command line can name its options. */
mf_status mf_grid_options_check(const mf_grid_options *options, mf_error *err)
{
    assert(options);
    const mf_grid_options *o = options;
    if (!(isfinite(o->voxel_size) && o->voxel_size >= 0))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `voxel_size` %g is not a number >= 0", o->voxel_size);
    if (o->margin < 0 || o->margin > MF__GRID_MAX_DIM)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `margin` %d is outside 0 to %d", o->margin,
                             MF__GRID_MAX_DIM);
    if (!(isfinite(o->max_memory) && o->max_memory >= 0))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `max_memory` %g is not a number of bytes >= 0",
                             o->max_memory);
    if (isnan(o->outlier_ratio))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `outlier_ratio` is not a number");
    if (o->voxel_size > 0)
        return MF_OK; /* the resolution is not used */
    if (o->resolution < 2 || o->resolution > MF__GRID_MAX_DIM)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `resolution` %d is outside 2 to %d", o->resolution,
                             MF__GRID_MAX_DIM);
    if (o->resolution <= 2 * o->margin)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "grid: `resolution` %d leaves no voxel inside `margin` %d on each side (the "
                             "resolution must exceed twice the margin)",
                             o->resolution, o->margin);
    return MF_OK;
}

size_t mf_grid_voxel_count(const mf_grid *grid)
{
    return (size_t)grid->dims[0] * (size_t)grid->dims[1] * (size_t)grid->dims[2];
}

void mf_grid_world_to_voxel(const mf_grid *grid, const double world[3], double out_voxel[3])
{
    for (int a = 0; a < 3; a++)
        out_voxel[a] = (world[a] - grid->origin[a]) / grid->voxel_size - 0.5;
}

void mf_grid_voxel_to_world(const mf_grid *grid, const double voxel[3], double out_world[3])
{
    for (int a = 0; a < 3; a++)
        out_world[a] = grid->origin[a] + (voxel[a] + 0.5) * grid->voxel_size;
}

double mf__grid_frame_bytes(const int32_t dims[3])
{
    double voxels = (double)dims[0] * (double)dims[1] * (double)dims[2];
    double largest_plane = 0;
    for (int a = 0; a < 3; a++) {
        double plane = voxels / (double)dims[a];
        if (plane > largest_plane)
            largest_plane = plane;
    }
    /* Occupancy and vote byte, the widest distance value, both voxel lists in
     * the worst case (every voxel occupied), and the per-ray crossing counts. */
    return voxels * (1.0 + 4.0 + 2.0 * sizeof(uint32_t)) + (largest_plane + 1.0) * sizeof(uint32_t);
}

void *mf__volume_alloc(size_t size, int zeroed)
{
#if defined(MADV_HUGEPAGE)
    const size_t huge = (size_t)2 << 20;
    if (size >= 2 * huge) {
        void *p = NULL;
        if (posix_memalign(&p, huge, size) != 0)
            return NULL;
        madvise(p, size - size % huge, MADV_HUGEPAGE); /* a hint: failure is harmless */
        if (zeroed)
            memset(p, 0, size);
        return p;
    }
#endif
    return zeroed ? calloc(size ? size : 1, 1) : malloc(size ? size : 1);
}

static double physical_memory_bytes(void)
{
    long pages = sysconf(_SC_PHYS_PAGES);
    long page_size = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page_size <= 0)
        return 4.0 * 1024 * 1024 * 1024; /* unknown: assume a small machine */
    return (double)pages * (double)page_size;
}

mf_status mf__grid_check(const mf_grid *grid, mf_error *err)
{
    if (!(isfinite(grid->voxel_size) && grid->voxel_size > 0))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: voxel size %g is not a positive number",
                             grid->voxel_size);
    double voxels = 1;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(grid->origin[a]))
            return mf__error_set(err, MF_ERROR_INVALID, "grid: origin is not finite");
        if (grid->dims[a] < 1 || grid->dims[a] > MF__GRID_MAX_DIM)
            return mf__error_set(err, MF_ERROR_LIMIT, "grid: %d voxels along axis %d (allowed 1 to %d)",
                                 (int)grid->dims[a], a, MF__GRID_MAX_DIM);
        voxels *= grid->dims[a];
    }
    if (voxels > (double)UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "grid: %d x %d x %d = %.0f voxels do not fit 32-bit voxel indices",
                             (int)grid->dims[0], (int)grid->dims[1], (int)grid->dims[2], voxels);
    return MF_OK;
}

mf_status mf_grid_fit(const float bounds_min[3], const float bounds_max[3],
                      const mf_grid_options *options, mf_grid *out_grid, mf_error *err)
{
    mf_grid_options defaults;
    if (!options) {
        mf_grid_options_default(&defaults);
        options = &defaults;
    }
    mf_status checked = mf_grid_options_check(options, err);
    if (checked != MF_OK)
        return checked;
    int margin = options->margin, resolution = options->resolution;
    if (margin < 0)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: a margin of %d voxels (it must be >= 0)", margin);

    double extent[3], longest = 0;
    int longest_axis = 0;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(bounds_min[a]) || !isfinite(bounds_max[a]))
            return mf__error_set(err, MF_ERROR_INVALID, "grid: the bounding box is not finite (empty mesh?)");
        if (bounds_min[a] > bounds_max[a])
            return mf__error_set(err, MF_ERROR_INVALID, "grid: bounding box min > max on axis %d", a);
        extent[a] = (double)bounds_max[a] - (double)bounds_min[a];
        if (extent[a] > longest) {
            longest = extent[a];
            longest_axis = a;
        }
    }
    if (margin > MF__GRID_MAX_DIM)
        return mf__error_set(err, MF_ERROR_LIMIT, "grid: margin of %d voxels is too large", margin);

    double size;
    if (options->voxel_size != 0) {
        if (!(isfinite(options->voxel_size) && options->voxel_size > 0))
            return mf__error_set(err, MF_ERROR_INVALID, "grid: voxel size %g is not a positive number",
                                 options->voxel_size);
        size = options->voxel_size;
    } else {
        if (resolution <= 2 * margin)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "grid: resolution %d leaves no voxels inside a margin of %d on each side",
                                 resolution, margin);
        if (resolution > MF__GRID_MAX_DIM)
            return mf__error_set(err, MF_ERROR_LIMIT, "grid: resolution %d is above the limit of %d",
                                 resolution, MF__GRID_MAX_DIM);
        if (!(longest > 0))
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "grid: the bounding box is a single point; give a voxel size");
        size = longest / (double)(resolution - 2 * margin);
    }

    mf_grid grid;
    grid.voxel_size = size;
    for (int a = 0; a < 3; a++) {
        double inner = ceil(extent[a] / size);
        if (inner < 1)
            inner = 1;
        if (options->voxel_size == 0 && a == longest_axis)
            inner = resolution - 2 * margin; /* exact, whatever the rounding of extent / size */
        double dims = inner + 2.0 * margin;
        if (!(dims <= MF__GRID_MAX_DIM))
            return mf__error_set(err, MF_ERROR_LIMIT,
                                 "grid: %.0f voxels along axis %d (voxel size %g) is above the limit of %d",
                                 dims, a, size, MF__GRID_MAX_DIM);
        grid.dims[a] = (int32_t)dims;
        /* Centre the box in the grid so the margin is the same on both sides. */
        double centre = 0.5 * ((double)bounds_min[a] + (double)bounds_max[a]);
        grid.origin[a] = centre - 0.5 * dims * size;
    }
    mf_status status = mf__grid_check(&grid, err);
    if (status != MF_OK)
        return status;

    double limit = options->max_memory > 0 ? options->max_memory : 0.5 * physical_memory_bytes();
    double need = mf__grid_frame_bytes(grid.dims);
    if (need > limit)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "grid: %d x %d x %d voxels would need up to %.1f MiB per frame, above the limit of "
                             "%.1f MiB",
                             (int)grid.dims[0], (int)grid.dims[1], (int)grid.dims[2], need / 1048576.0,
                             limit / 1048576.0);
    *out_grid = grid;
    return MF_OK;
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median of n values (sorted in place); the mean of the middle two when n is even. */
static double median_of(double *values, size_t n)
{
    qsort(values, n, sizeof *values, compare_doubles);
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

static const char *frame_name(const char *const *names, size_t i, char *buffer, size_t size)
{
    if (names && names[i])
        return names[i];
    snprintf(buffer, size, "frame %zu", i);
    return buffer;
}

static int box_is_usable(const float *lo, const float *hi)
{
    for (int a = 0; a < 3; a++)
        if (!isfinite(lo[a]) || !isfinite(hi[a]) || lo[a] > hi[a])
            return 0;
    return 1;
}

static double box_diagonal(const float *lo, const float *hi)
{
    double d[3];
    for (int a = 0; a < 3; a++)
        d[a] = (double)hi[a] - (double)lo[a];
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* Names the first frame that strays more than ratio from the median frame. */
static mf_status check_frames_agree(const float *bounds_min, const float *bounds_max, size_t count,
                                    const char *const *names, double ratio, mf_error *err)
{
    double *scratch = malloc(count * sizeof *scratch);
    if (!scratch)
        return mf__error_set(err, MF_ERROR_NOMEM, "grid: out of memory for %zu frame boxes", count);
    for (size_t i = 0; i < count; i++)
        scratch[i] = box_diagonal(bounds_min + 3 * i, bounds_max + 3 * i);
    double diagonal = median_of(scratch, count);
    double centre[3];
    for (int a = 0; a < 3; a++) {
        for (size_t i = 0; i < count; i++)
            scratch[i] = 0.5 * ((double)bounds_min[3 * i + a] + (double)bounds_max[3 * i + a]);
        centre[a] = median_of(scratch, count);
    }
    free(scratch);
    if (!(diagonal > 0))
        return MF_OK; /* most frames are single points: nothing to compare with */
    char buffer[32];
    for (size_t i = 0; i < count; i++) {
        const float *lo = bounds_min + 3 * i, *hi = bounds_max + 3 * i;
        double d = box_diagonal(lo, hi);
        if (d > ratio * diagonal || d * ratio < diagonal) {
            char scale[48];
            if (d > diagonal)
                snprintf(scale, sizeof scale, "%.0f times", d / diagonal);
            else if (d > 0)
                snprintf(scale, sizeof scale, "1/%.0f of", diagonal / d);
            else
                snprintf(scale, sizeof scale, "nothing of");
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: its bounding box (diagonal %.6g) is %s the size of the median frame's "
                                 "(%.6g); are the frames in different units?",
                                 frame_name(names, i, buffer, sizeof buffer), d, scale, diagonal);
        }
        double offset[3];
        for (int a = 0; a < 3; a++)
            offset[a] = 0.5 * ((double)lo[a] + (double)hi[a]) - centre[a];
        double distance = sqrt(offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]);
        if (distance > ratio * diagonal)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: its centre lies %.6g from the median frame centre, %.0f times the median "
                                 "frame's diagonal (%.6g); are the frames in different coordinate systems?",
                                 frame_name(names, i, buffer, sizeof buffer), distance, distance / diagonal,
                                 diagonal);
    }
    return MF_OK;
}

mf_status mf_grid_fit_frames(const float *bounds_min, const float *bounds_max, size_t count,
                             const char *const *names, const mf_grid_options *options, mf_grid *out_grid,
                             mf_error *err)
{
    assert(bounds_min && bounds_max && out_grid);
    if (count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: no frames");
    mf_grid_options defaults;
    if (!options) {
        mf_grid_options_default(&defaults);
        options = &defaults;
    }
    char buffer[32];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; i++) {
        const float *flo = bounds_min + 3 * i, *fhi = bounds_max + 3 * i;
        if (!box_is_usable(flo, fhi))
            return mf__error_set(err, MF_ERROR_INVALID, "%s: no vertices to fit the grid around (an empty frame)",
                                 frame_name(names, i, buffer, sizeof buffer));
        for (int a = 0; a < 3; a++) {
            lo[a] = flo[a] < lo[a] ? flo[a] : lo[a];
            hi[a] = fhi[a] > hi[a] ? fhi[a] : hi[a];
        }
    }
    double ratio = options->outlier_ratio;
    if (ratio > 0) {
        mf_status status = check_frames_agree(bounds_min, bounds_max, count, names, ratio, err);
        if (status != MF_OK)
            return status;
    }
    return mf_grid_fit(lo, hi, options, out_grid, err);
}

mf_status mf_grid_fit_sequence(const char *const *paths, size_t count, const mf_grid_options *options,
                               mf_grid_progress_fn progress, void *progress_user, mf_grid *out_grid,
                               mf_error *err)
{
    assert(paths && out_grid);
    size_t bytes;
    if (mf__mul_size(count, 3 * sizeof(float), &bytes))
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the bounds of %zu frames", count);
    float *lo = malloc(bytes + 1), *hi = malloc(bytes + 1);
    mf_status status = MF_OK;
    if (!lo || !hi)
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the bounds of %zu frames", count);
    for (size_t i = 0; i <= count && status == MF_OK; i++) {
        if (progress && progress(progress_user, i, count)) {
            status = mf__error_set(err, MF_ERROR_INTERRUPTED, "stopped after the bounds of %zu of %zu frames", i,
                                   count);
            break;
        }
        if (i == count)
            break;
        mf_mesh *mesh = NULL;
        status = mf_mesh_read(paths[i], &mesh, NULL, err);
        if (status == MF_OK && mesh->vertex_count > 0 && mesh->triangle_count == 0)
            status = mf__error_set(err, MF_ERROR_INVALID, "%s: the frame has no triangles", paths[i]);
        if (status == MF_OK)
            mf_mesh_compute_bounds(mesh, lo + 3 * i, hi + 3 * i);
        mf_mesh_free(mesh);
    }
    if (status == MF_OK)
        status = mf_grid_fit_frames(lo, hi, count, paths, options, out_grid, err);
    free(lo);
    free(hi);
    return status;
}

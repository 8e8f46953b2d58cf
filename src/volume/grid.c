/* The voxels of a sequence (the volumes of Xu, Yamasaki and Aizawa's
 * tracker, section 3): one global lattice of cubic voxels, and for each frame
 * a window of it -- the lattice voxels around that frame's own box plus a
 * margin for the motion search -- so voxel positions of every frame map back
 * to mesh coordinates through one voxel size and whole-voxel offsets. The
 * voxel size follows the body: each frame's own box gives a size (resolution
 * voxels along its padded longest side) and the median is taken, so neither
 * a frame far off the others nor a long walk across the stage coarsens the
 * voxels, and memory is per window. Before fitting, each frame's box is
 * compared with the median frame's (a robust reference: a few bad frames
 * cannot move it), so a frame in other units is named; a frame whose centre
 * jumps off the path of its neighbours is listed for a warning.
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
    out_options->far_ratio = 2.0;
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
    if (isnan(o->outlier_ratio) || isnan(o->far_ratio))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: `outlier_ratio` or `far_ratio` is not a number");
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

double mf__grid_memory_limit(double max_memory)
{
    return max_memory > 0 ? max_memory : 0.5 * physical_memory_bytes();
}

static mf_status check_memory(const int32_t dims[3], double max_memory, mf_error *err)
{
    double limit = mf__grid_memory_limit(max_memory);
    double need = mf__grid_frame_bytes(dims);
    if (need > limit)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "grid: %d x %d x %d voxels would need up to %.1f MiB per frame, above the limit of "
                             "%.1f MiB",
                             (int)dims[0], (int)dims[1], (int)dims[2], need / 1048576.0, limit / 1048576.0);
    return MF_OK;
}

static mf_status check_box(const float bounds_min[3], const float bounds_max[3], mf_error *err)
{
    for (int a = 0; a < 3; a++) {
        if (!isfinite(bounds_min[a]) || !isfinite(bounds_max[a]))
            return mf__error_set(err, MF_ERROR_INVALID, "grid: the bounding box is not finite (empty mesh?)");
        if (bounds_min[a] > bounds_max[a])
            return mf__error_set(err, MF_ERROR_INVALID, "grid: bounding box min > max on axis %d", a);
    }
    return MF_OK;
}

/* The voxel size of one box: options->voxel_size, or the box's longest side
 * over the resolution less both margins (so the padded box has `resolution`
 * voxels along it). out_longest_axis: that side's axis. */
static mf_status box_voxel_size(const float bounds_min[3], const float bounds_max[3], const mf_grid_options *options,
                                double *out_size, int *out_longest_axis, mf_error *err)
{
    /* options passed mf_grid_options_check */
    mf_status status = check_box(bounds_min, bounds_max, err);
    if (status != MF_OK)
        return status;
    double longest = 0;
    *out_longest_axis = 0;
    for (int a = 0; a < 3; a++) {
        double extent = (double)bounds_max[a] - (double)bounds_min[a];
        if (extent > longest) {
            longest = extent;
            *out_longest_axis = a;
        }
    }
    if (options->voxel_size != 0) {
        *out_size = options->voxel_size;
        return MF_OK;
    }
    if (!(longest > 0))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: the bounding box is a single point; give a voxel size");
    *out_size = longest / (double)(options->resolution - 2 * options->margin);
    return MF_OK;
}

/* Rounding slack of the voxel arithmetic below (in voxels): a box side that
 * is a whole number of voxels up to rounding takes that many, not one more. */
#define VOXEL_SLACK 1e-6

/* A grid of voxels of `size` centred on the box, the margin on every side;
 * exact_axis >= 0 gets exactly `exact_inner` voxels inside the margins. */
static mf_status centred_grid(const float bounds_min[3], const float bounds_max[3], double size, int margin,
                              int exact_axis, int exact_inner, mf_grid *out_grid, mf_error *err)
{
    mf_grid grid;
    grid.voxel_size = size;
    for (int a = 0; a < 3; a++) {
        double extent = (double)bounds_max[a] - (double)bounds_min[a];
        double inner = ceil(extent / size - VOXEL_SLACK);
        if (inner < 1)
            inner = 1;
        if (a == exact_axis)
            inner = exact_inner; /* exact, whatever the rounding of extent / size */
        double dims = inner + 2.0 * margin;
        if (!(dims <= MF__GRID_MAX_DIM))
            return mf__error_set(err, MF_ERROR_LIMIT,
                                 "grid: %.0f voxels along axis %d (voxel size %g) is above the limit of %d", dims, a,
                                 size, MF__GRID_MAX_DIM);
        grid.dims[a] = (int32_t)dims;
        /* Centre the box in the grid so the margin is the same on both sides. */
        double centre = 0.5 * ((double)bounds_min[a] + (double)bounds_max[a]);
        grid.origin[a] = centre - 0.5 * dims * size;
    }
    mf_status status = mf__grid_check(&grid, err);
    if (status == MF_OK)
        *out_grid = grid;
    return status;
}

/* The caller's options, or the defaults for NULL (into *defaults), checked. */
static mf_status resolve_options(const mf_grid_options **options, mf_grid_options *defaults, mf_error *err)
{
    if (!*options) {
        mf_grid_options_default(defaults);
        *options = defaults;
    }
    return mf_grid_options_check(*options, err);
}

mf_status mf_grid_fit(const float bounds_min[3], const float bounds_max[3],
                      const mf_grid_options *options, mf_grid *out_grid, mf_error *err)
{
    mf_grid_options defaults;
    mf_status checked = resolve_options(&options, &defaults, err);
    if (checked != MF_OK)
        return checked;
    double size;
    int longest_axis;
    mf_status status = box_voxel_size(bounds_min, bounds_max, options, &size, &longest_axis, err);
    if (status != MF_OK)
        return status;
    int exact_axis = options->voxel_size == 0 ? longest_axis : -1;
    mf_grid grid;
    status = centred_grid(bounds_min, bounds_max, size, options->margin, exact_axis,
                          options->resolution - 2 * options->margin, &grid, err);
    if (status == MF_OK)
        status = check_memory(grid.dims, options->max_memory, err);
    if (status == MF_OK)
        *out_grid = grid;
    return status;
}

/* ------------------------------------------------------------ windows */

static mf_status check_lattice(const mf_lattice *lattice, mf_error *err)
{
    if (!(isfinite(lattice->voxel_size) && lattice->voxel_size > 0))
        return mf__error_set(err, MF_ERROR_INVALID, "grid: lattice voxel size %g is not a positive number",
                             lattice->voxel_size);
    for (int a = 0; a < 3; a++) {
        if (!isfinite(lattice->origin[a]))
            return mf__error_set(err, MF_ERROR_INVALID, "grid: the lattice origin is not finite");
    }
    if (lattice->margin < 0 || lattice->margin > MF__GRID_MAX_DIM)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: a margin of %d voxels (0 to %d)", lattice->margin,
                             MF__GRID_MAX_DIM);
    return MF_OK;
}

/* Lattice offsets stay exact integers in a double, and window origins keep
 * sub-voxel precision, within this many voxels of the lattice origin. */
#define WINDOW_MAX_OFFSET 2147483648.0

/* The window of one box: the lattice voxels it touches plus the margin. */
static mf_status box_window(const mf_lattice *lattice, const float bounds_min[3], const float bounds_max[3],
                            mf_grid *out_window, mf_error *err)
{
    mf_status status = check_lattice(lattice, err);
    if (status == MF_OK)
        status = check_box(bounds_min, bounds_max, err);
    if (status != MF_OK)
        return status;
    const double s = lattice->voxel_size;
    const int m = lattice->margin;
    mf_grid window;
    window.voxel_size = s;
    for (int a = 0; a < 3; a++) {
        double first = floor(((double)bounds_min[a] - lattice->origin[a]) / s + VOXEL_SLACK) - m;
        double end = ceil(((double)bounds_max[a] - lattice->origin[a]) / s - VOXEL_SLACK) + m;
        if (end < first + 2.0 * m + 1)
            end = first + 2.0 * m + 1; /* a flat side still gets one voxel inside the margins */
        if (!(fabs(first) < WINDOW_MAX_OFFSET && fabs(end) < WINDOW_MAX_OFFSET))
            return mf__error_set(err, MF_ERROR_LIMIT, "grid: the box lies %.3g voxels from the lattice origin "
                                 "(at most %.0f)", fabs(first) > fabs(end) ? fabs(first) : fabs(end),
                                 WINDOW_MAX_OFFSET);
        if (!(end - first <= MF__GRID_MAX_DIM))
            return mf__error_set(err, MF_ERROR_LIMIT,
                                 "grid: %.0f voxels along axis %d (voxel size %g) is above the limit of %d",
                                 end - first, a, s, MF__GRID_MAX_DIM);
        window.dims[a] = (int32_t)(end - first);
        window.origin[a] = lattice->origin[a] + first * s;
    }
    status = mf__grid_check(&window, err);
    if (status == MF_OK)
        status = check_memory(window.dims, lattice->max_memory, err);
    if (status == MF_OK)
        *out_window = window;
    return status;
}

mf_status mf_grid_window(const mf_lattice *lattice, const mf_mesh *mesh, mf_grid *out_window, mf_error *err)
{
    assert(lattice && mesh && out_window);
    if (mesh->vertex_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: no vertices to place a window around (an empty frame)");
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    return box_window(lattice, lo, hi, out_window, err);
}

int mf__grid_lattice_offset(const mf_grid *from, const mf_grid *to, double out_offset[3])
{
    assert(from && to && out_offset);
    double s = from->voxel_size;
    if (!(s > 0) || !(fabs(to->voxel_size - s) <= 1e-12 * s))
        return 0;
    for (int a = 0; a < 3; a++) {
        double offset = (to->origin[a] - from->origin[a]) / s;
        double whole = round(offset);
        if (!(fabs(offset - whole) <= 1e-6))
            return 0;
        out_offset[a] = whole;
    }
    return 1;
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


/* ------------------------------------------------------------ the sequence */

/* Names the first frame whose box is more than ratio times larger or
 * smaller than the median frame's (another unit); out_diagonal: the
 * median diagonal, the body's size. */
static mf_status check_frame_sizes(const float *bounds_min, const float *bounds_max, size_t count,
                                   const char *const *names, double ratio, double *scratch, double *out_diagonal,
                                   mf_error *err)
{
    for (size_t i = 0; i < count; i++)
        scratch[i] = box_diagonal(bounds_min + 3 * i, bounds_max + 3 * i);
    double diagonal = median_of(scratch, count);
    *out_diagonal = diagonal;
    if (!(ratio > 0) || !(diagonal > 0))
        return MF_OK; /* no check, or most frames are single points: nothing to compare with */
    char buffer[32];
    for (size_t i = 0; i < count; i++) {
        double d = box_diagonal(bounds_min + 3 * i, bounds_max + 3 * i);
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
    }
    return MF_OK;
}

/* Puts the frame's name before the message of a failed step. */
static mf_status blame_frame(mf_status status, const char *const *names, size_t i, mf_error *err)
{
    char buffer[32], message[MF_ERROR_MESSAGE_SIZE];
    snprintf(message, sizeof message, "%s", err ? err->message : "");
    return mf__error_set(err, status, "%s: %s", frame_name(names, i, buffer, sizeof buffer), message);
}

/* The voxel size that follows the body: options->voxel_size, or the median
 * over frames of each frame's own (mf_grid_fit's rule on its own box), so
 * neither a far frame nor a long path across the stage coarsens it. */
static mf_status body_voxel_size(const float *bounds_min, const float *bounds_max, size_t count,
                                 const char *const *names, const mf_grid_options *options, double *scratch,
                                 double *out_size, mf_error *err)
{
    for (size_t i = 0; i < count; i++) {
        int axis;
        mf_status status = box_voxel_size(bounds_min + 3 * i, bounds_max + 3 * i, options, &scratch[i], &axis, err);
        if (status != MF_OK)
            return blame_frame(status, names, i, err);
    }
    *out_size = options->voxel_size != 0 ? options->voxel_size : median_of(scratch, count);
    return MF_OK;
}

static double centre_distance(const float *lo, const float *hi, size_t i, size_t j)
{
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
        double d = 0.5 * (((double)lo[3 * i + a] + hi[3 * i + a]) - ((double)lo[3 * j + a] + hi[3 * j + a]));
        d2 += d * d;
    }
    return sqrt(d2);
}

/* Frame i is far when its box centre lies more than limit from each
 * neighbour's while the neighbours (or, at either end, the one neighbour
 * and its other neighbour) lie within limit of each other: a one-frame jump
 * off a path, not steady motion however fast. */
static int frame_is_far(const float *lo, const float *hi, size_t count, size_t i, double limit, double *out_jump)
{
    if (count < 3)
        return 0; /* two frames: no telling which one jumped */
    size_t a, b;
    double jump;
    if (i == 0 || i + 1 == count) {
        a = i == 0 ? 1 : count - 2;
        b = i == 0 ? 2 : count - 3;
        jump = centre_distance(lo, hi, i, a);
    } else {
        a = i - 1;
        b = i + 1;
        double before = centre_distance(lo, hi, i, a), after = centre_distance(lo, hi, i, b);
        jump = before < after ? before : after;
    }
    *out_jump = jump;
    return jump > limit && centre_distance(lo, hi, a, b) <= limit;
}

static void find_far_frames(const float *lo, const float *hi, size_t count, double body_size, double ratio,
                            mf_sequence_grid *out)
{
    out->far_count = 0;
    if (!(ratio > 0) || !(body_size > 0))
        return;
    for (size_t i = 0; i < count; i++) {
        double jump;
        if (!frame_is_far(lo, hi, count, i, ratio * body_size, &jump))
            continue;
        if (out->far_count < MF_GRID_FAR_LISTED) {
            out->far_frames[out->far_count] = i;
            out->far_jumps[out->far_count] = jump / body_size;
        }
        out->far_count++;
    }
}

/* Every frame's window, for the largest one and the memory check before
 * anything is voxelized; frame 0's is kept. */
static mf_status fit_windows(const float *bounds_min, const float *bounds_max, size_t count,
                             const char *const *names, mf_sequence_grid *out, mf_error *err)
{
    out->window_bytes = 0;
    for (size_t i = 0; i < count; i++) {
        mf_grid window;
        mf_status status = box_window(&out->lattice, bounds_min + 3 * i, bounds_max + 3 * i, &window, err);
        if (status != MF_OK)
            return blame_frame(status, names, i, err);
        if (i == 0)
            out->first = window;
        double bytes = mf__grid_frame_bytes(window.dims);
        if (bytes > out->window_bytes) {
            out->window_bytes = bytes;
            memcpy(out->largest, window.dims, sizeof window.dims);
        }
    }
    return MF_OK;
}

mf_status mf_grid_fit_frames(const float *bounds_min, const float *bounds_max, size_t count,
                             const char *const *names, const mf_grid_options *options, mf_sequence_grid *out_grid,
                             mf_error *err)
{
    assert(bounds_min && bounds_max && out_grid);
    if (count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "grid: no frames");
    mf_grid_options defaults;
    mf_status checked = resolve_options(&options, &defaults, err);
    if (checked != MF_OK)
        return checked;
    char buffer[32];
    for (size_t i = 0; i < count; i++) {
        if (!box_is_usable(bounds_min + 3 * i, bounds_max + 3 * i))
            return mf__error_set(err, MF_ERROR_INVALID, "%s: no vertices to fit the grid around (an empty frame)",
                                 frame_name(names, i, buffer, sizeof buffer));
    }
    double *scratch = malloc(count * sizeof *scratch);
    if (!scratch)
        return mf__error_set(err, MF_ERROR_NOMEM, "grid: out of memory for %zu frame boxes", count);
    mf_sequence_grid fit;
    memset(&fit, 0, sizeof fit);
    double size = 0;
    mf_status status = check_frame_sizes(bounds_min, bounds_max, count, names, options->outlier_ratio, scratch,
                                         &fit.body_size, err);
    if (status == MF_OK)
        status = body_voxel_size(bounds_min, bounds_max, count, names, options, scratch, &size, err);
    free(scratch);
    mf_grid first;
    if (status == MF_OK) /* the lattice's phase: frame 0 centred in its window */
        status = centred_grid(bounds_min, bounds_max, size, options->margin, -1, 0, &first, err);
    if (status != MF_OK)
        return status;
    memcpy(fit.lattice.origin, first.origin, sizeof first.origin);
    fit.lattice.voxel_size = size;
    fit.lattice.margin = options->margin;
    fit.lattice.max_memory = options->max_memory;
    status = fit_windows(bounds_min, bounds_max, count, names, &fit, err);
    if (status != MF_OK)
        return status;
    find_far_frames(bounds_min, bounds_max, count, fit.body_size, options->far_ratio, &fit);
    *out_grid = fit;
    return MF_OK;
}

mf_status mf_grid_fit_sequence(const char *const *paths, size_t count, const mf_grid_options *options,
                               mf_grid_progress_fn progress, void *progress_user, mf_sequence_grid *out_grid,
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

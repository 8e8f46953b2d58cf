/* Sampling a distance field at a voxel-space point: the one rule and the one
 * implementation behind the tracker's cost (track_cost.c, inlined into its
 * loops) and the public mf_distance_sample_nearest / _trilinear
 * (distance.c). Internal to the library.
 *
 * The border rule (the tracker's):
 * - nearest: the voxel floor(p + 0.5) per axis; outside the half-open box
 *   [-0.5, dims - 0.5) the point is outside (the far face belongs to the
 *   voxel beyond the grid);
 * - trilinear: between the 8 voxel centres around p; outside the box of the
 *   voxel centres, [0, dims - 1] per axis, the point is outside (the last
 *   centre of an axis blends with itself). */
#ifndef MF_VOLUME_SAMPLE_H
#define MF_VOLUME_SAMPLE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "midframe.h"
#include "base/internal.h"

/* The cost loops are instantiated per storage type and sampling mode (the
 * constant flags below), so the inner loops carry no dispatch. */
#ifndef MF_ALWAYS_INLINE
#if defined(__GNUC__)
#define MF_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define MF_ALWAYS_INLINE inline
#endif
#endif

/* A read-only view of a distance grid stored as uint16 (L1) or float. */
typedef struct mf__field_view {
    const uint16_t *l1;
    const float *euclidean;
    int32_t dims[3];
} mf__field_view;

/* A view of a distance field. */
static inline void mf__field_view_of(const mf_distance_field *field, mf__field_view *out_view)
{
    out_view->l1 = field->metric == MF_DISTANCE_L1 ? field->l1 : NULL;
    out_view->euclidean = field->metric == MF_DISTANCE_EUCLIDEAN ? field->euclidean : NULL;
    memcpy(out_view->dims, field->grid.dims, sizeof out_view->dims);
}

static MF_ALWAYS_INLINE double mf__field_value(const mf__field_view *view, size_t index, const int is_l1)
{
    return is_l1 ? (double)view->l1[index] : (double)view->euclidean[index];
}

/* Offset that makes truncation floor() for any coordinate above -4096. */
#define MF__FLOOR_OFFSET 4096.0

/* Linear index of the voxel nearest to p, or SIZE_MAX outside the view.
 * p: each coordinate above -4096 and below 2^62 (callers with arbitrary
 * points check that first: mf_distance_sample_nearest). */
static MF_ALWAYS_INLINE size_t mf__field_nearest_index(const mf__field_view *view, const double p[3])
{
    int64_t x = (int64_t)(p[0] + (0.5 + MF__FLOOR_OFFSET)) - (int64_t)MF__FLOOR_OFFSET;
    int64_t y = (int64_t)(p[1] + (0.5 + MF__FLOOR_OFFSET)) - (int64_t)MF__FLOOR_OFFSET;
    int64_t z = (int64_t)(p[2] + (0.5 + MF__FLOOR_OFFSET)) - (int64_t)MF__FLOOR_OFFSET;
    if ((uint64_t)x >= (uint64_t)view->dims[0] || (uint64_t)y >= (uint64_t)view->dims[1] ||
        (uint64_t)z >= (uint64_t)view->dims[2])
        return SIZE_MAX;
    return mf__voxel_index(view->dims, (size_t)x, (size_t)y, (size_t)z);
}

static MF_ALWAYS_INLINE double mf__field_sample_nearest(const mf__field_view *view, const double p[3],
                                                        double outside, const int is_l1)
{
    size_t i = mf__field_nearest_index(view, p);
    return i == SIZE_MAX ? outside : mf__field_value(view, i, is_l1);
}

/* Trilinear inside [0, dims - 1] per axis, outside beyond (and for NaN). */
static MF_ALWAYS_INLINE double mf__field_sample_trilinear(const mf__field_view *view, const double p[3],
                                                          double outside, const int is_l1)
{
    size_t base[3], stride[3] = {1, (size_t)view->dims[0], (size_t)view->dims[0] * (size_t)view->dims[1]};
    double frac[3];
    for (int a = 0; a < 3; a++) {
        if (!(p[a] >= 0 && p[a] <= (double)(view->dims[a] - 1)))
            return outside;
        size_t i = (size_t)p[a];
        /* The last sample of an axis blends with itself (and so does a one-voxel axis). */
        if (i + 1 >= (size_t)view->dims[a]) {
            i = (size_t)view->dims[a] - 1;
            stride[a] = 0;
        }
        base[a] = i;
        frac[a] = p[a] - (double)i;
    }
    size_t sx = stride[0], sy = stride[1], sz = stride[2];
    size_t i0 = mf__voxel_index(view->dims, base[0], base[1], base[2]);
    double fx = frac[0], gx = 1 - fx;
    double c00 = mf__field_value(view, i0, is_l1) * gx + mf__field_value(view, i0 + sx, is_l1) * fx;
    double c10 = mf__field_value(view, i0 + sy, is_l1) * gx + mf__field_value(view, i0 + sy + sx, is_l1) * fx;
    double c01 = mf__field_value(view, i0 + sz, is_l1) * gx + mf__field_value(view, i0 + sz + sx, is_l1) * fx;
    double c11 =
        mf__field_value(view, i0 + sz + sy, is_l1) * gx + mf__field_value(view, i0 + sz + sy + sx, is_l1) * fx;
    double c0 = c00 * (1 - frac[1]) + c10 * frac[1];
    double c1 = c01 * (1 - frac[1]) + c11 * frac[1];
    return c0 * (1 - frac[2]) + c1 * frac[2];
}

static MF_ALWAYS_INLINE double mf__field_sample(const mf__field_view *view, const double p[3], double outside,
                                                const int trilinear, const int is_l1)
{
    return trilinear ? mf__field_sample_trilinear(view, p, outside, is_l1)
                     : mf__field_sample_nearest(view, p, outside, is_l1);
}

/* The tracker's rule beyond a frame's window (frames are voxelized in
 * windows of one lattice, grid.c): a point outside takes the value at the
 * nearest voxel of the window plus its distance to that voxel (per-axis,
 * L1 for the L1 metric, Euclidean otherwise), so the cost of a moved
 * reference that reaches beyond the window keeps pulling towards the body.
 * For L1 this is exact: every occupied voxel lies inside the window, and the
 * L1 path from outside passes the nearest window voxel on each axis. Inside,
 * nearest and trilinear as above. p: each coordinate above -4096. */
static MF_ALWAYS_INLINE double mf__field_beyond(const double d[3], const int is_l1)
{
    return is_l1 ? fabs(d[0]) + fabs(d[1]) + fabs(d[2]) : sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

static MF_ALWAYS_INLINE double mf__field_sample_window(const mf__field_view *view, const double p[3],
                                                       const int trilinear, const int is_l1)
{
    double q[3], d[3];
    for (int a = 0; a < 3; a++) {
        double top = (double)(view->dims[a] - 1);
        /* nearest: the voxel floor(p + 0.5), clamped; trilinear: p, clamped. */
        double c = trilinear ? p[a] : floor(p[a] + 0.5);
        q[a] = c < 0 ? 0 : c > top ? top : c;
        d[a] = c - q[a];
    }
    if (d[0] == 0 && d[1] == 0 && d[2] == 0)
        return mf__field_sample(view, p, 0, trilinear, is_l1);
    return mf__field_sample(view, q, 0, trilinear, is_l1) + mf__field_beyond(d, is_l1);
}

#endif

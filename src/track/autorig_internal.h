/* Internal to the automatic rig (autorig.c, autorig_volume.c). Not stable. */
#ifndef MF_AUTORIG_INTERNAL_H
#define MF_AUTORIG_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

/* The body as the rig sees it: the largest 26-connected part of the solid,
 * each voxel's depth (distance to the outside, voxels), and the steps to
 * the 26 neighbours. */
typedef struct mf__autorig_volume {
    mf_grid grid;
    uint8_t *inside;      /* per voxel: 1 in the body */
    float *depth;         /* per voxel: distance to the nearest outside voxel centre (0 outside) */
    uint32_t *voxels;     /* the body's voxels, ascending */
    size_t count;
    ptrdiff_t offsets[26];
    float lengths[26];
    int8_t delta[26][3];
} mf__autorig_volume;

/* Voxelizes mesh with resolution voxels along its box's longest side and
 * keeps the largest part. MF_ERROR_INVALID when nothing is enclosed. */
mf_status mf__autorig_volume_build(const mf_mesh *mesh, int resolution, mf__autorig_volume *out, mf_error *err);

/* Frees the arrays. v: may be NULL. */
void mf__autorig_volume_free(mf__autorig_volume *v);

/* Voxel coordinates of a linear index. */
void mf__autorig_voxel_point(const mf__autorig_volume *v, uint32_t index, double out[3]);

/* Dijkstra from seed over the body (see autorig_volume.c). centred: weight
 * steps by 1 / depth^2. dist: per voxel, lowered in place. parent: NULL or
 * per voxel. */
mf_status mf__autorig_paths(const mf__autorig_volume *v, uint32_t seed, int centred, float *dist, int32_t *parent,
                            mf_error *err);

/* The template fit (autorig_fit.c): a standard human of the body's height
 * tracked to the body. rig: world coordinates, the template's own left and
 * right (its left = up x front); front: the template's front before the
 * fit; cost: the tracker's cost per voxel at the pose found; unexplained:
 * the share of the body's surface voxels the fitted template leaves out;
 * segment_cost: each segment's (NaN: the segment lost the body). */
typedef struct mf__autorig_fit {
    mf_rig rig;
    double front[3];
    double cost, unexplained;
    double thickness;                      /* the template's radii over a standard person's */
    double segment_cost[MF_SEGMENT_COUNT]; /* per segment, as mf_motion_frame.cost */
} mf__autorig_fit;

/* Fits the template standing along up (unit), facing along front (unit,
 * across up) or, with front NULL, facing either way along the body's
 * thinner horizontal axis (the better fit kept). */
mf_status mf__autorig_fit_template(const mf__autorig_volume *v, const double up[3], const double *front,
                                   mf__autorig_fit *out, mf_error *err);

/* The same fit from a given rig (voxel coordinates, every end set; the
 * left limbs first as the fit's) fleshed out as the template is, standing
 * along up and facing front (unit). */
mf_status mf__autorig_fit_rig(const mf__autorig_volume *v, const mf_rig *rig, const double up[3],
                              const double front[3], mf__autorig_fit *out, mf_error *err);

/* How much the standard template standing along up overlaps the body
 * before any fit (intersection over union of their voxels on the fit's
 * grid): which way up to fit it. -1 when out of memory (err set). */
double mf__autorig_template_overlap(const mf__autorig_volume *v, const double up[3], mf_error *err);

/* The body voxels' centroid and principal axes (voxel coordinates), the
 * axis of the largest spread first. */
void mf__autorig_principal_axes(const mf__autorig_volume *v, double centroid[3], double axes[3][3]);

#endif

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

#endif

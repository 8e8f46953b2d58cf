/* Diagnostics of a tracked frame: the share of each segment's moved voxels
 * that another segment swallows (mf_motion_frame.inside_share), and the
 * segments that lost every frame voxel, held at the previous motion. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "track/track_internal.h"

/* Segments other than `own` whose moved voxels fill voxel v and its six
 * neighbours: v is then inside their region, not just touching it. */
static uint16_t interior_others(const uint16_t *mask, const mf_grid *g, size_t v, uint16_t own)
{
    size_t x = v % (size_t)g->dims[0], y = (v / (size_t)g->dims[0]) % (size_t)g->dims[1];
    size_t z = v / ((size_t)g->dims[0] * (size_t)g->dims[1]);
    size_t sy = (size_t)g->dims[0], sz = sy * (size_t)g->dims[1];
    if (x == 0 || y == 0 || z == 0 || x + 1 >= (size_t)g->dims[0] || y + 1 >= (size_t)g->dims[1] ||
        z + 1 >= (size_t)g->dims[2])
        return 0;
    uint16_t others = (uint16_t)(mask[v] & ~own);
    others &= mask[v - 1] & mask[v + 1] & mask[v - sy] & mask[v + sy] & mask[v - sz] & mask[v + sz];
    return others;
}

/* Share of each segment's moved voxels that land inside another segment's
 * moved region (in it with all six neighbours): near 0 for a body in one
 * piece, whose segments only touch at the joints, near 1 for a limb the
 * torso has swallowed. */
void mf__tracker_measure_inside_share(mf_tracker *t, double out_share[MF_SEGMENT_COUNT])
{
    const mf_reference_body *b = t->body;
    const mf_grid *g = &b->grid;
    mf__tracker_move_reference(t);
    size_t n = b->point_count;
    size_t inside[MF_SEGMENT_COUNT] = {0};
    for (int pass = 0; pass < 3; pass++) {
        for (size_t i = 0; i < n; i++) {
            const double *p = t->moved + 3 * i;
            double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
            if (!(x >= 0 && y >= 0 && z >= 0 && x < g->dims[0] && y < g->dims[1] && z < g->dims[2]))
                continue;
            size_t v = (size_t)x + (size_t)g->dims[0] * ((size_t)y + (size_t)g->dims[1] * (size_t)z);
            uint16_t own = (uint16_t)(1u << b->labels[i]);
            if (pass == 0)
                t->segment_mask[v] |= own;
            else if (pass == 1)
                inside[b->labels[i]] += interior_others(t->segment_mask, g, v, own) != 0;
            else
                t->segment_mask[v] = 0; /* leave the mask clear for the next frame */
        }
    }
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        out_share[s] = (double)inside[s] / (double)mf_reference_segment_count(b, s);
}

/* Moved voxels of a segment that land on an occupied voxel of the frame. */
static size_t segment_voxels_found(const mf_tracker *t, const mf_volume *volume, int segment)
{
    const mf_reference_body *b = t->body;
    const mf_grid *g = &volume->grid;
    size_t found = 0;
    for (size_t i = b->segment_start[segment]; i < b->segment_start[segment + 1]; i++) {
        const double *p = t->moved + 3 * i;
        double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
        if (!(x >= 0 && y >= 0 && z >= 0 && x < g->dims[0] && y < g->dims[1] && z < g->dims[2]))
            continue;
        size_t v = (size_t)x + (size_t)g->dims[0] * ((size_t)y + (size_t)g->dims[1] * (size_t)z);
        found += volume->occupancy[v] != 0;
    }
    return found;
}

/* A segment none of whose voxels the frame holds at the pose found (it left
 * the grid, or that part is missing from the frame) has nothing to fit: its
 * search result is noise. Holds it at the previous frame's motion and marks
 * its cost NaN, so the caller can warn. */
void mf__tracker_hold_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_pose *last,
                                    double cost[MF_SEGMENT_COUNT])
{
    mf__tracker_move_reference(t);
    int lost[MF_SEGMENT_COUNT];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        lost[s] = segment_voxels_found(t, volume, s) == 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (!lost[s])
            continue;
        memcpy(t->pose.rotations[s], last->rotations[s], sizeof t->pose.rotations[s]);
        if (s == MF_SEGMENT_TORSO)
            memcpy(t->pose.translation, last->translation, sizeof t->pose.translation);
        cost[s] = NAN;
    }
}

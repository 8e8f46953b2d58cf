/* Recovery of lost limbs, an extension of Xu, Yamasaki and Aizawa's
 * tracker (mf_track_options.recover_threshold): after the first sweep, a
 * segment whose local fit still costs too much gets a wide, coarse rotation
 * search scored with the children it carries and with the frame surface
 * that no segment explains. The same search of the torso, carrying the whole
 * body, is the re-search of a frame far worse than the typical one
 * (mf_track_options.refit_ratio, fit.c): a turn of the whole body too fast
 * for the window search. */
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "track/track_internal.h"

/* The wide search of a lost limb (mf_track_options.recover_threshold): the
 * segment is scored with the children it carries and with the frame surface
 * that no segment explains within its reach, so a limb the local search
 * settled inside another part sees where the frame's limb really is. */
static mf_status recover_segment(mf_tracker *t, int segment, double threshold, const mf_volume *volume,
                                 const mf_distance_field *field, mf_error *err)
{
    const mf_track_options *o = &t->options;
    mf__segment_problem problem;
    mf_status status = mf__tracker_prepare_problem(t, segment, 1, volume, field, &problem, err);
    /* A limb without frame surface has nothing to be found at; the whole body
     * is still scored by its one-sided term. */
    if (status != MF_OK || (problem.surface_count == 0 && segment != MF_SEGMENT_TORSO))
        return status;
    mf__search *s = &t->search;
    s->problem = &problem;
    mf__memo_clear(&s->memo);
    mf__candidate centre, best;
    memset(&centre, 0, sizeof centre);
    double centre_cost, best_cost;
    status = mf__search_evaluate(s, &centre, 1, INFINITY, &centre_cost, err);
    if (status != MF_OK || !(centre_cost > threshold))
        goto done;
    int stride = (int)lround(o->recover_step_degrees / o->step_degrees);
    int range_steps = (int)floor(o->recover_range_degrees / o->step_degrees + 1e-9);
    int moved = 0;
    best = centre;
    status = mf__search_full(s, range_steps, stride, &best, &moved, err);
    if (status == MF_OK && moved)
        status = mf__search_descend(s, 0, o->max_iterations, range_steps + stride, &best, &moved, err);
    if (status == MF_OK)
        status = mf__search_evaluate(s, &best, 1, INFINITY, &best_cost, err);
    if (status == MF_OK && best_cost < centre_cost) {
        mf__tracker_apply_candidate(t, segment, &best);
        t->recovered |= 1u << segment;
    }
done:
    s->problem = NULL;
    return status;
}

/* After the first sweep, with every segment at its local fit, limbs the
 * sweep lost get the wide search, parents before children (the frame's
 * surface re-assigned before each level, so "unexplained" is measured
 * against the pose found so far). */
mf_status mf__tracker_recover_lost_segments(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                                            mf_error *err)
{
    for (int level = 1; level < LEVEL_COUNT; level++) {
        mf_status status = mf__tracker_assign_surface(t, volume, err);
        for (int s = 0; s < MF_SEGMENT_COUNT && status == MF_OK; s++) {
            if (mf__segment_level[s] == level)
                status = recover_segment(t, s, t->options.recover_threshold, volume, field, err);
        }
        if (status != MF_OK)
            return status;
    }
    return MF_OK;
}

mf_status mf__tracker_research_torso(mf_tracker *t, const mf_volume *volume, const mf_distance_field *field,
                                     mf_error *err)
{
    mf_status status = mf__tracker_assign_surface(t, volume, err);
    if (status == MF_OK)
        status = recover_segment(t, MF_SEGMENT_TORSO, -INFINITY, volume, field, err);
    return status;
}

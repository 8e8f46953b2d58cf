/* The fit of a tracked frame against the sequence's typical one, an
 * extension of Xu, Yamasaki and Aizawa's tracker (mf_track_options
 * refit_ratio and poor_fit_ratio): the whole body's cost per voxel at the
 * pose found, with the share of the frame's surface that no moved reference
 * voxel explains, against their medians over the frames before. A frame far
 * worse than the typical one is a turn the window search did not follow
 * (the torso re-search of recover.c, driven by track.c, fixes it) or
 * something the body model lacks, such as a second body (flagged). */
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "track/track_internal.h"

/* Beyond the ratio times the typical unexplained share, a frame must leave
 * this share more of its surface unexplained to be far worse: the typical
 * share is near 0, where ratios mean nothing (normal frames of CesiumMan and
 * the synthetic motions stay within 0.045 of it). */
#define UNEXPLAINED_MARGIN 0.05

mf_status mf__tracker_measure_fit(mf_tracker *t, const mf_volume *volume, const double costs[MF_SEGMENT_COUNT],
                                  double *out_cost, double *out_unexplained, mf_error *err)
{
    *out_cost = *out_unexplained = NAN;
    /* The two-sided sweep has just given the frame's surface to the segments
     * (before its last level, whose small moves change no share that
     * matters); the one-sided cost has no such assignment of its own. */
    if (t->options.cost != MF_TRACK_COST_TWO_SIDED) {
        mf_status status = mf__tracker_assign_surface(t, volume, err);
        if (status != MF_OK)
            return status;
    }
    size_t unexplained = 0;
    for (size_t k = 0; k < volume->surface_count; k++)
        unexplained += t->surface_gap2_found[k] > UNEXPLAINED_GAP * UNEXPLAINED_GAP;
    *out_unexplained = volume->surface_count ? (double)unexplained / (double)volume->surface_count : 0.0;
    /* Each segment's cost per voxel from its last search, weighted by its voxels. */
    double sum = 0, weight = 0;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        double n = (double)mf_reference_segment_count(t->body, s);
        sum += n * costs[s];
        weight += n;
    }
    *out_cost = weight > 0 ? sum / weight : NAN;
    return MF_OK;
}

void mf__tracker_typical_fit(const mf_tracker *t, double *out_cost, double *out_unexplained)
{
    size_t n = t->fit_count < FIT_HISTORY ? t->fit_count : FIT_HISTORY;
    *out_cost = *out_unexplained = NAN;
    if (n < FIT_MIN_HISTORY)
        return;
    double values[FIT_HISTORY];
    for (int which = 0; which < 2; which++) {
        for (size_t i = 0; i < n; i++)
            values[i] = t->fit_history[i][which];
        *(which ? out_unexplained : out_cost) = mf_percentile(values, n, 0.5);
    }
}

void mf__tracker_remember_fit(mf_tracker *t, double cost, double unexplained)
{
    if (!isfinite(cost) || !isfinite(unexplained))
        return;
    double *slot = t->fit_history[t->fit_count % FIT_HISTORY];
    slot[0] = cost;
    slot[1] = unexplained;
    t->fit_count++;
}

int mf__fit_is_far_worse(const mf_frame_fit *fit, double ratio)
{
    if (!(ratio >= 0) || !isfinite(fit->typical_cost))
        return 0;
    return fit->cost > ratio * fit->typical_cost ||
           fit->unexplained > ratio * fit->typical_unexplained + UNEXPLAINED_MARGIN;
}

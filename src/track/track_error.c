/* Joint position error of a tracked motion against ground truth: the
 * accuracy measure of the tracker (distance between each tracked joint and
 * segment end and the true one, frame by frame). */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"

mf_status mf_motion_compare_joints(const mf_motion *tracked, const mf_motion *truth,
                                   size_t truth_step, mf_joint_error *out_errors, mf_error *err)
{
    assert(tracked && truth && (out_errors || tracked->frame_count == 0));
    for (size_t i = 0; i < tracked->frame_count; i++) {
        const mf_motion_frame *f = &tracked->frames[i];
        if (truth_step == 0 || f->index < 0 || (size_t)f->index >= truth->frame_count ||
            (size_t)f->index * truth_step >= truth->frame_count)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "truth: no frame %lld for tracked frame %d (the truth has %zu frames, step %zu)",
                                 (long long)f->index * (long long)truth_step, f->index, truth->frame_count,
                                 truth_step);
        const mf_rig *a = &f->posed, *b = &truth->frames[(size_t)f->index * truth_step].posed;
        mf_joint_error *e = &out_errors[i];
        for (int j = 0; j < MF_JOINT_COUNT; j++)
            e->joints[j] = mf_v3_distance(a->joints[j], b->joints[j]);
        for (int k = 0; k < MF_END_COUNT; k++)
            e->ends[k] = a->has_end[k] && b->has_end[k] ? mf_v3_distance(a->ends[k], b->ends[k]) : NAN;
    }
    return MF_OK;
}

void mf_joint_error_summarize(const mf_joint_error *errors, size_t count, size_t first,
                              mf_joint_error_summary *out_summary)
{
    assert(out_summary && (errors || count == 0));
    mf_joint_error_summary s;
    memset(&s, 0, sizeof s);
    size_t end_counts[MF_END_COUNT] = {0}, all_ends = 0;
    double joint_sum[MF_JOINT_COUNT] = {0}, end_sum[MF_END_COUNT] = {0}, total = 0, end_total = 0;
    for (size_t i = first; i < count; i++) {
        s.frame_count++;
        for (int j = 0; j < MF_JOINT_COUNT; j++) {
            double d = errors[i].joints[j];
            joint_sum[j] += d;
            total += d;
            s.joint_max[j] = d > s.joint_max[j] ? d : s.joint_max[j];
            if (d > s.max) {
                s.max = d;
                s.max_joint = j;
            }
        }
        for (int k = 0; k < MF_END_COUNT; k++) {
            double d = errors[i].ends[k];
            if (isnan(d))
                continue;
            end_counts[k]++;
            all_ends++;
            end_sum[k] += d;
            end_total += d;
            s.end_max[k] = d > s.end_max[k] ? d : s.end_max[k];
            s.end_max_all = d > s.end_max_all ? d : s.end_max_all;
        }
    }
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        s.joint_mean[j] = s.frame_count ? joint_sum[j] / (double)s.frame_count : NAN;
    for (int k = 0; k < MF_END_COUNT; k++) {
        s.end_mean[k] = end_counts[k] ? end_sum[k] / (double)end_counts[k] : NAN;
        if (!end_counts[k])
            s.end_max[k] = NAN;
    }
    s.mean = s.frame_count ? total / (double)(s.frame_count * MF_JOINT_COUNT) : NAN;
    s.end_mean_all = all_ends ? end_total / (double)all_ends : NAN;
    if (!all_ends)
        s.end_max_all = NAN;
    *out_summary = s;
}

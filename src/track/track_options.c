/* The tracking options' defaults and the paper's preset (Xu, Yamasaki and
 * Aizawa, section 3: the one-sided cost over every reference voxel, one sweep
 * of the 5x5x5 window descent per frame). The defaults are written here only;
 * the command-line help prints them from here. */
#include <string.h>

#include "midframe.h"

void mf_track_options_default(mf_track_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->cost = MF_TRACK_COST_TWO_SIDED;
    out_options->sample = MF_TRACK_SAMPLE_NEAREST;
    out_options->search = MF_TRACK_SEARCH_GRADIENT;
    out_options->voxels = MF_TRACK_VOXELS_SURFACE;
    out_options->step_degrees = 2.0;
    out_options->range_degrees = 30.0;
    out_options->reverse_weight = 2.0;
    out_options->cap = 8.0;
    out_options->passes = 3;
    out_options->max_iterations = 50;
    out_options->recover_threshold = 2.0;
    out_options->recover_range_degrees = 90.0;
    out_options->recover_step_degrees = 16.0;
    out_options->threads = 0; /* the OpenMP default */
}

void mf_track_options_paper(mf_track_options *options)
{
    options->cost = MF_TRACK_COST_ONE_SIDED;
    options->voxels = MF_TRACK_VOXELS_ALL;
    options->passes = 1;
    options->recover_threshold = -1;
}

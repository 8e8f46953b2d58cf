/* The defaults of the interpolation stage's options: the vertex binding, the
 * interpolation of section 4 (with midframe's rigid, smooth path) and the
 * non-rigid endpoint refinement of refine.c. Written here only; the
 * command-line help prints them from here. */
#include <string.h>

#include "midframe.h"

void mf_binding_options_default(mf_binding_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->blend_width = 0.0; /* hard assignment, the paper's */
}

void mf_interpolate_options_default(mf_interpolate_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->mode = MF_INTERP_RIGID;
    out_options->timing = MF_INTERP_TIMING_SMOOTH;
}

void mf_refine_options_default(mf_refine_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->max_distance = 10.0;
    out_options->min_normal_dot = 0.3;
    out_options->smoothing_passes = 2;
    out_options->iterations = 6;
}

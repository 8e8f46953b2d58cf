/* Automatic rig: frame 0's 10 joints and 5 ends found from its mesh alone
 * (work in progress: a placeholder that places the joints by proportion in
 * the bounding box, y up, facing +z; the shape analysis replaces it). */
#include <assert.h>
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"

#define DEFAULT_RESOLUTION 128
#define MIN_RESOLUTION 32
#define MAX_RESOLUTION 1024

static const char *const axis_names[] = {"auto", "+x", "-x", "+y", "-y", "+z", "-z"};
static const char *const cue_names[] = {"none", "given", "feet", "knees", "elbows", "face"};

int mf_axis_from_name(const char *name)
{
    assert(name);
    char lower[8];
    size_t n = strlen(name);
    if (n == 0 || n >= sizeof lower)
        return -1;
    for (size_t i = 0; i <= n; i++)
        lower[i] = (char)tolower((unsigned char)name[i]);
    if (strcmp(lower, "auto") == 0)
        return MF_AXIS_AUTO;
    const char *axis = lower;
    int sign = 1;
    if (*axis == '+' || *axis == '-') {
        sign = *axis == '-' ? -1 : 1;
        axis++;
    }
    if (axis[0] < 'x' || axis[0] > 'z' || axis[1] != '\0')
        return -1;
    return MF_AXIS_POS_X + 2 * (axis[0] - 'x') + (sign < 0);
}

const char *mf_axis_name(mf_axis axis)
{
    assert((int)axis >= MF_AXIS_AUTO && axis <= MF_AXIS_NEG_Z);
    return axis_names[axis];
}

void mf_axis_vector(mf_axis axis, double out[3])
{
    assert((int)axis >= MF_AXIS_AUTO && axis <= MF_AXIS_NEG_Z);
    mf_v3_set(out, 0, 0, 0);
    if (axis == MF_AXIS_AUTO)
        return;
    int k = axis - MF_AXIS_POS_X;
    out[k / 2] = k % 2 ? -1.0 : 1.0;
}

const char *mf_facing_cue_name(mf_facing_cue cue)
{
    assert((int)cue >= MF_FACING_CUE_NONE && cue <= MF_FACING_CUE_FACE);
    return cue_names[cue];
}

void mf_autorig_options_default(mf_autorig_options *options)
{
    assert(options);
    options->resolution = DEFAULT_RESOLUTION;
    options->up = MF_AXIS_AUTO;
    options->facing = MF_AXIS_AUTO;
}

static mf_status check_options(const mf_autorig_options *o, mf_error *err)
{
    if (o->resolution < MIN_RESOLUTION || o->resolution > MAX_RESOLUTION)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `resolution` must be %d to %d (got %d)", MIN_RESOLUTION,
                         MAX_RESOLUTION, o->resolution);
    if ((int)o->up < MF_AXIS_AUTO || o->up > MF_AXIS_NEG_Z || (int)o->facing < MF_AXIS_AUTO ||
        o->facing > MF_AXIS_NEG_Z)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `up` or `facing` is not an axis");
    if (o->up != MF_AXIS_AUTO && o->facing != MF_AXIS_AUTO && (o->up - 1) / 2 == (o->facing - 1) / 2)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `facing` (%s) must not lie along `up` (%s)",
                         mf_axis_name(o->facing), mf_axis_name(o->up));
    return MF_OK;
}

mf_status mf_autorig(const mf_mesh *mesh, const mf_autorig_options *options, mf_autorig_result *out,
                     mf_error *err)
{
    assert(mesh && out);
    mf_autorig_options o;
    if (options)
        o = *options;
    else
        mf_autorig_options_default(&o);
    memset(out, 0, sizeof *out);
    mf_status s = check_options(&o, err);
    if (s != MF_OK)
        return s;
    if (mesh->vertex_count == 0 || mesh->triangle_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "the mesh has no triangles: no body to rig");
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    double H = hi[1] - lo[1], cx = 0.5 * (lo[0] + hi[0]), cz = 0.5 * (lo[2] + hi[2]);
    mf_rig *r = &out->rig;
#define SET(p, x, y) mf_v3_set(p, cx + (x) * H, lo[1] + (y) * H, cz)
    SET(r->joints[MF_JOINT_TORSO_CENTER], 0, 0.56);
    SET(r->joints[MF_JOINT_NECK], 0, 0.835);
    SET(r->joints[MF_JOINT_LEFT_SHOULDER], 0.11, 0.81);
    SET(r->joints[MF_JOINT_RIGHT_SHOULDER], -0.11, 0.81);
    SET(r->joints[MF_JOINT_LEFT_ELBOW], 0.17, 0.64);
    SET(r->joints[MF_JOINT_RIGHT_ELBOW], -0.17, 0.64);
    SET(r->joints[MF_JOINT_LEFT_HIP], 0.056, 0.525);
    SET(r->joints[MF_JOINT_RIGHT_HIP], -0.056, 0.525);
    SET(r->joints[MF_JOINT_LEFT_KNEE], 0.07, 0.28);
    SET(r->joints[MF_JOINT_RIGHT_KNEE], -0.07, 0.28);
    SET(r->ends[MF_END_HEAD_TOP], 0, 0.994);
    SET(r->ends[MF_END_LEFT_HAND], 0.22, 0.5);
    SET(r->ends[MF_END_RIGHT_HAND], -0.22, 0.5);
    SET(r->ends[MF_END_LEFT_FOOT], 0.08, 0.039);
    SET(r->ends[MF_END_RIGHT_FOOT], -0.08, 0.039);
#undef SET
    memset(r->has_end, 1, sizeof r->has_end);
    mf_v3_set(out->up, 0, 1, 0);
    mf_v3_set(out->facing, 0, 0, 1);
    out->height = H;
    out->voxel_size = H / o.resolution;
    out->facing_cue = MF_FACING_CUE_NONE;
    memset(out->joint_unsure, 1, sizeof out->joint_unsure);
    memset(out->end_unsure, 1, sizeof out->end_unsure);
    out->extremity_count = 5;
    for (int e = 0; e < MF_END_COUNT; e++)
        mf_v3_copy(out->extremities[e], r->ends[e]);
    return MF_OK;
}

/* The automatic rig for the commands (rig, run, track): frame 0 read and
 * rigged by the library (mf_autorig, src/track/autorig.c: the joints found
 * from the body's own shape, after the paper's manual first-frame
 * segmentation that it replaces), its rig rounded as its file holds it, the
 * one-line summary, the joint listing and the preview. */
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

/* Within half a degree of an axis: named by it ("+y"), else the vector. */
#define AXIS_COSINE 0.99996

int cli_same_file(const char *a, const char *b)
{
    if (strcmp(a, b) == 0)
        return 1;
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int cli_autorig_frame(const char *path, const char *name, const mf_autorig_options *options, const char *hint,
                      cli_autorig *out)
{
    memset(out, 0, sizeof *out);
    mf_error err = {0};
    if (mf_mesh_read(path, &out->mesh, NULL, &err) != MF_OK)
        return cli_fail_input(&err);
    mf_status status = mf_autorig(out->mesh, options, &out->result, &err);
    if (status != MF_OK) {
        cli_error("%s: %s", name, err.message[0] ? err.message : mf_status_string(status));
        if (status == MF_ERROR_NOMEM || status == MF_ERROR_INTERNAL)
            return CLI_EXIT_INTERNAL;
        fprintf(stderr, "midframe: %s\n", hint);
        return CLI_EXIT_INPUT;
    }
    out->rig = out->result.rig;
    mf_rig_round(&out->rig);
    return CLI_EXIT_OK;
}

void cli_autorig_release(cli_autorig *rig)
{
    mf_mesh_free(rig->mesh);
    rig->mesh = NULL;
}

/* "+y" along an axis, else "(x, y, z)". */
static void describe_direction(const double v[3], char *out, size_t size)
{
    for (int a = MF_AXIS_POS_X; a <= MF_AXIS_NEG_Z; a++) {
        double axis[3];
        mf_axis_vector((mf_axis)a, axis);
        if (v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2] > AXIS_COSINE) {
            snprintf(out, size, "%s", mf_axis_name((mf_axis)a));
            return;
        }
    }
    snprintf(out, size, "(%.3f, %.3f, %.3f)", v[0], v[1], v[2]);
}

/* Appends to out (size bytes, used so far in *used), truncating. */
static void append(char *out, size_t size, size_t *used, const char *text)
{
    if (*used + 1 >= size)
        return;
    int n = snprintf(out + *used, size - *used, "%s", text);
    *used += n > 0 ? (size_t)n : 0;
    if (*used >= size)
        *used = size - 1;
}

void cli_autorig_describe(const mf_autorig_result *r, char *out, size_t size)
{
    char up[64], facing[64], head[256];
    describe_direction(r->up, up, sizeof up);
    describe_direction(r->facing, facing, sizeof facing);
    snprintf(head, sizeof head, "height %.4g, up %s, facing %s (cue: %s%s)", r->height, up, facing,
             mf_facing_cue_name(r->facing_cue), r->facing_cue == MF_FACING_CUE_NONE ? ", a guess" : "");
    size_t used = 0;
    out[0] = '\0';
    append(out, size, &used, head);
    if (r->cues_disagree)
        append(out, size, &used, "; cues disagree (left and right may be swapped)");
    if (r->headless)
        append(out, size, &used, "; headless (head_top at the neck)");
    const char *separator = "; unsure: ";
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        if (!r->joint_unsure[j])
            continue;
        append(out, size, &used, separator);
        append(out, size, &used, mf_joint_name(j));
        separator = ", ";
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        if (!r->end_unsure[e])
            continue;
        append(out, size, &used, separator);
        append(out, size, &used, mf_end_name(e));
        separator = ", ";
    }
}

void cli_autorig_list_points(int level, const mf_autorig_result *r)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        cli_log(level, "  %-16s %12.6g %12.6g %12.6g%s", mf_joint_name(j), r->rig.joints[j][0], r->rig.joints[j][1],
                r->rig.joints[j][2], r->joint_unsure[j] ? "  (unsure)" : "");
    for (int e = 0; e < MF_END_COUNT; e++)
        cli_log(level, "  %-16s %12.6g %12.6g %12.6g%s", mf_end_name(e), r->rig.ends[e][0], r->rig.ends[e][1],
                r->rig.ends[e][2], r->end_unsure[e] ? "  (unsure)" : "");
}

int cli_autorig_write_preview(const char *path, const cli_autorig *rig, int failed, const char *caption,
                              mf_error *err)
{
    mf_rig_preview preview = {rig->mesh, &rig->result, failed, caption};
    if (mf_render_write_rig_preview(path, &preview, err) != MF_OK) {
        if (strncmp(err->message, path, strlen(path)) != 0) { /* name the file */
            char message[2 * sizeof err->message];
            snprintf(message, sizeof message, "%s: %s", path, err->message);
            message[sizeof err->message - 1] = '\0';
            memcpy(err->message, message, sizeof err->message);
        }
        return err->status == MF_ERROR_NOMEM || err->status == MF_ERROR_INTERNAL ? CLI_EXIT_INTERNAL
                                                                                 : CLI_EXIT_OUTPUT;
    }
    cli_log(2, "preview: %s", path);
    return CLI_EXIT_OK;
}

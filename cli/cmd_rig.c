/* midframe rig: frame 0's joints found automatically (mf_autorig: the 10
 * joints and 5 ends of the paper's body model, which the paper places by
 * hand), written as midframe-rig/1 for run and track's --rig; optionally the
 * segmentation it implies (the nearest-bone rule of the reference body) and
 * a preview for a person to check it. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "options.h"

int cmd_rig(int argc, char **argv); /* called from main.c */

typedef struct rig_args {
    const char *output_path, *preview_path, *labels_path;
    mf_autorig_options autorig;
} rig_args;

#define ARG(field) CLI_TARGET_COMMAND, offsetof(rig_args, field)

static const cli_option rig_outputs[] = {
    {"output", 'o', "FILE", CLI_STRING, ARG(output_path), 0, 0, NULL, NULL, NULL,
     "the rig to write (midframe-rig/1), required"},
    {"preview", 0, "FILE", CLI_STRING, ARG(preview_path), 0, 0, NULL, NULL, NULL,
     "also draw front and side views of the frame with the\n"
     "bones, joints and up/facing arrows to a PNG (also when\n"
     "no person is found: what was found)"},
    {"labels-out", 0, "FILE", CLI_STRING, ARG(labels_path), 0, 0, NULL, NULL, NULL,
     "also write the segmentation the rig implies: one\n"
     "segment 0..9 per vertex (the labels of --labels)"},
    CLI_OPTION_END,
};

static const cli_option rig_search[] = {
    {"resolution", 0, "N", CLI_INT, CLI_TARGET_AUTORIG, offsetof(mf_autorig_options, resolution), 32, 1024, NULL,
     NULL, NULL, "voxels along the body's longest side; default %s"},
    CLI_OPTION_END,
};

static const cli_option *const rig_tables[] = {rig_outputs, cli_autorig_options, rig_search, cli_common_options,
                                               NULL};

static void print_usage(FILE *out)
{
    rig_args defaults;
    memset(&defaults, 0, sizeof defaults);
    mf_autorig_options_default(&defaults.autorig);
    cli_targets shown = {{NULL, NULL, NULL, NULL, &defaults, &defaults.autorig}};
    fprintf(out,
            "usage: midframe rig FRAME -o RIG [--preview PNG] [--labels-out LABELS] [OPTIONS]\n"
            "\n"
            "Finds the body model's 10 joints and 5 segment ends in one mesh (any format,\n"
            "orientation, placement and units) and writes them to RIG (midframe-rig/1),\n"
            "the --rig of 'midframe run' and 'midframe track' (which find it themselves\n"
            "when --rig is left out). Prints one line: the body's height (mesh units), its\n"
            "up and facing directions, the cue that decided the facing, and any joint it\n"
            "is unsure of; -v lists every point. A wrong rig: give --up/--facing, or edit\n"
            "RIG (torso_center is the pelvis, the hand ends the wrists, the foot ends the\n"
            "ankles) and pass it with --rig.\n"
            "\n"
            "options:\n");
    for (size_t t = 0; rig_tables[t]; t++)
        cli_print_options(out, rig_tables[t], &shown);
    fprintf(out, "\n"
                 "exit codes: 0 ok, 1 usage, 2 bad FRAME or no person found in it, 3 output\n"
                 "failure, 4 internal error\n");
}

/* No output over the frame or over another output. */
static int refuse_overwrites(const rig_args *a, const char *frame)
{
    const char *outputs[] = {a->output_path, a->preview_path, a->labels_path};
    const char *names[] = {"-o", "--preview", "--labels-out"};
    for (size_t i = 0; i < 3; i++) {
        if (!outputs[i])
            continue;
        if (cli_same_file(outputs[i], frame))
            return cli_usage_error("rig", "%s %s is FRAME; refusing to overwrite it", names[i], outputs[i]);
        for (size_t j = 0; j < i; j++)
            if (outputs[j] && cli_same_file(outputs[i], outputs[j]))
                return cli_usage_error("rig", "%s and %s name one file (%s)", names[j], names[i], outputs[i]);
    }
    return CLI_EXIT_OK;
}

static int parse_args(int argc, char **argv, rig_args *a, const char **out_frame, int *done)
{
    memset(a, 0, sizeof *a);
    mf_autorig_options_default(&a->autorig);
    cli_targets targets = {{NULL, NULL, NULL, NULL, a, &a->autorig}};
    cli_parsed parsed;
    int code = cli_parse_options("rig", argc, argv, rig_tables, NULL, &targets, print_usage, &parsed);
    *done = parsed.help;
    if (code != CLI_EXIT_OK || parsed.help)
        return code;
    if ((code = cli_finish_autorig_options("rig", &a->autorig)) != CLI_EXIT_OK)
        return code;
    int operands = argc - parsed.first_operand;
    if (operands == 0)
        return cli_usage_error("rig", "no FRAME given");
    if (operands > 1)
        return cli_usage_error("rig", "one FRAME at a time (got %d)", operands);
    if (!a->output_path)
        return cli_usage_error("rig", "-o RIG is required");
    *out_frame = argv[parsed.first_operand];
    return refuse_overwrites(a, *out_frame);
}

/* The rig's files: the rig, then the labels, then the preview. */
static int write_outputs(const rig_args *a, const char *frame, const cli_autorig *rig)
{
    mf_error err = {0};
    if (mf_rig_write(a->output_path, &rig->rig, &err) != MF_OK)
        return cli_fail_output(&err);
    if (a->labels_path) {
        size_t count = rig->mesh->vertex_count;
        uint8_t *labels = malloc(count ? count : 1);
        if (!labels) {
            cli_error("out of memory for %zu labels", count);
            return CLI_EXIT_INTERNAL;
        }
        mf_rig_label_vertices(rig->mesh, &rig->rig, labels);
        mf_status status = mf_labels_write(a->labels_path, labels, count, &err);
        free(labels);
        if (status != MF_OK)
            return cli_fail_output(&err);
    }
    if (a->preview_path) {
        int code = cli_autorig_write_preview(a->preview_path, rig, 0, frame, &err);
        if (code != CLI_EXIT_OK)
            cli_error("%s", err.message);
        return code;
    }
    return CLI_EXIT_OK;
}

int cmd_rig(int argc, char **argv)
{
    rig_args a;
    const char *frame = NULL;
    int done = 0;
    int code = parse_args(argc, argv, &a, &frame, &done);
    if (code != CLI_EXIT_OK || done)
        return code;
    cli_autorig rig;
    code = cli_autorig_frame(frame, frame, &a.autorig,
                             "write the rig by hand instead (midframe-rig/1: README, 'Rigging') and give it to "
                             "run or track with --rig",
                             &rig);
    if (code == CLI_EXIT_INPUT && rig.mesh && a.preview_path) {
        /* What was found, for a person to see why. */
        mf_error err = {0};
        if (cli_autorig_write_preview(a.preview_path, &rig, 1, frame, &err) != CLI_EXIT_OK)
            cli_error("%s", err.message);
    }
    if (code == CLI_EXIT_OK) {
        char line[1024];
        cli_autorig_describe(&rig.result, line, sizeof line);
        cli_log(1, "%s: %s", frame, line);
        cli_autorig_list_points(2, &rig.result);
        code = write_outputs(&a, frame, &rig);
    }
    cli_autorig_release(&rig);
    return code;
}

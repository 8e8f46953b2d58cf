/* midframe: the command-line program. A table of subcommands; each lives in
 * its own cmd_*.c and declares its options in tables (options.h) that one
 * getopt_long parser reads; the grid and tracking tables are shared. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

int cmd_info(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_synth(int argc, char **argv);
int cmd_voxelize(int argc, char **argv);
int cmd_track(int argc, char **argv);
int cmd_run(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_rig(int argc, char **argv);

typedef struct cli_command {
    const char *name;
    cli_command_fn run;
    const char *summary;
} cli_command;

/* Each stage adds its line here when its command exists. */
static const cli_command commands[] = {
    {"info", cmd_info, "print format, size, bounds and edge topology of mesh files"},
    {"convert", cmd_convert, "convert a mesh between PLY, OBJ and OFF"},
    {"rig", cmd_rig, "find frame 0's joints automatically (midframe-rig/1, a preview to check it)"},
    {"track", cmd_track, "estimate the body model's pose in every frame (motion.json)"},
    {"run", cmd_run, "the whole job: track the body and write the up-converted sequence"},
    {"eval", cmd_eval, "score a run's frames against the true frames and the repeat baseline"},
    {"render", cmd_render, "draw meshes: contact sheets, per-frame PNGs, animated GIF previews"},
    {"synth", cmd_synth, "write a synthetic moving human with its ground truth"},
    {"voxelize", cmd_voxelize, "voxelize frames on one grid, with distance fields (debug point clouds)"},
    {NULL, NULL, NULL},
};

static void print_help(FILE *out)
{
    fprintf(out,
            "usage: midframe [--help] [--version] COMMAND [OPTIONS] ...\n"
            "\n"
            "Frame rate up-conversion of time-varying meshes by tracking an articulated\n"
            "human model (Xu, Yamasaki and Aizawa).\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; commands[i].name; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out,
            "\n"
            "Run 'midframe COMMAND --help' for a command's options.\n"
            "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_help(stderr);
        return CLI_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        print_help(stdout);
        return CLI_EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("midframe %s\n", mf_version_string());
        return CLI_EXIT_OK;
    }
    for (size_t i = 0; commands[i].name; i++) {
        if (strcmp(argv[1], commands[i].name) == 0)
            return commands[i].run(argc - 1, argv + 1);
    }
    cli_error("unknown command '%s'", argv[1]);
    fprintf(stderr, "see 'midframe --help'\n");
    return CLI_EXIT_USAGE;
}

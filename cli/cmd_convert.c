/* midframe convert: reads a mesh in any supported format and writes it in another. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe convert [OPTIONS] IN OUT\n"
            "\n"
            "Reads the mesh IN (.ply .obj .off, checked by content) and writes it to OUT.\n"
            "OUT is written under a temporary name and renamed into place; IN is never\n"
            "overwritten.\n"
            "\n"
            "options:\n"
            "  -f, --format FORMAT  ply (binary little-endian), ply-ascii, ply-be (binary\n"
            "                       big-endian), obj or off (COFF when the mesh has colours);\n"
            "                       default: from OUT's extension (.ply gives ply)\n"
            "  -q, --quiet          print errors only\n"
            "  -v, --verbose        more messages on stderr\n"
            "  -h, --help           show this help and exit\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 IN cannot be read, 3 OUT cannot be written\n");
}

static int parse_format(const char *text, mf_mesh_format *out)
{
    static const struct {
        const char *name;
        mf_mesh_format format;
    } names[] = {
        {"ply", MF_MESH_FORMAT_PLY}, {"ply-ascii", MF_MESH_FORMAT_PLY_ASCII},
        {"ply-be", MF_MESH_FORMAT_PLY_BIG_ENDIAN}, {"obj", MF_MESH_FORMAT_OBJ}, {"off", MF_MESH_FORMAT_OFF},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (strcmp(text, names[i].name) == 0) {
            *out = names[i].format;
            return 0;
        }
    }
    return 1;
}

/* The same path, or two names of one existing file (links, ./ prefixes). */
static int same_file(const char *a, const char *b)
{
    if (strcmp(a, b) == 0)
        return 1;
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int cmd_convert(int argc, char **argv); /* called from main.c */

int cmd_convert(int argc, char **argv)
{
    static const struct option options[] = {
        {"format", required_argument, NULL, 'f'},
        {"quiet", no_argument, NULL, 'q'},
        {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    mf_mesh_write_options write_options = {MF_MESH_FORMAT_AUTO};
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":f:qvh", options, NULL)) != -1) {
        switch (c) {
        case 'f':
            if (parse_format(optarg, &write_options.format))
                return cli_usage_error("convert", "--format expects ply, ply-ascii, ply-be, obj or off, not '%s'",
                                       optarg);
            break;
        case 'q': cli_verbosity = 0; break;
        case 'v': cli_verbosity++; break;
        case 'h': print_usage(stdout); return CLI_EXIT_OK;
        case ':': return cli_usage_error("convert", "option '%s' needs a value", argv[optind - 1]);
        default: return cli_usage_error("convert", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (argc - optind != 2)
        return cli_usage_error("convert", "expected IN and OUT, got %d argument%s", argc - optind,
                               argc - optind == 1 ? "" : "s");
    const char *in = argv[optind], *out = argv[optind + 1];
    if (same_file(in, out))
        return cli_usage_error("convert", "IN and OUT are the same file (%s); refusing to overwrite the input", in);
    if (write_options.format == MF_MESH_FORMAT_AUTO && mf_mesh_format_from_path(out) == MF_MESH_FORMAT_AUTO)
        return cli_usage_error("convert", "cannot tell the format of '%s' from its extension; use --format", out);
    mf_error err = {0};
    mf_mesh *mesh = NULL;
    mf_mesh_format found = MF_MESH_FORMAT_AUTO;
    if (mf_mesh_read(in, &mesh, &found, &err) != MF_OK)
        return cli_fail_input(&err);
    int code = CLI_EXIT_OK;
    if (mf_mesh_write(out, mesh, &write_options, &err) != MF_OK)
        code = cli_fail_output(&err);
    else
        cli_log(2, "%s (%s, %u vertices, %u triangles) -> %s", in, mf_mesh_format_name(found), mesh->vertex_count,
                mesh->triangle_count, out);
    mf_mesh_free(mesh);
    return code;
}

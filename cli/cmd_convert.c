/* midframe convert: reads a mesh in any supported format and writes it in another. */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "options.h"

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

int cmd_convert(int argc, char **argv); /* called from main.c */

int cmd_convert(int argc, char **argv)
{
    static const cli_option convert_options[] = {
        {"format", 'f', "FORMAT", CLI_CHOICE, CLI_TARGET_COMMAND, offsetof(mf_mesh_write_options, format), 0, 0,
         cli_mesh_format_names, NULL, NULL, NULL},
        CLI_OPTION_END,
    };
    static const cli_option *const tables[] = {convert_options, cli_common_options, NULL};
    mf_mesh_write_options write_options;
    mf_mesh_write_options_default(&write_options);
    cli_targets targets = {{NULL, NULL, NULL, NULL, &write_options}};
    cli_parsed parsed;
    int code = cli_parse_options("convert", argc, argv, tables, NULL, &targets, print_usage, &parsed);
    if (code || parsed.help)
        return code;
    int first = parsed.first_operand;
    if (argc - first != 2)
        return cli_usage_error("convert", "expected IN and OUT, got %d argument%s", argc - first,
                               argc - first == 1 ? "" : "s");
    const char *in = argv[first], *out = argv[first + 1];
    if (cli_same_file(in, out))
        return cli_usage_error("convert", "IN and OUT are the same file (%s); refusing to overwrite the input", in);
    if (write_options.format == MF_MESH_FORMAT_AUTO && mf_mesh_format_from_path(out) == MF_MESH_FORMAT_AUTO)
        return cli_usage_error("convert", "cannot tell the format of '%s' from its extension; use --format", out);
    mf_error err = {0};
    mf_mesh *mesh = NULL;
    mf_mesh_format found = MF_MESH_FORMAT_AUTO;
    if (mf_mesh_read(in, &mesh, &found, &err) != MF_OK)
        return cli_fail_input(&err);
    if (mf_mesh_write(out, mesh, &write_options, &err) != MF_OK)
        code = cli_fail_output(&err);
    else
        cli_log(2, "%s (%s, %u vertices, %u triangles) -> %s", in, mf_mesh_format_name(found), mesh->vertex_count,
                mesh->triangle_count, out);
    mf_mesh_free(mesh);
    return code;
}

/* midframe info: format, size, bounds and edge topology of mesh files. */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "options.h"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe info [OPTIONS] FILE...\n"
            "\n"
            "Prints, for each mesh file (.ply .obj .off), its format, vertex and triangle\n"
            "counts, whether it has vertex colours, its bounding box, and its edge topology:\n"
            "boundary edges (used by one triangle), non-manifold edges (used by three or\n"
            "more), misoriented edges, degenerate triangles, connected components, and\n"
            "whether it is closed (watertight: no boundary and no non-manifold edge).\n"
            "A file that cannot be read is reported and the others are still shown.\n"
            "\n"
            "options:\n"
            "  -q, --quiet    print errors only\n"
            "  -v, --verbose  more messages on stderr\n"
            "  -h, --help     show this help and exit\n"
            "\n"
            "exit codes: 0 every file read, 1 usage, 2 some file could not be read\n");
}

static void print_info(const char *path, const mf_mesh *mesh, mf_mesh_format format, const mf_mesh_stats *stats)
{
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    printf("%s\n", path);
    printf("  format          %s\n", mf_mesh_format_name(format));
    printf("  vertices        %u\n", mesh->vertex_count);
    printf("  triangles       %u\n", mesh->triangle_count);
    printf("  colours         %s\n", mesh->colors ? "yes" : "no");
    if (mesh->vertex_count)
        printf("  bounding box    [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]\n", lo[0], lo[1], lo[2], hi[0], hi[1],
               hi[2]);
    else
        printf("  bounding box    (empty)\n");
    printf("  edges           %llu\n", (unsigned long long)stats->edge_count);
    printf("  boundary edges  %llu\n", (unsigned long long)stats->boundary_edge_count);
    printf("  non-manifold    %llu edges\n", (unsigned long long)stats->nonmanifold_edge_count);
    printf("  misoriented     %llu edges\n", (unsigned long long)stats->misoriented_edge_count);
    printf("  degenerate      %llu triangles\n", (unsigned long long)stats->degenerate_triangle_count);
    printf("  components      %u\n", stats->component_count);
    printf("  closed          %s\n", stats->is_closed ? "yes" : "no");
}

int cmd_info(int argc, char **argv); /* called from main.c */

int cmd_info(int argc, char **argv)
{
    static const cli_option *const tables[] = {cli_common_options, NULL};
    cli_targets targets = {{NULL, NULL, NULL, NULL, NULL}};
    cli_parsed parsed;
    int usage = cli_parse_options("info", argc, argv, tables, NULL, &targets, print_usage, &parsed);
    if (usage || parsed.help)
        return usage;
    int first = parsed.first_operand;
    if (first >= argc)
        return cli_usage_error("info", "no input file");
    int exit_code = CLI_EXIT_OK;
    for (int i = first; i < argc; i++) {
        mf_error err = {0};
        mf_mesh *mesh = NULL;
        mf_mesh_format format = MF_MESH_FORMAT_AUTO;
        mf_mesh_stats stats;
        int code = CLI_EXIT_OK;
        if (mf_mesh_read(argv[i], &mesh, &format, &err) != MF_OK)
            code = cli_fail_input(&err);
        else if (mf_mesh_compute_stats(mesh, &stats, &err) != MF_OK)
            code = cli_fail_input(&err);
        else
            print_info(argv[i], mesh, format, &stats);
        if (code != CLI_EXIT_OK && (exit_code == CLI_EXIT_OK || code == CLI_EXIT_INTERNAL))
            exit_code = code;
        fflush(stdout);
        mf_mesh_free(mesh);
    }
    return exit_code;
}

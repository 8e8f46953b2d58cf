/* midframe voxelize: the volume stages on their own, for inspection. One
 * lattice is fitted to every input frame; then each frame is read, voxelized
 * in its own window of it (parity count, majority vote, surface voxels), given its distance field and written
 * as a point cloud of its occupied voxel centres, one frame in memory at a time. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "options.h"

typedef struct voxelize_args {
    const char *output_dir;
    mf_grid_options grid;
    mf_voxelize_options voxelize;
    mf_distance_metric metric;
    char **inputs;
    size_t input_count;
} voxelize_args;

#define ARG(field) CLI_TARGET_COMMAND, offsetof(voxelize_args, field)

static const cli_option voxelize_outputs[] = {
    {"output", 'o', "DIR", CLI_STRING, ARG(output_dir), 0, 0, NULL, NULL, NULL,
     "folder for the point clouds, created if missing\n"
     "(required)"},
    CLI_OPTION_END,
};

static const cli_option voxelize_own[] = {
    {"directions", 0, "N", CLI_INT, ARG(voxelize.directions), 1, 3, NULL, NULL, NULL,
     "ray directions voted over, 1 to 3 (x, y, z);\n"
     "default %s"},
    {"no-surface", 0, NULL, CLI_FLAG, ARG(voxelize.no_surface), 0, 0, NULL, NULL, NULL,
     "do not add the voxels the triangles pass through"},
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet,
     "print errors only"},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose,
     "more messages on stderr"},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, "show this help and exit"},
    CLI_OPTION_END,
};

static const cli_option *const voxelize_tables[] = {voxelize_outputs, cli_grid_options, voxelize_own, NULL};

/* The short letters voxelize has always had for the grid options. */
static const cli_alias voxelize_aliases[] = {
    {'r', "resolution"}, {'s', "voxel-size"}, {'m', "margin"}, {'d', "distance"}, {0, NULL},
};

static void default_args(voxelize_args *a)
{
    memset(a, 0, sizeof *a);
    mf_track_options track;
    cli_default_pipeline(&a->grid, &a->metric, &track);
    mf_voxelize_options_default(&a->voxelize);
}

static void print_usage(FILE *out)
{
    voxelize_args defaults;
    default_args(&defaults);
    cli_targets shown = {{&defaults.grid, &defaults.metric, NULL, NULL, &defaults}};
    fprintf(out,
            "usage: midframe voxelize [OPTIONS] MESH... -o DIR\n"
            "       midframe voxelize [OPTIONS] FOLDER -o DIR\n"
            "\n"
            "Fits one lattice of cubic voxels to the frames (the voxel size follows the\n"
            "body: --resolution voxels along the longest side of a frame's own padded\n"
            "box, the median over the frames), then for each frame, in its own window of\n"
            "the lattice (its box plus the margin): voxelizes it by parity\n"
            "counting along the three axes (a voxel is inside when the majority of the\n"
            "directions say so; the voxels the triangles pass through are added), builds\n"
            "its distance field, and writes DIR/<name>_voxels.ply, the occupied voxel\n"
            "centres as a point cloud in mesh coordinates (surface voxels light, interior\n"
            "voxels blue). Prints per frame the occupied and surface voxel counts, the\n"
            "inside volume in mesh units^3 (voxels voted inside, without the added surface\n"
            "voxels), the largest distance in the grid, and the time of each stage.\n"
            "A FOLDER is read in natural order (2.ply before 10.ply). A frame with no\n"
            "triangles, or whose box is over 10 times larger or smaller than the median\n"
            "frame's (other units?), is refused; one whose box jumps over 2 body sizes\n"
            "from both neighbours' is warned about.\n"
            "DIR must not be a folder holding an input.\n"
            "\n"
            "options:\n");
    for (size_t t = 0; voxelize_tables[t]; t++)
        cli_print_options(out, voxelize_tables[t], &shown);
    fprintf(out, "  -r, -s, -m, -d          --resolution, --voxel-size, --margin, --distance\n"
                 "\n"
                 "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error\n");
}

/* Returns 0, -1 after --help, or an exit code. */
static int parse_args(int argc, char **argv, voxelize_args *a)
{
    default_args(a);
    cli_targets targets = {{&a->grid, &a->metric, NULL, NULL, a}};
    cli_parsed parsed;
    int code = cli_parse_options("voxelize", argc, argv, voxelize_tables, voxelize_aliases, &targets, print_usage,
                                 &parsed);
    if (code || parsed.help)
        return code ? code : -1;
    if ((code = cli_finish_grid_options("voxelize", &parsed, voxelize_tables, &a->grid)) != 0)
        return code;
    if (!a->output_dir)
        return cli_usage_error("voxelize", "no output folder (-o DIR)");
    if (parsed.first_operand >= argc)
        return cli_usage_error("voxelize", "no input mesh");
    return cli_collect_inputs(argc - parsed.first_operand, argv + parsed.first_operand, &a->inputs,
                              &a->input_count);
}

/* "DIR/<input name without extension>_voxels.ply" in a malloc'd string. */
static char *output_path(const char *dir, const char *input)
{
    const char *name = strrchr(input, '/');
    name = name ? name + 1 : input;
    const char *dot = strrchr(name, '.');
    size_t stem = dot && dot != name ? (size_t)(dot - name) : strlen(name);
    size_t size = strlen(dir) + stem + sizeof "/_voxels.ply";
    char *path = malloc(size);
    if (path)
        snprintf(path, size, "%s/%.*s_voxels.ply", dir, (int)stem, name);
    return path;
}

static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Whether the folder holding path is dir (the same folder by device and inode). */
static int folder_holds(const char *dir, const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        return same_file(dir, ".");
    size_t length = slash == path ? 1 : (size_t)(slash - path);
    char *parent = malloc(length + 1);
    if (!parent)
        return 0;
    memcpy(parent, path, length);
    parent[length] = '\0';
    int same = same_file(dir, parent);
    free(parent);
    return same;
}

/* Refuses an output folder holding an input (the point clouds would mix with
 * the frames and be read as frames next time) and outputs that would
 * overwrite an input or each other. */
static int check_outputs(const voxelize_args *a, char **outputs)
{
    for (size_t i = 0; i < a->input_count; i++)
        if (folder_holds(a->output_dir, a->inputs[i]))
            return cli_usage_error("voxelize", "the output folder %s holds the input %s; choose another folder",
                                   a->output_dir, a->inputs[i]);
    for (size_t i = 0; i < a->input_count; i++) {
        for (size_t j = 0; j < a->input_count; j++)
            if (same_file(outputs[i], a->inputs[j]))
                return cli_usage_error("voxelize", "%s would overwrite the input %s", outputs[i], a->inputs[j]);
        for (size_t j = 0; j < i; j++)
            if (strcmp(outputs[i], outputs[j]) == 0)
                return cli_usage_error("voxelize", "%s and %s would both write %s", a->inputs[j], a->inputs[i],
                                       outputs[i]);
    }
    return CLI_EXIT_OK;
}

static int make_output_dir(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (S_ISDIR(st.st_mode))
            return CLI_EXIT_OK;
        cli_error("%s: exists and is not a folder", dir);
        return CLI_EXIT_OUTPUT;
    }
    if (mkdir(dir, 0777) != 0) {
        cli_error("%s: cannot create the folder: %s", dir, strerror(errno));
        return CLI_EXIT_OUTPUT;
    }
    return CLI_EXIT_OK;
}

/* The occupied voxel centres as a point cloud; surface voxels light. */
static mf_status write_point_cloud(const char *path, const mf_volume *vol, mf_error *err)
{
    if (vol->occupied_count > UINT32_MAX)
        return MF_ERROR_LIMIT;
    mf_mesh *cloud = NULL;
    mf_status status = mf_mesh_create((uint32_t)vol->occupied_count, 0, 1, &cloud, err);
    if (status != MF_OK)
        return status;
    const int32_t *d = vol->grid.dims;
    size_t s = 0;
    for (size_t n = 0; n < vol->occupied_count; n++) {
        uint32_t idx = vol->occupied[n];
        double voxel[3] = {(double)(idx % (uint32_t)d[0]), (double)(idx / (uint32_t)d[0] % (uint32_t)d[1]),
                           (double)(idx / ((uint32_t)d[0] * (uint32_t)d[1]))};
        double world[3];
        mf_grid_voxel_to_world(&vol->grid, voxel, world);
        while (s < vol->surface_count && vol->surface[s] < idx)
            s++;
        int on_surface = s < vol->surface_count && vol->surface[s] == idx;
        static const uint8_t light[3] = {235, 225, 200}, blue[3] = {50, 90, 170};
        for (int k = 0; k < 3; k++) {
            cloud->positions[3 * n + (size_t)k] = (float)world[k];
            cloud->colors[3 * n + (size_t)k] = on_surface ? light[k] : blue[k];
        }
    }
    status = mf_mesh_write(path, cloud, NULL, err);
    mf_mesh_free(cloud);
    return status;
}

static double field_max(const mf_distance_field *field)
{
    size_t n = mf_grid_voxel_count(&field->grid);
    double best = 0;
    for (size_t i = 0; i < n; i++) {
        double v = field->metric == MF_DISTANCE_L1 ? (double)field->l1[i] : (double)field->euclidean[i];
        best = v > best ? v : best;
    }
    return best;
}

static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* Reads, voxelizes, measures and writes one frame. */
static int process_frame(const voxelize_args *a, const mf_lattice *lattice, const char *input, const char *output)
{
    mf_error err = {0};
    mf_mesh *mesh = NULL;
    mf_volume *vol = NULL;
    mf_distance_field *field = NULL;
    int code = CLI_EXIT_OK;
    double t0 = cli_now_seconds();
    if (mf_mesh_read(input, &mesh, NULL, &err) != MF_OK) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    double t1 = cli_now_seconds();
    mf_grid window;
    if (mf_grid_window(lattice, mesh, &window, &err) != MF_OK ||
        mf_volume_build(mesh, &window, &a->voxelize, &vol, &err) != MF_OK) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    double t2 = cli_now_seconds();
    if (mf_distance_build(vol, a->metric, &field, &err) != MF_OK) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    double t3 = cli_now_seconds();
    mf_status status = write_point_cloud(output, vol, &err);
    if (status != MF_OK) {
        if (status == MF_ERROR_LIMIT)
            snprintf(err.message, sizeof err.message, "%s: too many occupied voxels for a point cloud", output);
        code = cli_fail_output(&err);
        goto cleanup;
    }
    double t4 = cli_now_seconds();
    double s = lattice->voxel_size;
    if (cli_verbosity() >= 1)
        printf("%-24s %10zu %9zu %13.6g %12g %8.1f %11.1f %11.1f %8.1f\n", base_name(input), vol->occupied_count,
               vol->surface_count, (double)vol->inside_count * s * s * s, field_max(field), 1e3 * (t1 - t0),
               1e3 * (t2 - t1), 1e3 * (t3 - t2), 1e3 * (t4 - t3));
    cli_log(2, "wrote %s", output);
cleanup:
    fflush(stdout);
    mf_distance_free(field);
    mf_volume_free(vol);
    mf_mesh_free(mesh);
    return code;
}

int cmd_voxelize(int argc, char **argv); /* called from main.c */

int cmd_voxelize(int argc, char **argv)
{
    voxelize_args a;
    int code = parse_args(argc, argv, &a);
    if (code != CLI_EXIT_OK) {
        cli_free_paths(a.inputs, a.input_count);
        return code < 0 ? CLI_EXIT_OK : code;
    }
    char **outputs = calloc(a.input_count + 1, sizeof *outputs);
    if (!outputs) {
        cli_error("out of memory");
        code = CLI_EXIT_INTERNAL;
        goto cleanup;
    }
    for (size_t i = 0; i < a.input_count; i++) {
        outputs[i] = output_path(a.output_dir, a.inputs[i]);
        if (!outputs[i]) {
            cli_error("out of memory");
            code = CLI_EXIT_INTERNAL;
            goto cleanup;
        }
    }
    code = check_outputs(&a, outputs);
    if (code != CLI_EXIT_OK)
        goto cleanup;

    double start = cli_now_seconds();
    mf_sequence_grid grid;
    mf_error err = {0};
    if (mf_grid_fit_sequence((const char *const *)a.inputs, a.input_count, &a.grid, NULL, NULL, &grid, &err) !=
        MF_OK) {
        code = cli_fail_input(&err);
        goto cleanup;
    }
    cli_report_grid(&grid, (const char *const *)a.inputs);
    code = make_output_dir(a.output_dir);
    if (code != CLI_EXIT_OK)
        goto cleanup;
    if (cli_verbosity() >= 1) {
        printf("grid: voxels of %.6g, frame 0's window %d x %d x %d at [%.6g, %.6g, %.6g], the largest %d x %d x %d, "
               "%s distance; bounds read in %.1f ms\n",
               grid.lattice.voxel_size, (int)grid.first.dims[0], (int)grid.first.dims[1], (int)grid.first.dims[2],
               grid.first.origin[0], grid.first.origin[1], grid.first.origin[2], (int)grid.largest[0],
               (int)grid.largest[1], (int)grid.largest[2], a.metric == MF_DISTANCE_L1 ? "l1" : "euclidean",
               1e3 * (cli_now_seconds() - start));
        printf("%-24s %10s %9s %13s %12s %8s %11s %11s %8s\n", "frame", "occupied", "surface", "inside_volume",
               "max_distance", "read_ms", "voxelize_ms", "distance_ms", "write_ms");
    }
    cli_progress progress;
    cli_progress_begin(&progress, "voxelize");
    for (size_t i = 0; i < a.input_count && code == CLI_EXIT_OK; i++) {
        code = process_frame(&a, &grid.lattice, a.inputs[i], outputs[i]);
        cli_progress_update(&progress, i + 1, a.input_count);
    }
    cli_progress_end(&progress);

cleanup:
    if (outputs)
        cli_free_paths(outputs, a.input_count);
    cli_free_paths(a.inputs, a.input_count);
    return code;
}

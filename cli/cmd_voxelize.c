/* midframe voxelize: the volume stages on their own, for inspection. One grid
 * is fitted around every input frame; then each frame is read, voxelized (parity
 * count, majority vote, surface voxels), given its distance field and written
 * as a point cloud of its occupied voxel centres, one frame in memory at a time. */
#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe voxelize [OPTIONS] MESH... -o DIR\n"
            "       midframe voxelize [OPTIONS] FOLDER -o DIR\n"
            "\n"
            "Fits one grid of cubic voxels around all the frames (the union of their\n"
            "bounding boxes plus a margin), then for each frame: voxelizes it by parity\n"
            "counting along the three axes (a voxel is inside when the majority of the\n"
            "directions say so; the voxels the triangles pass through are added), builds\n"
            "its distance field, and writes DIR/<name>_voxels.ply, the occupied voxel\n"
            "centres as a point cloud in mesh coordinates (surface voxels light, interior\n"
            "voxels blue). Prints per frame the occupied and surface voxel counts, the\n"
            "inside volume in mesh units^3 (voxels voted inside, without the added surface\n"
            "voxels), the largest distance in the grid, and the time of each stage.\n"
            "A FOLDER is read in natural order (2.ply before 10.ply). A frame with no\n"
            "vertices, or whose box is over 10 times larger or smaller than the median\n"
            "frame's or lies over 10 median diagonals from it (other units?), is refused.\n"
            "DIR must not be a folder holding an input.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR       folder for the point clouds, created if missing (required)\n"
            "  -r, --resolution N     voxels along the longest side of the padded box\n"
            "                         (default 128)\n"
            "  -s, --voxel-size S     voxel edge in mesh units, instead of --resolution\n"
            "  -m, --margin M         empty voxels around the box on every side (default 8)\n"
            "  -d, --distance METRIC  l1 (6-neighbour path length, default) or euclidean\n"
            "      --directions N     ray directions voted over, 1 to 3 (default 3: x, y, z)\n"
            "      --no-surface       do not add the voxels the triangles pass through\n"
            "      --max-memory MIB   refuse a grid whose frame would need more\n"
            "                         (default: half of the machine's memory)\n"
            "  -q, --quiet            print errors only\n"
            "  -v, --verbose          more messages on stderr\n"
            "  -h, --help             show this help and exit\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error\n");
}

typedef struct voxelize_args {
    const char *output_dir;
    mf_grid_options grid;
    mf_voxelize_options voxelize;
    mf_distance_metric metric;
    char **inputs;
    size_t input_count;
} voxelize_args;

enum { OPT_DIRECTIONS = 1000, OPT_NO_SURFACE, OPT_MAX_MEMORY };

static int parse_args(int argc, char **argv, voxelize_args *a)
{
    static const struct option options[] = {
        {"output", required_argument, NULL, 'o'},
        {"resolution", required_argument, NULL, 'r'},
        {"voxel-size", required_argument, NULL, 's'},
        {"margin", required_argument, NULL, 'm'},
        {"distance", required_argument, NULL, 'd'},
        {"directions", required_argument, NULL, OPT_DIRECTIONS},
        {"no-surface", no_argument, NULL, OPT_NO_SURFACE},
        {"max-memory", required_argument, NULL, OPT_MAX_MEMORY},
        {"quiet", no_argument, NULL, 'q'},
        {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    int c, resolution_given = 0, margin = 8;
    double mib = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":o:r:s:m:d:qvh", options, NULL)) != -1) {
        switch (c) {
        case 'o': a->output_dir = optarg; break;
        case 'r':
            if (cli_parse_int("voxelize", "--resolution", optarg, 2, 65536, &a->grid.resolution))
                return CLI_EXIT_USAGE;
            resolution_given = 1;
            break;
        case 's':
            if (cli_parse_double("voxelize", "--voxel-size", optarg, 1e-300, 1e300, &a->grid.voxel_size))
                return CLI_EXIT_USAGE;
            break;
        case 'm':
            if (cli_parse_int("voxelize", "--margin", optarg, 0, 65536, &margin))
                return CLI_EXIT_USAGE;
            break;
        case 'd':
            if (strcmp(optarg, "l1") == 0)
                a->metric = MF_DISTANCE_L1;
            else if (strcmp(optarg, "euclidean") == 0)
                a->metric = MF_DISTANCE_EUCLIDEAN;
            else
                return cli_usage_error("voxelize", "--distance expects l1 or euclidean, not '%s'", optarg);
            break;
        case OPT_DIRECTIONS:
            if (cli_parse_int("voxelize", "--directions", optarg, 1, 3, &a->voxelize.directions))
                return CLI_EXIT_USAGE;
            break;
        case OPT_NO_SURFACE: a->voxelize.no_surface = 1; break;
        case OPT_MAX_MEMORY:
            if (cli_parse_double("voxelize", "--max-memory", optarg, 1e-6, 1e12, &mib))
                return CLI_EXIT_USAGE;
            a->grid.max_memory = mib * 1048576.0;
            break;
        case 'q': cli_verbosity = 0; break;
        case 'v': cli_verbosity++; break;
        case 'h': print_usage(stdout); return -1;
        case ':': return cli_usage_error("voxelize", "option '%s' needs a value", argv[optind - 1]);
        default: return cli_usage_error("voxelize", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (resolution_given && a->grid.voxel_size > 0)
        return cli_usage_error("voxelize", "give --resolution or --voxel-size, not both");
    a->grid.margin = margin == 0 ? -1 : margin; /* the library reads 0 as the default */
    if (!a->output_dir)
        return cli_usage_error("voxelize", "no output folder (-o DIR)");
    if (optind >= argc)
        return cli_usage_error("voxelize", "no input mesh");
    return cli_collect_inputs(argc - optind, argv + optind, &a->inputs, &a->input_count);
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

/* The sequence grid: each frame is read once for its bounding box, then
 * mf_grid_fit_frames checks that the frames agree (names an empty frame or
 * one in other units) and fits the grid around their union. */
static int fit_sequence_grid(const voxelize_args *a, mf_grid *out_grid)
{
    float *lo = malloc(3 * a->input_count * sizeof *lo);
    float *hi = malloc(3 * a->input_count * sizeof *hi);
    int code = CLI_EXIT_OK;
    mf_error err = {0};
    if (!lo || !hi) {
        cli_error("out of memory");
        code = CLI_EXIT_INTERNAL;
        goto cleanup;
    }
    for (size_t i = 0; i < a->input_count; i++) {
        mf_mesh *mesh = NULL;
        if (mf_mesh_read(a->inputs[i], &mesh, NULL, &err) != MF_OK) {
            code = cli_fail_input(&err);
            goto cleanup;
        }
        mf_mesh_compute_bounds(mesh, lo + 3 * i, hi + 3 * i);
        mf_mesh_free(mesh);
    }
    if (mf_grid_fit_frames(lo, hi, a->input_count, (const char *const *)a->inputs, &a->grid, out_grid, &err) !=
        MF_OK)
        code = cli_fail_input(&err);
cleanup:
    free(lo);
    free(hi);
    return code;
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
static int process_frame(const voxelize_args *a, const mf_grid *grid, const char *input, const char *output)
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
    if (mf_volume_build(mesh, grid, &a->voxelize, &vol, &err) != MF_OK) {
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
    double s = grid->voxel_size;
    if (cli_verbosity >= 1)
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
    memset(&a, 0, sizeof a);
    a.metric = MF_DISTANCE_L1;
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
    mf_grid grid;
    code = fit_sequence_grid(&a, &grid);
    if (code != CLI_EXIT_OK)
        goto cleanup;
    code = make_output_dir(a.output_dir);
    if (code != CLI_EXIT_OK)
        goto cleanup;
    if (cli_verbosity >= 1) {
        printf("grid: %d x %d x %d voxels of %.6g, origin [%.6g, %.6g, %.6g], %s distance; bounds read in %.1f ms\n",
               (int)grid.dims[0], (int)grid.dims[1], (int)grid.dims[2], grid.voxel_size, grid.origin[0],
               grid.origin[1], grid.origin[2], a.metric == MF_DISTANCE_L1 ? "l1" : "euclidean",
               1e3 * (cli_now_seconds() - start));
        printf("%-24s %10s %9s %13s %12s %8s %11s %11s %8s\n", "frame", "occupied", "surface", "inside_volume",
               "max_distance", "read_ms", "voxelize_ms", "distance_ms", "write_ms");
    }
    cli_progress progress;
    cli_progress_begin(&progress, "voxelize");
    for (size_t i = 0; i < a.input_count && code == CLI_EXIT_OK; i++) {
        code = process_frame(&a, &grid, a.inputs[i], outputs[i]);
        cli_progress_update(&progress, i + 1, a.input_count);
    }
    cli_progress_end(&progress);

cleanup:
    if (outputs)
        cli_free_paths(outputs, a.input_count);
    cli_free_paths(a.inputs, a.input_count);
    return code;
}

/* midframe render: contact sheets, per-frame PNGs and animated GIF previews
 * of mesh sequences, drawn by the library's software renderer. */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "options.h"

#define COMMAND "render"

static void print_usage(FILE *out)
{
    fprintf(out,
            "usage: midframe render [OPTIONS] MESH... (-o OUT | --gif ANIM.gif)\n"
            "\n"
            "Draws meshes (.ply .obj .off; or one directory of them, in natural order) with\n"
            "an orthographic software renderer: z-buffer, vertex colours, Lambert shading,\n"
            "2x2 anti-aliasing. Every frame is framed by the union of all frames' bounding\n"
            "boxes, so frames line up and share one scale.\n"
            "\n"
            "outputs:\n"
            "  -o, --output FILE.png   a contact sheet: frames left to right in rows, each with\n"
            "                          a caption (frame number; input or mid, in two colours)\n"
            "  -o, --output DIR/       one PNG a frame, DIR/frame_000000.png ... (for video);\n"
            "                          taken when OUT ends in '/' or is a directory; no captions;\n"
            "                          an earlier render's frame_NNNNNN.png there are removed first\n"
            "      --gif FILE.gif      an animated, looping GIF at --fps\n"
            "      --compare INPUT     with --gif: the original sequence, shown on the right,\n"
            "                          each original repeated to the output rate (with A\n"
            "                          originals for B frames, frame k shows original\n"
            "                          floor(k*A/B)); repeat for several files, or give one\n"
            "                          directory\n"
            "\n"
            "options:\n"
            "      --view V            front (camera on +Z), side (from +X, the subject's\n"
            "                          left), back, top (from +Y), three-quarter (default front)\n"
            "      --size WxH          pixels of one frame (default 256x256); N means NxN\n"
            "      --columns N         frames per sheet row (default: the frame count, at most 8)\n"
            "      --color MODE        mesh: the files' vertex colours, grey without them;\n"
            "                          segments: one hue per segment label (default mesh)\n"
            "      --labels FILE       segment labels (one 0..9 a line, one line a vertex) for\n"
            "                          --color segments; once: for every frame with that many\n"
            "                          vertices (others drawn grey); once per mesh: in order\n"
            "      --skeleton FILE     draw joints and bones from a motion file\n"
            "                          (midframe-motion/1 or midframe-joints/1: its frame at the\n"
            "                          time frame number / --fps, if any) or a rig file (the\n"
            "                          same rig on every frame)\n"
            "      --caption-kinds LIST  input/mid per frame, e.g. input,mid,mid (repeated\n"
            "                          over the frames when shorter; 'none' for neither)\n"
            "      --input-every K     frame numbers divisible by K are inputs, others mid\n"
            "      --no-captions       no caption strip under the frames\n"
            "      --background RRGGBB background colour in hex (default ffffff)\n"
            "      --margin PX         free pixels around the framed box (default 6%% of the\n"
            "                          smaller side; 0 for none)\n"
            "      --supersample N     samples per pixel side, 1..4 (default 2)\n"
            "      --fps F             frame rate of the meshes: the GIF's speed and the times\n"
            "                          for --skeleton; 0 < F <= 100 (default 24)\n"
            "  -q, --quiet             print errors only\n"
            "  -v, --verbose           more messages on stderr\n"
            "  -h, --help              show this help and exit\n"
            "\n"
            "Frame numbers (captions, --input-every, --skeleton) are the last number in each\n"
            "file name (frame_012.ply is 12) when every name has a different one, otherwise\n"
            "the position in the list from 0.\n"
            "\n"
            "exit codes: 0 ok, 1 usage, 2 bad input, 3 output failure, 4 internal error\n");
}

/* Everything the command line asked for. */
typedef struct render_request {
    mf_render_options options;
    const char *output;
    const char *gif;
    const char *skeleton;
    const char *caption_kinds;
    int input_every;
    char **labels;
    int label_count;
    char **compare;
    int compare_count;
} render_request;

/* A loaded frame and what it shows. */
typedef struct loaded_frames {
    char **paths;
    size_t count;
    mf_mesh **meshes;
    int32_t *numbers;
    mf_render_frame *frames;
} loaded_frames;

static int parse_size(const char *text, int32_t *width, int32_t *height)
{
    int w = 0, h = 0;
    char tail = 0;
    int fields = sscanf(text, "%dx%d%c", &w, &h, &tail);
    if (fields == 1 && strchr(text, 'x') == NULL)
        h = w;
    else if (fields != 2)
        w = 0;
    if (w < 1 || h < 1 || w > 8192 || h > 8192)
        return cli_usage_error(COMMAND, "--size expects WxH (1..8192 each) or N, not '%s'", text);
    *width = w;
    *height = h;
    return 0;
}

static int parse_background(const char *text, uint8_t rgb[3])
{
    const char *hex = text[0] == '#' ? text + 1 : text;
    int ok = strlen(hex) == 6;
    for (int i = 0; ok && i < 6; i++)
        ok = isxdigit((unsigned char)hex[i]) != 0;
    if (!ok)
        return cli_usage_error(COMMAND, "--background expects a hex colour RRGGBB, not '%s'", text);
    unsigned long value = strtoul(hex, NULL, 16);
    rgb[0] = (uint8_t)(value >> 16);
    rgb[1] = (uint8_t)(value >> 8);
    rgb[2] = (uint8_t)value;
    return 0;
}

static int append_arg(char ***list, int *count, char *arg)
{
    char **grown = realloc(*list, (size_t)(*count + 1) * sizeof **list);
    if (!grown) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    grown[(*count)++] = arg;
    *list = grown;
    return 0;
}

static int parse_view(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)option;
    int value = mf_render_view_from_name(text);
    if (value < 0)
        return cli_usage_error(command, "--view expects front, side, back, top or three-quarter, not '%s'", text);
    *(mf_render_view *)field = (mf_render_view)value;
    return 0;
}

static int parse_size_option(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option;
    mf_render_options *o = field;
    return parse_size(text, &o->width, &o->height);
}

static int parse_background_option(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option;
    mf_render_options *o = field;
    return parse_background(text, o->background);
}

static int parse_label_file(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option;
    render_request *req = field;
    return append_arg(&req->labels, &req->label_count, (char *)text);
}

static int parse_compare(const char *command, const cli_option *option, const char *text, void *field)
{
    (void)command, (void)option;
    render_request *req = field;
    return append_arg(&req->compare, &req->compare_count, (char *)text);
}

static const cli_choice render_color_names[] = {
    {"mesh", MF_RENDER_COLOR_MESH}, {"segments", MF_RENDER_COLOR_SEGMENTS}, {NULL, 0}};

#define REQ(field) CLI_TARGET_COMMAND, offsetof(render_request, field)
#define RENDER(field) CLI_TARGET_COMMAND, offsetof(render_request, options.field)

/* The help is print_usage's (two meanings of -o); the table parses. */
static const cli_option render_options[] = {
    {"output", 'o', "OUT", CLI_STRING, REQ(output), 0, 0, NULL, NULL, NULL, NULL},
    {"view", 0, "V", CLI_CUSTOM, RENDER(view), 0, 0, NULL, NULL, parse_view, NULL},
    {"size", 0, "WxH", CLI_CUSTOM, REQ(options), 0, 0, NULL, NULL, parse_size_option, NULL},
    {"columns", 0, "N", CLI_INT, RENDER(columns), 1, 4096, NULL, NULL, NULL, NULL},
    {"color", 0, "MODE", CLI_CHOICE, RENDER(color), 0, 0, render_color_names, NULL, NULL, NULL},
    {"labels", 0, "FILE", CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, parse_label_file, NULL},
    {"skeleton", 0, "FILE", CLI_STRING, REQ(skeleton), 0, 0, NULL, NULL, NULL, NULL},
    {"caption-kinds", 0, "LIST", CLI_STRING, REQ(caption_kinds), 0, 0, NULL, NULL, NULL, NULL},
    {"input-every", 0, "K", CLI_INT, REQ(input_every), 1, INT_MAX, NULL, NULL, NULL, NULL},
    {"no-captions", 0, NULL, CLI_FLAG, RENDER(no_captions), 0, 0, NULL, NULL, NULL, NULL},
    {"background", 0, "RRGGBB", CLI_CUSTOM, REQ(options), 0, 0, NULL, NULL, parse_background_option, NULL},
    {"margin", 0, "PX", CLI_INT, RENDER(margin), 0, 4096, NULL, NULL, NULL, NULL},
    {"supersample", 0, "N", CLI_INT, RENDER(supersample), 1, 4, NULL, NULL, NULL, NULL},
    {"fps", 0, "F", CLI_DOUBLE, RENDER(fps), 1e-3, 100, NULL, NULL, NULL, NULL},
    {"gif", 0, "FILE", CLI_STRING, REQ(gif), 0, 0, NULL, NULL, NULL, NULL},
    {"compare", 0, "INPUT", CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, parse_compare, NULL},
    {"quiet", 'q', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_quiet, NULL},
    {"verbose", 'v', NULL, CLI_CUSTOM, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, cli_parse_verbose, NULL},
    {"help", 'h', NULL, CLI_FLAG, CLI_TARGET_COMMAND, 0, 0, 0, NULL, NULL, NULL, NULL},
    CLI_OPTION_END,
};

/* Parses the options; *out_first is the index of the first mesh argument,
 * *out_done set when --help was printed. */
static int parse_options(int argc, char **argv, render_request *req, int *out_first, int *out_done)
{
    static const cli_option *const tables[] = {render_options, NULL};
    cli_targets targets = {{NULL, NULL, NULL, NULL, req}};
    cli_parsed parsed;
    int code = cli_parse_options(COMMAND, argc, argv, tables, NULL, &targets, print_usage, &parsed);
    *out_done = parsed.help;
    if (code || parsed.help)
        return code;
    const mf_render_options *o = &req->options;
    if (parsed.first_operand >= argc)
        return cli_usage_error(COMMAND, "no input mesh");
    if (!req->output && !req->gif)
        return cli_usage_error(COMMAND, "nothing to write: give -o FILE.png, -o DIR/ or --gif FILE.gif");
    if (req->compare_count && !req->gif)
        return cli_usage_error(COMMAND, "--compare goes with --gif");
    if (req->caption_kinds && req->input_every)
        return cli_usage_error(COMMAND, "give --caption-kinds or --input-every, not both");
    if (o->color == MF_RENDER_COLOR_SEGMENTS && req->label_count == 0)
        return cli_usage_error(COMMAND, "--color segments needs --labels");
    if (o->color != MF_RENDER_COLOR_SEGMENTS && req->label_count)
        return cli_usage_error(COMMAND, "--labels goes with --color segments");
    *out_first = parsed.first_operand;
    return CLI_EXIT_OK;
}

/* The frame rate of the meshes: --fps, or the library's default. */
static double frames_per_second(const mf_render_options *options)
{
    return options->fps > 0 ? options->fps : 24.0;
}

static int is_directory(const char *path)
{
    struct stat info;
    return stat(path, &info) == 0 && S_ISDIR(info.st_mode);
}

static int output_is_directory(const char *output)
{
    size_t length = strlen(output);
    return (length > 0 && output[length - 1] == '/') || is_directory(output);
}

/* Refuses to write over one of the inputs. */
static int check_not_an_input(const char *output, char **paths, size_t count)
{
    struct stat out;
    if (!output || stat(output, &out) != 0)
        return 0;
    for (size_t i = 0; i < count; i++) {
        struct stat in;
        if (stat(paths[i], &in) == 0 && in.st_dev == out.st_dev && in.st_ino == out.st_ino) {
            cli_error("%s: is also an input; not overwriting it", output);
            return CLI_EXIT_USAGE;
        }
    }
    return 0;
}

/* The last run of digits in a path's file name, or -1. */
static long number_in_name(const char *path)
{
    const char *name = strrchr(path, '/');
    name = name ? name + 1 : path;
    long number = -1;
    for (const char *p = name; *p; p++) {
        if (!isdigit((unsigned char)*p) || (p > name && isdigit((unsigned char)p[-1])))
            continue;
        errno = 0;
        long value = strtol(p, NULL, 10);
        number = errno || value > INT32_MAX ? -1 : value;
    }
    return number;
}

static void assign_frame_numbers(char **paths, size_t count, int32_t *numbers)
{
    int from_names = 1;
    for (size_t i = 0; i < count && from_names; i++) {
        long n = number_in_name(paths[i]);
        from_names = n >= 0;
        numbers[i] = (int32_t)n;
        for (size_t j = 0; j < i && from_names; j++)
            from_names = numbers[j] != numbers[i];
    }
    if (!from_names)
        for (size_t i = 0; i < count; i++)
            numbers[i] = (int32_t)i;
}

static void free_frames(loaded_frames *set)
{
    if (set->meshes)
        for (size_t i = 0; i < set->count; i++)
            mf_mesh_free(set->meshes[i]);
    free(set->meshes);
    free(set->numbers);
    free(set->frames);
    cli_free_paths(set->paths, set->count);
    memset(set, 0, sizeof *set);
}

/* Collects the inputs and numbers them; meshes are read only with read_meshes. */
static int collect_frames(int count, char **args, int read_meshes, loaded_frames *set)
{
    memset(set, 0, sizeof *set);
    int code = cli_collect_inputs(count, args, &set->paths, &set->count);
    if (code != CLI_EXIT_OK)
        return code;
    set->meshes = calloc(set->count, sizeof *set->meshes);
    set->numbers = calloc(set->count, sizeof *set->numbers);
    set->frames = calloc(set->count, sizeof *set->frames);
    if (!set->meshes || !set->numbers || !set->frames) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    assign_frame_numbers(set->paths, set->count, set->numbers);
    for (size_t i = 0; i < set->count; i++)
        set->frames[i].number = set->numbers[i];
    if (!read_meshes)
        return CLI_EXIT_OK;
    cli_progress progress;
    cli_progress_begin(&progress, "reading");
    for (size_t i = 0; i < set->count; i++) {
        mf_error err = {0};
        if (mf_mesh_read(set->paths[i], &set->meshes[i], NULL, &err) != MF_OK) {
            cli_progress_end(&progress);
            return cli_fail_input(&err);
        }
        set->frames[i].mesh = set->meshes[i];
        cli_progress_update(&progress, i + 1, set->count);
    }
    cli_progress_end(&progress);
    return CLI_EXIT_OK;
}

/* Per-frame input/mid marks from --caption-kinds or --input-every. */
static int assign_kinds(const render_request *req, loaded_frames *set)
{
    if (req->input_every) {
        for (size_t i = 0; i < set->count; i++)
            set->frames[i].kind = set->numbers[i] % req->input_every == 0 ? MF_FRAME_KIND_INPUT : MF_FRAME_KIND_MID;
        return 0;
    }
    if (!req->caption_kinds)
        return 0;
    mf_frame_kind kinds[256];
    size_t kind_count = 0;
    const char *p = req->caption_kinds;
    while (*p) {
        size_t length = strcspn(p, ",");
        if (kind_count == sizeof kinds / sizeof kinds[0])
            return cli_usage_error(COMMAND, "--caption-kinds: more than %zu entries", kind_count);
        if (length == 5 && strncmp(p, "input", 5) == 0)
            kinds[kind_count++] = MF_FRAME_KIND_INPUT;
        else if (length == 3 && strncmp(p, "mid", 3) == 0)
            kinds[kind_count++] = MF_FRAME_KIND_MID;
        else if (length == 4 && strncmp(p, "none", 4) == 0)
            kinds[kind_count++] = MF_FRAME_KIND_NONE;
        else
            return cli_usage_error(COMMAND, "--caption-kinds: '%.*s' is not input, mid or none", (int)length, p);
        p += length;
        if (*p == ',')
            p++;
    }
    if (kind_count == 0)
        return cli_usage_error(COMMAND, "--caption-kinds is empty");
    for (size_t i = 0; i < set->count; i++)
        set->frames[i].kind = kinds[i % kind_count];
    return 0;
}

/* Labels read from --labels files; frames point into them. */
typedef struct label_files {
    uint8_t **labels;
    size_t *counts;
    int file_count;
    uint8_t *unlabelled[2]; /* grey, for the frames (of the meshes, of --compare) no file fits */
} label_files;

static void free_labels(label_files *files)
{
    for (int i = 0; i < files->file_count; i++)
        free(files->labels ? files->labels[i] : NULL);
    free(files->labels);
    free(files->counts);
    free(files->unlabelled[0]);
    free(files->unlabelled[1]);
    memset(files, 0, sizeof *files);
}

static int read_labels(const render_request *req, label_files *files)
{
    memset(files, 0, sizeof *files);
    if (req->options.color != MF_RENDER_COLOR_SEGMENTS)
        return 0;
    files->labels = calloc((size_t)req->label_count, sizeof *files->labels);
    files->counts = calloc((size_t)req->label_count, sizeof *files->counts);
    if (!files->labels || !files->counts) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (int i = 0; i < req->label_count; i++) {
        mf_error err = {0};
        if (mf_labels_read(req->labels[i], &files->labels[i], &files->counts[i], &err) != MF_OK)
            return cli_fail_input(&err);
        files->file_count = i + 1;
    }
    return 0;
}

/* Points each frame at its labels: one file serves every mesh with that many
 * vertices; one file a mesh goes in order (the --compare frames, which have
 * no files of their own, are then drawn grey). slot: 0 meshes, 1 --compare. */
static int attach_labels(const render_request *req, label_files *files, loaded_frames *set, int slot)
{
    if (req->options.color != MF_RENDER_COLOR_SEGMENTS || set->count == 0)
        return 0;
    int per_mesh = req->label_count > 1;
    if (per_mesh && slot == 0 && (size_t)req->label_count != set->count)
        return cli_usage_error(COMMAND, "%d --labels files for %zu meshes: give one, or one per mesh",
                               req->label_count, set->count);
    size_t unmatched = 0;
    uint32_t largest = 1;
    for (size_t i = 0; i < set->count; i++) {
        uint32_t vertices = set->meshes[i]->vertex_count;
        if (per_mesh && slot == 0) {
            if (files->counts[i] != vertices) {
                cli_error("%s: %zu labels for the %u vertices of %s", req->labels[i], files->counts[i], vertices,
                          set->paths[i]);
                return CLI_EXIT_INPUT;
            }
            set->frames[i].labels = files->labels[i];
        } else if (!per_mesh && files->counts[0] == vertices) {
            set->frames[i].labels = files->labels[0];
        } else {
            unmatched++;
            if (vertices > largest)
                largest = vertices;
        }
    }
    if (!unmatched)
        return 0;
    if (per_mesh)
        cli_warning("the --compare frames have no labels of their own and are drawn grey");
    else
        cli_warning("%s has %zu labels; %zu of %zu %s have another vertex count and are drawn grey",
                    req->labels[0], files->counts[0], unmatched, set->count, slot ? "--compare meshes" : "meshes");
    files->unlabelled[slot] = malloc(largest);
    if (!files->unlabelled[slot]) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    memset(files->unlabelled[slot], 0xFF, largest);
    for (size_t i = 0; i < set->count; i++)
        if (!set->frames[i].labels)
            set->frames[i].labels = files->unlabelled[slot];
    return 0;
}

/* Skeletons: one rig for every frame, or a motion's frames by frame number. */
typedef struct skeleton_source {
    mf_rig rig;
    int is_rig;
    mf_motion *motion;
} skeleton_source;

static int file_mentions(const char *path, const char *needle)
{
    /* Non-blocking open and a type check: a named pipe is not waited on. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat info;
    if (fd < 0)
        return 0;
    FILE *file = fstat(fd, &info) == 0 && S_ISREG(info.st_mode) ? fdopen(fd, "rb") : NULL;
    if (!file) {
        close(fd);
        return 0;
    }
    char buffer[4097];
    size_t got = fread(buffer, 1, sizeof buffer - 1, file);
    fclose(file);
    buffer[got] = '\0';
    return strstr(buffer, needle) != NULL;
}

static int load_skeleton(const char *path, skeleton_source *source)
{
    memset(source, 0, sizeof *source);
    if (!path)
        return 0;
    mf_error err = {0};
    if (file_mentions(path, "\"midframe-rig/")) {
        source->is_rig = 1;
        if (mf_rig_read(path, &source->rig, &err) != MF_OK)
            return cli_fail_input(&err);
        return 0;
    }
    if (mf_motion_read(path, &source->motion, &err) != MF_OK)
        return cli_fail_input(&err);
    return 0;
}

/* The pose for a frame: a rig's for every frame; a motion's frame nearest in
 * time to number / fps, when it is less than half a frame away. */
static const mf_rig *skeleton_for(const skeleton_source *source, int32_t number, double fps)
{
    if (source->is_rig)
        return &source->rig;
    if (!source->motion)
        return NULL;
    const mf_rig *best = NULL;
    double best_gap = 0.5 / fps, time = number / fps;
    for (size_t i = 0; i < source->motion->frame_count; i++) {
        double gap = fabs(source->motion->frames[i].time - time);
        if (gap < best_gap) {
            best_gap = gap;
            best = &source->motion->frames[i].posed;
        }
    }
    return best;
}

static void assign_skeletons(const char *path, const skeleton_source *source, double fps, loaded_frames *set)
{
    if ((!source->is_rig && !source->motion) || set->count == 0)
        return;
    size_t missing = 0;
    for (size_t i = 0; i < set->count; i++) {
        set->frames[i].skeleton = skeleton_for(source, set->numbers[i], fps);
        missing += set->frames[i].skeleton == NULL;
    }
    if (missing)
        cli_warning("%s has no pose at the time of %zu of %zu frames (frame number / %g fps); those are drawn "
                    "without a skeleton", path, missing, set->count, fps);
}

/* An earlier render's frame_NNNNNN.png files in dir go before the first new
 * one is written: a shorter set (or one stopped early) would otherwise sit
 * beside the frames of the longer one as if they belonged together. */
static int remove_earlier_frames(const char *dir)
{
    DIR *folder = opendir(dir);
    if (!folder) {
        cli_error("%s: cannot list the folder: %s", dir, strerror(errno));
        return CLI_EXIT_OUTPUT;
    }
    int code = CLI_EXIT_OK;
    struct dirent *entry;
    while (code == CLI_EXIT_OK && (entry = readdir(folder)) != NULL) {
        const char *name = entry->d_name;
        if (strlen(name) != strlen("frame_000000.png") || strncmp(name, "frame_", 6) != 0 ||
            strspn(name + 6, "0123456789") != 6 || strcmp(name + 12, ".png") != 0)
            continue;
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, name);
        if (remove(path) != 0 && errno != ENOENT) {
            cli_error("%s: cannot remove the earlier render's frame: %s", path, strerror(errno));
            code = CLI_EXIT_OUTPUT;
        }
    }
    closedir(folder);
    return code;
}

/* -o DIR/: one frame at a time (two passes over the files: framing, then
 * drawing), so long sequences need not fit in memory. */
static int write_frame_files(const render_request *req, loaded_frames *set, const skeleton_source *skeleton)
{
    const char *dir = req->output;
    if (!is_directory(dir) && mkdir(dir, 0755) != 0) {
        cli_error("%s: cannot create directory: %s", dir, strerror(errno));
        return CLI_EXIT_OUTPUT;
    }
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    cli_progress progress;
    cli_progress_begin(&progress, "framing");
    for (size_t i = 0; i < set->count; i++) {
        mf_error err = {0};
        mf_render_frame frame = set->frames[i];
        mf_mesh *mesh = NULL;
        if (!frame.mesh) {
            if (mf_mesh_read(set->paths[i], &mesh, NULL, &err) != MF_OK) {
                cli_progress_end(&progress);
                return cli_fail_input(&err);
            }
            frame.mesh = mesh;
        }
        frame.skeleton = skeleton_for(skeleton, set->numbers[i], frames_per_second(&req->options));
        mf_render_extend_bounds(&frame, lo, hi);
        mf_mesh_free(mesh);
        cli_progress_update(&progress, i + 1, set->count);
    }
    cli_progress_end(&progress);
    mf_render_camera camera;
    mf_error err = {0};
    if (mf_render_fit_camera(lo, hi, &req->options, &camera, &err) != MF_OK)
        return cli_fail_input(&err);
    cli_log(2, "framing [%g, %g, %g] .. [%g, %g, %g]: %.4g pixels a unit", lo[0], lo[1], lo[2], hi[0], hi[1],
            hi[2], camera.pixels_per_unit);
    int code = remove_earlier_frames(dir);
    if (code != CLI_EXIT_OK)
        return code;
    size_t length = strlen(dir) + 32;
    char *path = malloc(length);
    if (!path) {
        cli_error("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    cli_progress_begin(&progress, "rendering");
    for (size_t i = 0; i < set->count && code == CLI_EXIT_OK; i++) {
        mf_render_frame frame = set->frames[i];
        mf_mesh *mesh = NULL;
        mf_image *image = NULL;
        if (!frame.mesh) {
            if (mf_mesh_read(set->paths[i], &mesh, NULL, &err) != MF_OK) {
                code = cli_fail_input(&err);
                break;
            }
            frame.mesh = mesh;
        }
        if (mf_render_image(&frame, &camera, &req->options, &image, &err) != MF_OK) {
            code = cli_fail_input(&err);
        } else {
            const char *separator = dir[strlen(dir) - 1] == '/' ? "" : "/";
            snprintf(path, length, "%s%sframe_%06zu.png", dir, separator, i);
            if (mf_image_write_png(path, image, &err) != MF_OK)
                code = cli_fail_output(&err);
        }
        mf_image_free(image);
        mf_mesh_free(mesh);
        cli_progress_update(&progress, i + 1, set->count);
    }
    cli_progress_end(&progress);
    free(path);
    if (code == CLI_EXIT_OK)
        cli_log(1, "wrote %zu frames of %dx%d pixels to %s", set->count, (int)camera.width, (int)camera.height,
                dir);
    return code;
}

static int ends_with_png(const char *path)
{
    size_t length = strlen(path);
    return length >= 4 && strcasecmp(path + length - 4, ".png") == 0;
}

static int write_sheet(const render_request *req, const loaded_frames *set)
{
    if (!ends_with_png(req->output))
        cli_warning("%s: writing one PNG contact sheet there (end it with '/' for one PNG a frame)", req->output);
    mf_image *sheet = NULL;
    mf_error err = {0};
    if (mf_render_sheet(set->frames, set->count, &req->options, &sheet, &err) != MF_OK)
        return err.status == MF_ERROR_LIMIT || err.status == MF_ERROR_INVALID ? cli_fail_input(&err)
                                                                               : cli_fail_output(&err);
    int code = CLI_EXIT_OK;
    if (mf_image_write_png(req->output, sheet, &err) != MF_OK)
        code = cli_fail_output(&err);
    else
        cli_log(1, "wrote %s: %zu frames, %dx%d pixels", req->output, set->count, (int)sheet->width,
                (int)sheet->height);
    mf_image_free(sheet);
    return code;
}

static int write_gif(const render_request *req, const loaded_frames *set, const loaded_frames *originals)
{
    mf_error err = {0};
    if (mf_render_write_gif(req->gif, set->frames, set->count, originals->frames, originals->count, &req->options,
                            &err) != MF_OK)
        return err.status == MF_ERROR_IO ? cli_fail_output(&err) : cli_fail_input(&err);
    cli_log(1, "wrote %s: %zu frames at %g fps%s", req->gif, set->count, frames_per_second(&req->options),
            originals->count ? ", originals on the right" : "");
    return CLI_EXIT_OK;
}

int cmd_render(int argc, char **argv); /* called from main.c */

int cmd_render(int argc, char **argv)
{
    render_request req;
    memset(&req, 0, sizeof req);
    mf_render_options_default(&req.options);
    loaded_frames set = {0}, originals = {0};
    label_files labels = {0};
    skeleton_source skeleton = {0};
    char **caption_storage = NULL;
    int first = 0, done = 0;
    int code = parse_options(argc, argv, &req, &first, &done);
    if (code != CLI_EXIT_OK || done)
        goto cleanup;
    int to_directory = req.output && output_is_directory(req.output);
    /* Only -o DIR/ can stream; a sheet, a GIF and segment labels need every mesh. */
    int read_all = !to_directory || req.gif || req.options.color == MF_RENDER_COLOR_SEGMENTS;
    if ((code = collect_frames(argc - first, argv + first, read_all, &set)) != CLI_EXIT_OK)
        goto cleanup;
    if ((code = check_not_an_input(to_directory ? NULL : req.output, set.paths, set.count)) != 0 ||
        (code = check_not_an_input(req.gif, set.paths, set.count)) != 0)
        goto cleanup;
    if (req.compare_count) {
        if ((code = collect_frames(req.compare_count, req.compare, 1, &originals)) != CLI_EXIT_OK ||
            (code = check_not_an_input(req.gif, originals.paths, originals.count)) != 0)
            goto cleanup;
        caption_storage = calloc(originals.count, sizeof *caption_storage);
        if (!caption_storage) {
            cli_error("out of memory");
            code = CLI_EXIT_INTERNAL;
            goto cleanup;
        }
        for (size_t i = 0; i < originals.count; i++) {
            caption_storage[i] = malloc(48);
            if (!caption_storage[i]) {
                cli_error("out of memory");
                code = CLI_EXIT_INTERNAL;
                goto cleanup;
            }
            snprintf(caption_storage[i], 48, "original %d", (int)originals.numbers[i]);
            originals.frames[i].caption = caption_storage[i];
            originals.frames[i].kind = MF_FRAME_KIND_INPUT;
        }
    }
    if ((code = assign_kinds(&req, &set)) != 0 || (code = read_labels(&req, &labels)) != 0 ||
        (code = attach_labels(&req, &labels, &set, 0)) != 0 || (code = attach_labels(&req, &labels, &originals, 1)) != 0 ||
        (code = load_skeleton(req.skeleton, &skeleton)) != 0)
        goto cleanup;
    assign_skeletons(req.skeleton, &skeleton, frames_per_second(&req.options), &set);
    assign_skeletons(req.skeleton, &skeleton, frames_per_second(&req.options), &originals);
    if (req.output && to_directory)
        code = write_frame_files(&req, &set, &skeleton);
    else if (req.output)
        code = write_sheet(&req, &set);
    if (code == CLI_EXIT_OK && req.gif)
        code = write_gif(&req, &set, &originals);
cleanup:
    if (caption_storage)
        for (size_t i = 0; i < originals.count; i++)
            free(caption_storage[i]);
    free(caption_storage);
    mf_motion_free(skeleton.motion);
    free_labels(&labels);
    free_frames(&set);
    free_frames(&originals);
    free(req.labels);
    free(req.compare);
    return code;
}

/* The streaming driver of `midframe run`: the whole method of Xu, Yamasaki
 * and Aizawa, "Frame Rate Up-conversion in Time-Varying Mesh by Motion
 * Information", frame after frame:
 *   read -> voxelize (parity count) -> distance field -> track (section 3)
 *   -> bind + interpolate (section 4; plus the non-rigid endpoint refinement and
 *   colour matching of refine.c, beyond the paper) -> write.
 * A first pass reads only the frames' bounds to fit one lattice of voxels
 * (grid.c); each frame is voxelized in its own window of it. The loop then holds the previous frame (mesh, pose, vertex binding) and the
 * current one, never the sequence, so memory stays bounded however long
 * the sequence is; the tracked motion (about 1 kB a frame) is kept for
 * motion.json. Progress goes to a callback: the library never prints. */
#include <assert.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "base/internal.h"
#include "base/mathx.h"

#define MOTION_FILE_NAME "motion.json"

static const char *const stage_names[MF_STAGE_COUNT] = {
    "read", "voxelize", "distance", "track", "bind", "refine", "interpolate", "write",
};

const char *mf_sequence_stage_name(mf_sequence_stage stage)
{
    assert(stage >= 0 && stage < MF_STAGE_COUNT);
    return stage_names[stage];
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static const char *format_extension(mf_mesh_format format)
{
    switch (format) {
    case MF_MESH_FORMAT_OBJ: return "obj";
    case MF_MESH_FORMAT_OFF: return "off";
    default: return "ply";
    }
}

int mf_sequence_frame_name(uint64_t index, mf_mesh_format format, char *out, size_t size)
{
    return snprintf(out, size, "frame_%06llu.%s", (unsigned long long)index, format_extension(format));
}

/* ------------------------------------------------------ the output folder */

/* Is name one of ours: "motion.json" or frame_<digits>.<ply|obj|off>? */
static int is_output_name(const char *name, uint64_t *out_index)
{
    *out_index = UINT64_MAX;
    if (strcmp(name, MOTION_FILE_NAME) == 0)
        return 1;
    if (strncmp(name, "frame_", 6) != 0)
        return 0;
    const char *p = name + 6;
    uint64_t index = 0;
    int digits = 0;
    while (*p >= '0' && *p <= '9' && digits < 18) {
        index = index * 10 + (uint64_t)(*p - '0');
        p++;
        digits++;
    }
    if (digits == 0 || *p != '.')
        return 0;
    p++;
    if (strcmp(p, "ply") && strcmp(p, "obj") && strcmp(p, "off"))
        return 0;
    *out_index = index;
    return 1;
}

/* The folder a path lies in, by device and inode. */
static int stat_parent(const char *path, struct stat *out)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        return stat(".", out);
    if (slash == path)
        return stat("/", out);
    size_t length = (size_t)(slash - path);
    char *dir = malloc(length + 1);
    if (!dir)
        return -1;
    memcpy(dir, path, length);
    dir[length] = '\0';
    int result = stat(dir, out);
    free(dir);
    return result;
}

mf_status mf_sequence_check_output(const char *output_dir, const char *const *inputs, size_t input_count,
                                   int force, mf_error *err)
{
    assert(output_dir && (inputs || input_count == 0));
    struct stat out_info;
    if (stat(output_dir, &out_info) != 0) {
        if (errno == ENOENT)
            return MF_OK;
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot examine the output folder: %s", output_dir,
                             strerror(errno));
    }
    if (!S_ISDIR(out_info.st_mode))
        return mf__error_set(err, MF_ERROR_INVALID, "%s: the output exists and is not a folder", output_dir);
    for (size_t i = 0; i < input_count; i++) {
        struct stat parent;
        if (stat_parent(inputs[i], &parent) == 0 && parent.st_dev == out_info.st_dev &&
            parent.st_ino == out_info.st_ino)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: the output folder holds the input %s; choose another folder", output_dir,
                                 inputs[i]);
    }
    if (force)
        return MF_OK;
    DIR *dir = opendir(output_dir);
    if (!dir)
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot list the output folder: %s", output_dir,
                             strerror(errno));
    mf_status status = MF_OK;
    struct dirent *entry;
    while ((entry = readdir(dir)) != NULL) {
        uint64_t index;
        if (is_output_name(entry->d_name, &index)) {
            status = mf__error_set(err, MF_ERROR_IO,
                                   "%s: already holds %s from an earlier run (--force overwrites)", output_dir,
                                   entry->d_name);
            break;
        }
    }
    closedir(dir);
    return status;
}

/* After a forced run: frames of an earlier, longer run or in another
 * format would mix with this run's, so they go. */
static void remove_stale_frames(const char *output_dir, uint64_t output_count, mf_mesh_format format)
{
    DIR *dir = opendir(output_dir);
    if (!dir)
        return;
    const char *keep_extension = format_extension(format);
    struct dirent *entry;
    while ((entry = readdir(dir)) != NULL) {
        uint64_t index;
        if (!is_output_name(entry->d_name, &index) || index == UINT64_MAX)
            continue;
        const char *extension = strrchr(entry->d_name, '.') + 1;
        if (index < output_count && strcmp(extension, keep_extension) == 0)
            continue;
        size_t length = strlen(output_dir) + strlen(entry->d_name) + 2;
        char *path = malloc(length);
        if (!path)
            break;
        snprintf(path, length, "%s/%s", output_dir, entry->d_name);
        remove(path);
        free(path);
    }
    closedir(dir);
}

static mf_status make_output_dir(const char *output_dir, mf_error *err)
{
    if (mkdir(output_dir, 0755) == 0 || errno == EEXIST)
        return MF_OK;
    return mf__error_set(err, MF_ERROR_IO, "%s: cannot create the output folder: %s", output_dir,
                         strerror(errno));
}

/* A forced run's first write: an earlier run's motion.json would claim a
 * complete run over frames that this run is replacing. */
static mf_status remove_earlier_motion(const char *motion_path, mf_error *err)
{
    if (remove(motion_path) == 0 || errno == ENOENT)
        return MF_OK;
    return mf__error_set(err, MF_ERROR_IO, "%s: cannot remove the earlier run's motion file: %s", motion_path,
                         strerror(errno));
}

/* ------------------------------------------------------------ the run */

/* Everything one run holds; released in one place. */
typedef struct run_state {
    const char *const *inputs;
    size_t input_count;
    const mf_rig *rest;
    const uint8_t *labels;
    size_t label_count;
    const char *output_dir;
    mf_sequence_options options;
    double blend_width;        /* mesh units */
    uint64_t output_count;
    uint64_t next_output;      /* the next output frame to write */
    char *path_buffer;
    size_t path_size;

    mf_sequence_grid grid;     /* the lattice; frame i is voxelized in its own window */
    mf_reference_body *body;
    mf_tracker *tracker;
    mf_motion *motion;

    /* The pair waiting for its mid-frames is (previous, current); they are
     * written once the input after it is tracked (incoming), whose pose the
     * smooth timing needs. */
    mf_mesh *previous;         /* the pair's t1, bound to the reference */
    mf_binding *previous_binding;
    mf_mesh *current;          /* the pair's t2, or NULL before the second input */
    mf_mesh *incoming;         /* the input just read and tracked */
    const mf_pose *pose_before; /* the pending pair's neighbouring poses, or NULL (none) */
    const mf_pose *pose_after;
    mf_mesh *midframe;         /* scratch: the previous frame's triangles and colours */
    double *posed_points;      /* scratch: the reference deformed to one frame */
    mf_refinement *refinement; /* the current pair's endpoint correction and colours, or NULL */
    double endpoint_before, endpoint_after; /* the current pair's, NaN unless measured */
    double endpoint_sum_before, endpoint_sum_after;
    size_t endpoint_pairs;

    size_t inputs_done;        /* input frames tracked and reported */
    mf_sequence_summary summary;
    double stage_ms[MF_STAGE_COUNT]; /* this input frame */
} run_state;

static void run_release(run_state *run)
{
    mf_reference_free(run->body);
    mf_tracker_free(run->tracker);
    mf_motion_free(run->motion);
    mf_mesh_free(run->previous);
    mf_binding_free(run->previous_binding);
    mf_mesh_free(run->current);
    mf_mesh_free(run->incoming);
    mf_mesh_free(run->midframe);
    mf_refinement_free(run->refinement);
    free(run->posed_points);
    free(run->path_buffer);
}

/* Puts "path: " before a message that does not name the file yet. */
static mf_status blame_file(mf_status status, const char *path, mf_error *err)
{
    if (status == MF_OK || !err || strstr(err->message, path))
        return status;
    char message[MF_ERROR_MESSAGE_SIZE];
    snprintf(message, sizeof message, "%s", err->message);
    return mf__error_set(err, status, "%s: %s", path, message);
}

void mf_sequence_options_default(mf_sequence_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    mf_grid_options_default(&out_options->grid);
    mf_voxelize_options_default(&out_options->voxelize);
    out_options->metric = MF_DISTANCE_L1;
    mf_track_options_default(&out_options->track);
    mf_rate_from_factor(3, &out_options->rate);
    out_options->fps_in = 8.0;
    mf_interpolate_options_default(&out_options->interpolate);
    out_options->blend_voxels = 1.5;
    out_options->refine_mode = MF_REFINE_ON;
    mf_refine_options_default(&out_options->refine_options);
    out_options->color = MF_COLOR_BLEND;
    out_options->format = MF_MESH_FORMAT_PLY;
}

void mf_sequence_options_paper(mf_sequence_options *options)
{
    mf_track_options_paper(&options->track);
    options->interpolate.mode = MF_INTERP_LINEAR;
    options->interpolate.timing = MF_INTERP_TIMING_CONSTANT;
    options->blend_voxels = 0;
    options->refine_mode = MF_REFINE_OFF;
    options->color = MF_COLOR_KEEP;
}

/* The caller's options (the defaults for NULL), checked where the stages
 * below do not check them. */
static mf_status resolve_options(const mf_sequence_options *given, mf_sequence_options *out, mf_error *err)
{
    if (given)
        *out = *given;
    else
        mf_sequence_options_default(out);
    if (out->format == MF_MESH_FORMAT_AUTO)
        out->format = MF_MESH_FORMAT_PLY;
    if (out->rate.step_num == 0 || out->rate.step_den == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "the output rate %llu/%llu is not a positive ratio",
                             (unsigned long long)out->rate.step_num, (unsigned long long)out->rate.step_den);
    if (!(out->fps_in > 0 && isfinite(out->fps_in)))
        return mf__error_set(err, MF_ERROR_INVALID, "an input frame rate of %g (it must be > 0)", out->fps_in);
    if (!(out->blend_voxels >= 0 && isfinite(out->blend_voxels)))
        return mf__error_set(err, MF_ERROR_INVALID, "blend width must be a number of voxels >= 0");
    return MF_OK;
}

/* The run stops: asked to by the caller. */
static mf_status stop_run(const run_state *run, mf_error *err)
{
    return mf__error_set(err, MF_ERROR_INTERRUPTED, "stopped after %zu of %zu input frames (%llu of %llu output "
                         "frames written)", run->inputs_done, run->input_count,
                         (unsigned long long)run->next_output, (unsigned long long)run->output_count);
}

static mf_status poll_cancel(const run_state *run, mf_error *err)
{
    if (run->options.cancel && run->options.cancel(run->options.cancel_user))
        return stop_run(run, err);
    return MF_OK;
}

/* Pass 1: every frame's bounds, checked to belong together (a frame in
 * other units is named), for the sequence's lattice; the caller's cancel is
 * polled between the frames. */
static int poll_cancel_between_frames(void *user, size_t done, size_t total)
{
    const run_state *run = user;
    if (done == total)
        return 0; /* the bounds are read: the next poll is the first frame's */
    return run->options.cancel && run->options.cancel(run->options.cancel_user);
}

static mf_status fit_grid(run_state *run, mf_error *err)
{
    mf_status status = mf_grid_fit_sequence(run->inputs, run->input_count, &run->options.grid,
                                            poll_cancel_between_frames, run, &run->grid, err);
    return status == MF_ERROR_INTERRUPTED ? stop_run(run, err) : status;
}

static const char *output_path(run_state *run, const char *name)
{
    snprintf(run->path_buffer, run->path_size, "%s/%s", run->output_dir, name);
    return run->path_buffer;
}

static mf_status write_frame(run_state *run, uint64_t index, const mf_mesh *mesh, mf_error *err)
{
    char name[64];
    mf_sequence_frame_name(index, run->options.format, name, sizeof name);
    mf_mesh_write_options write_options = {run->options.format};
    mf_status status = mf_mesh_write(output_path(run, name), mesh, &write_options, err);
    if (status != MF_OK)
        run->summary.failed_writing = 1;
    return status;
}

/* The reference body moved to a frame's pose, in mesh coordinates. */
static void pose_reference(const run_state *run, const mf_pose *pose, double *out_points)
{
    const mf_reference_body *body = run->body;
    double rotation[MF_SEGMENT_COUNT][9], translation[MF_SEGMENT_COUNT][3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_pose_segment_transform(run->rest, pose, s, rotation[s], translation[s]);
    const long long count = (long long)body->point_count;
    /* Threads pay off on large reference bodies only. */
#pragma omp parallel for schedule(static) if (count > 16384)
    for (long long i = 0; i < count; i++) {
        const double voxel[3] = {body->points[3 * i], body->points[3 * i + 1], body->points[3 * i + 2]};
        double world[3], moved[3];
        mf_grid_voxel_to_world(&body->grid, voxel, world);
        int s = body->labels[i];
        mf_mat3_apply(rotation[s], world, moved);
        mf_v3_add(out_points + 3 * i, moved, translation[s]);
    }
}

/* Binds the current frame's vertices to the reference at its pose; it
 * becomes the previous frame of the next pair. */
static mf_status bind_current(run_state *run, const mf_pose *pose, mf_binding **out_binding, mf_error *err)
{
    const mf_reference_body *body = run->body;
    if (!run->posed_points) {
        size_t bytes;
        if (mf__mul_size(body->point_count, 3 * sizeof(double), &bytes) ||
            !(run->posed_points = malloc(bytes + 1)))
            return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for %zu reference points", body->point_count);
    }
    pose_reference(run, pose, run->posed_points);
    mf_binding_options options;
    mf_binding_options_default(&options);
    options.blend_width = run->blend_width;
    return mf_binding_compute(run->current, run->posed_points, body->labels, body->point_count, &options,
                              out_binding, err);
}

/* Writes every output frame that lies in [t(pair_start), t(pair_start + 1)):
 * the input itself at its own time, mid-frames of the pair after it. With
 * no next frame (the last input) only an output exactly on it is written. */
static mf_status write_pair_outputs(run_state *run, size_t pair_start, const mf_pose *pose_a,
                                    const mf_pose *pose_b, mf_error *err)
{
    const mf_mesh *mesh = run->previous;
    while (run->next_output < run->output_count) {
        uint64_t input;
        double fraction;
        int is_input;
        mf_rate_locate(&run->options.rate, run->next_output, &input, &fraction, &is_input);
        if (input != pair_start)
            break;
        mf_status status = poll_cancel(run, err);
        if (status != MF_OK)
            return status;
        if (is_input) {
            double start = now_ms();
            status = write_frame(run, run->next_output, mesh, err);
            run->stage_ms[MF_STAGE_WRITE] += now_ms() - start;
        } else {
            assert(pose_b);
            if (!run->midframe) {
                status = mf_mesh_create(mesh->vertex_count, mesh->triangle_count, mesh->colors != NULL,
                                        &run->midframe, err);
                if (status != MF_OK)
                    return status;
                memcpy(run->midframe->triangles, mesh->triangles,
                       (size_t)mesh->triangle_count * 3 * sizeof(uint32_t));
                if (mesh->colors)
                    memcpy(run->midframe->colors, mesh->colors, (size_t)mesh->vertex_count * 3);
            }
            double start = now_ms();
            const mf_refinement *refinement = run->refinement;
            mf_interpolate_positions_refined(mesh, run->previous_binding, run->rest, run->pose_before, pose_a, pose_b,
                                             run->pose_after, fraction, &run->options.interpolate,
                                             refinement ? refinement->displacements : NULL,
                                             run->midframe->positions);
            if (refinement && refinement->target_colors && run->midframe->colors)
                mf_refine_blend_colors(mesh, refinement, fraction, run->midframe->colors);
            double written = now_ms();
            run->stage_ms[MF_STAGE_INTERPOLATE] += written - start;
            status = write_frame(run, run->next_output, run->midframe, err);
            run->stage_ms[MF_STAGE_WRITE] += now_ms() - written;
        }
        if (status != MF_OK)
            return status;
        run->next_output++;
        run->summary.output_count = run->next_output;
    }
    mf_mesh_free(run->midframe);
    run->midframe = NULL;
    return MF_OK;
}

/* Does the pair starting at input pair_start get a mid-frame? */
static int pair_has_midframes(const run_state *run, size_t pair_start)
{
    for (uint64_t k = run->next_output; k < run->output_count; k++) {
        uint64_t input;
        int is_input;
        mf_rate_locate(&run->options.rate, k, &input, NULL, &is_input);
        if (input != pair_start)
            return 0;
        if (!is_input)
            return 1;
    }
    return 0;
}

/* Chamfer distance between mesh t2 (indexed) and mesh t1 at the given positions. */
static mf_status endpoint_chamfer(const mf_mesh *mesh_t1, const float *positions, const mf_surface_index *index_t2,
                                  double *out, mf_error *err)
{
    mf_mesh moved = *mesh_t1;
    moved.positions = (float *)positions;
    moved.colors = NULL;
    mf_surface_index *index = NULL;
    mf_status status = mf_surface_index_build(&moved, &index, err);
    mf_surface_distance distance;
    if (status == MF_OK)
        status = mf_surface_compare_indexed(index, index_t2, NULL, &distance, err);
    mf_surface_index_free(index);
    *out = status == MF_OK ? distance.chamfer : NAN;
    return status;
}

/* Scores the pair's s = 1 mesh against t2, without and with the correction. */
static mf_status measure_endpoints(run_state *run, const float *moved, const mf_surface_index *index_t2,
                                   mf_error *err)
{
    const mf_mesh *mesh = run->previous;
    size_t count = 3 * (size_t)mesh->vertex_count;
    float *corrected = malloc((count + 1) * sizeof *corrected);
    if (!corrected)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory measuring the end point");
    for (size_t i = 0; i < count; i++)
        corrected[i] = moved[i] + (run->refinement ? run->refinement->displacements[i] : 0.0f);
    mf_status status = endpoint_chamfer(mesh, moved, index_t2, &run->endpoint_before, err);
    if (status == MF_OK)
        status = endpoint_chamfer(mesh, corrected, index_t2, &run->endpoint_after, err);
    free(corrected);
    if (status == MF_OK) {
        run->endpoint_sum_before += run->endpoint_before;
        run->endpoint_sum_after += run->endpoint_after;
        run->endpoint_pairs++;
    }
    return status;
}

/* The pair (previous, current)'s endpoint correction and target colours:
 * mesh t1 moved to t2 by the tracked motion, matched against mesh t2.
 * Nothing to do without mid-frames or when neither is asked for. */
static mf_status refine_pair(run_state *run, size_t pair_start, const mf_pose *pose_a, const mf_pose *pose_b,
                             mf_error *err)
{
    mf_refinement_free(run->refinement);
    run->refinement = NULL;
    run->endpoint_before = run->endpoint_after = NAN;
    const mf_sequence_options *o = &run->options;
    const mf_mesh *mesh = run->previous;
    int displace = o->refine_mode == MF_REFINE_ON;
    int colors = o->color == MF_COLOR_BLEND && mesh->colors && run->current->colors;
    if ((!displace && !colors && !o->measure_endpoints) || !pair_has_midframes(run, pair_start))
        return MF_OK;
    double start = now_ms();
    size_t count = 3 * (size_t)mesh->vertex_count;
    float *moved = malloc((count + 1) * sizeof *moved);
    if (!moved)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory refining %u vertices", mesh->vertex_count);
    mf_interpolate_positions(mesh, run->previous_binding, run->rest, run->pose_before, pose_a, pose_b, run->pose_after,
                             1.0, &run->options.interpolate, moved);
    mf_surface_index *index_t2 = NULL;
    mf_status status = mf_surface_index_build(run->current, &index_t2, err);
    if (status == MF_ERROR_INVALID) {
        /* No surface to match (every triangle degenerate): the articulated motion alone. */
        free(moved);
        run->stage_ms[MF_STAGE_REFINE] += now_ms() - start;
        return MF_OK;
    }
    if (status == MF_OK && (displace || colors)) {
        mf_refine_options refine = o->refine_options;
        refine.no_displacement = !displace;
        refine.no_colors = !colors;
        status = mf_refine_compute(mesh, moved, run->current, index_t2, run->grid.lattice.voxel_size, &refine,
                                   &run->refinement, err);
    }
    run->stage_ms[MF_STAGE_REFINE] += now_ms() - start;
    if (status == MF_OK && o->measure_endpoints)
        status = measure_endpoints(run, moved, index_t2, err);
    mf_surface_index_free(index_t2);
    free(moved);
    return status;
}

/* Frame 0: the reference body (from the labels or the rig) and the tracker. */
static mf_status start_tracking(run_state *run, const mf_volume *volume, mf_error *err)
{
    mf_status status;
    if (run->labels) {
        if (run->label_count != run->incoming->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID, "%s: the labels give %zu vertices, the frame has %u",
                                 run->inputs[0], run->label_count, run->incoming->vertex_count);
        status = mf_reference_build_from_labels(volume, run->incoming, run->labels, run->label_count, run->rest,
                                                &run->body, err);
    } else {
        status = mf_reference_build_from_rig(volume, run->rest, &run->body, err);
    }
    if (status != MF_OK)
        return blame_file(status, run->inputs[0], err);
    run->summary.reference_points = run->body->point_count;
    return mf_tracker_create(run->body, &run->options.track, &run->tracker, err);
}

/* Reads, voxelizes and tracks frame i into run->incoming and its motion record. */
static mf_status track_input(run_state *run, size_t i, mf_error *err)
{
    const char *path = run->inputs[i];
    mf_volume *volume = NULL;
    mf_distance_field *field = NULL;
    mf_status status = poll_cancel(run, err);
    if (status != MF_OK)
        return status;
    double start = now_ms();
    status = mf_mesh_read(path, &run->incoming, NULL, err);
    double t1 = now_ms();
    run->stage_ms[MF_STAGE_READ] += t1 - start;
    if (status != MF_OK)
        return status;
    status = poll_cancel(run, err);
    mf_grid window;
    if (status == MF_OK)
        status = blame_file(mf_grid_window(&run->grid.lattice, run->incoming, &window, err), path, err);
    if (status == MF_OK)
        status = blame_file(mf_volume_build(run->incoming, &window, &run->options.voxelize, &volume, err), path,
                            err);
    double t2 = now_ms();
    run->stage_ms[MF_STAGE_VOXELIZE] += t2 - t1;
    if (status == MF_OK)
        status = poll_cancel(run, err);
    if (status == MF_OK)
        status = blame_file(mf_distance_build(volume, run->options.metric, &field, err), path, err);
    double t3 = now_ms();
    run->stage_ms[MF_STAGE_DISTANCE] += t3 - t2;
    if (status == MF_OK)
        status = poll_cancel(run, err);
    if (status == MF_OK && i == 0)
        status = start_tracking(run, volume, err);
    mf_motion_frame *record = &run->motion->frames[i];
    if (status == MF_OK)
        status = blame_file(mf_tracker_track_frame(run->tracker, volume, field, record, err), path, err);
    record->index = (int32_t)i;
    record->time = (double)i / run->options.fps_in;
    run->stage_ms[MF_STAGE_TRACK] += now_ms() - t3;
    mf_distance_free(field);
    mf_volume_free(volume);
    return status;
}

static mf_status report_progress(run_state *run, size_t inputs_done, mf_error *err)
{
    run->inputs_done = inputs_done;
    for (int s = 0; s < MF_STAGE_COUNT; s++)
        run->summary.stage_ms[s] += run->stage_ms[s];
    if (run->options.progress) {
        mf_sequence_progress progress;
        memset(&progress, 0, sizeof progress);
        progress.inputs_done = inputs_done;
        progress.input_count = run->input_count;
        progress.outputs_written = run->next_output;
        progress.output_count = run->output_count;
        progress.path = run->inputs[inputs_done - 1];
        progress.frame = &run->motion->frames[inputs_done - 1];
        memcpy(progress.stage_ms, run->stage_ms, sizeof progress.stage_ms);
        progress.endpoint_chamfer_before = run->endpoint_before;
        progress.endpoint_chamfer_after = run->endpoint_after;
        if (run->options.progress(run->options.progress_user, &progress))
            return stop_run(run, err);
    }
    memset(run->stage_ms, 0, sizeof run->stage_ms);
    return MF_OK;
}

/* A neighbour of a pair across a jump of the body by more than its size (a
 * frame moved far away, or back from one; the tracker follows it) would
 * throw the smooth path through the pair off: it is left out. */
static const mf_pose *smooth_neighbour(const run_state *run, const mf_pose *neighbour, const mf_pose *end)
{
    double d[3];
    mf_v3_sub(d, neighbour->translation, end->translation);
    return sqrt(mf_v3_dot(d, d)) > run->grid.body_size ? NULL : neighbour;
}

/* Writes the pending pair (previous, current) = inputs (pair_start,
 * pair_start + 1); the inputs tracked so far give its neighbouring poses. */
static mf_status write_pair(run_state *run, size_t pair_start, size_t tracked, mf_error *err)
{
    const mf_motion_frame *frames = run->motion->frames;
    const mf_pose *pose_a = &frames[pair_start].pose, *pose_b = &frames[pair_start + 1].pose;
    run->pose_before = pair_start > 0 ? smooth_neighbour(run, &frames[pair_start - 1].pose, pose_a) : NULL;
    run->pose_after = pair_start + 2 < tracked ? smooth_neighbour(run, &frames[pair_start + 2].pose, pose_b) : NULL;
    mf_status status = blame_file(refine_pair(run, pair_start, pose_a, pose_b, err), run->inputs[pair_start + 1], err);
    if (status == MF_OK)
        status = write_pair_outputs(run, pair_start, pose_a, pose_b, err);
    mf_mesh_free(run->previous);
    mf_binding_free(run->previous_binding);
    mf_refinement_free(run->refinement);
    run->previous = NULL;
    run->previous_binding = NULL;
    run->refinement = NULL;
    return status;
}

/* Makes the mesh in run->current (input i) the next pair's bound t1. */
static mf_status promote_current(run_state *run, size_t i, mf_error *err)
{
    double start = now_ms();
    mf_status status = bind_current(run, &run->motion->frames[i].pose, &run->previous_binding, err);
    run->stage_ms[MF_STAGE_BIND] += now_ms() - start;
    if (status != MF_OK)
        return blame_file(status, run->inputs[i], err);
    run->previous = run->current;
    run->current = NULL;
    return MF_OK;
}

static mf_status run_frames(run_state *run, mf_error *err)
{
    for (size_t i = 0; i < run->input_count; i++) {
        mf_status status = track_input(run, i, err);
        if (status != MF_OK && status != MF_ERROR_INTERRUPTED && run->current) {
            /* Input i is unusable: the pending pair still gets its mid-frames
             * (without the pose after it), so every input before i is covered. */
            mf_error ignored;
            write_pair(run, i - 2, i, &ignored);
        }
        if (status == MF_OK && run->current) {
            /* Input i is the one after the pending pair (i - 2, i - 1). */
            status = write_pair(run, i - 2, i + 1, err);
            if (status == MF_OK)
                status = promote_current(run, i - 1, err);
        }
        if (status != MF_OK)
            return status;
        run->current = run->incoming;
        run->incoming = NULL;
        if (!run->previous && i + 1 < run->input_count)
            status = promote_current(run, i, err); /* input 0 */
        if (status == MF_OK && i + 1 < run->input_count)
            status = report_progress(run, i + 1, err); /* the last one once its outputs are written */
        if (status != MF_OK)
            return status;
    }
    size_t last = run->input_count - 1;
    mf_status status = MF_OK;
    if (run->previous) /* else a single input */
        status = write_pair(run, last - 1, run->input_count, err);
    run->previous = run->current;
    run->current = NULL;
    if (status == MF_OK) /* the last input's own output: no mid-frame, so no interpolation */
        status = write_pair_outputs(run, last, &run->motion->frames[last].pose, NULL, err);
    if (status == MF_OK)
        status = report_progress(run, run->input_count, err);
    return status;
}

mf_status mf_sequence_run(const char *const *inputs, size_t input_count, const mf_rig *rest,
                          const uint8_t *labels, size_t label_count, const char *output_dir,
                          const mf_sequence_options *options, mf_sequence_summary *out_summary,
                          mf_error *err)
{
    assert(inputs && rest && output_dir);
    double start = now_ms();
    run_state run;
    memset(&run, 0, sizeof run);
    run.inputs = inputs;
    run.input_count = input_count;
    run.rest = rest;
    run.labels = labels;
    run.label_count = label_count;
    run.output_dir = output_dir;
    run.summary.input_count = input_count;
    run.endpoint_before = run.endpoint_after = NAN;
    mf_status status = MF_OK;
    if (input_count == 0) {
        status = mf__error_set(err, MF_ERROR_INVALID, "no input frames");
        goto cleanup;
    }
    status = resolve_options(options, &run.options, err);
    if (status != MF_OK)
        goto cleanup;
    run.output_count = mf_rate_output_count(&run.options.rate, input_count);
    run.path_size = strlen(output_dir) + 64;
    run.path_buffer = malloc(run.path_size);
    if (!run.path_buffer) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
        goto cleanup;
    }
    status = mf_sequence_check_output(output_dir, inputs, input_count, run.options.force, err);
    if (status != MF_OK) {
        run.summary.failed_writing = 1;
        goto cleanup;
    }
    status = fit_grid(&run, err);
    if (status != MF_OK)
        goto cleanup;
    run.summary.grid = run.grid;
    run.blend_width = run.options.blend_voxels * run.grid.lattice.voxel_size;
    status = mf_motion_create(input_count, &run.motion, err);
    if (status != MF_OK)
        goto cleanup;
    run.motion->kind = MF_MOTION_TRACKED;
    run.motion->fps = run.options.fps_in;
    status = make_output_dir(output_dir, err);
    if (status == MF_OK && run.options.force)
        status = remove_earlier_motion(output_path(&run, MOTION_FILE_NAME), err);
    if (status != MF_OK) {
        run.summary.failed_writing = 1;
        goto cleanup;
    }
    status = run_frames(&run, err);
    /* Also after a failure: the folder then holds this run's complete frames only. */
    if (run.options.force)
        remove_stale_frames(output_dir, run.next_output, run.options.format);
    if (status != MF_OK)
        goto cleanup;
    status = mf_motion_write(output_path(&run, MOTION_FILE_NAME), run.motion, err);
    if (status != MF_OK) {
        run.summary.failed_writing = 1;
        goto cleanup;
    }
cleanup:
    run.summary.total_ms = now_ms() - start;
    run.summary.endpoint_chamfer_before = run.endpoint_pairs ? run.endpoint_sum_before / (double)run.endpoint_pairs : NAN;
    run.summary.endpoint_chamfer_after = run.endpoint_pairs ? run.endpoint_sum_after / (double)run.endpoint_pairs : NAN;
    if (out_summary)
        *out_summary = run.summary;
    run_release(&run);
    return status;
}

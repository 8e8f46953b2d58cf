/* Hostile and awkward inputs for the stages that exist (mesh readers, rig /
 * labels / motion readers, the sequence grid, voxelization, distance
 * fields): each case checks the exact outcome -- the status and the words of
 * the message, or what is computed -- never just "did not crash". The same
 * cases through the command line are in tests/cli/hostile.sh. */
#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shapes.h"
#include "volume/volume_internal.h"

static void expect_message(const mf_error *err, const char *fragment)
{
    if (!strstr(err->message, fragment))
        fail_msg("message \"%s\" lacks \"%s\"", err->message, fragment);
}

/* ------------------------------------------------------------ sequence grid */

#define FRAMES 6

/* Boxes of a person 1.8 m tall walking 0.3 m a frame along +z. */
static void walking_boxes(float lo[3 * FRAMES], float hi[3 * FRAMES])
{
    for (int i = 0; i < FRAMES; i++) {
        const float min[3] = {-0.4f, 0.0f, -0.2f + 0.3f * (float)i}, max[3] = {0.4f, 1.8f, 0.2f + 0.3f * (float)i};
        memcpy(lo + 3 * i, min, sizeof min);
        memcpy(hi + 3 * i, max, sizeof max);
    }
}

static const char *const frame_names[FRAMES] = {"f0.ply", "f1.ply", "f2.ply", "f3.ply", "f4.ply", "f5.ply"};

/* A walk: each frame's window follows its own box on one lattice, at the
 * voxel size of one frame; frame 0's window is the grid of frame 0 alone. */
static void test_sequence_windows_follow_a_walk(void **state)
{
    (void)state;
    float lo[3 * FRAMES], hi[3 * FRAMES];
    walking_boxes(lo, hi);
    mf_grid_options options;
    mf_grid_options_default(&options);
    mf_sequence_grid fit;
    mf_error err;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, &options, &fit, &err), MF_OK);
    mf_grid alone;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &alone, &err), MF_OK);
    assert_true(fabs(fit.lattice.voxel_size - alone.voxel_size) <= 1e-6 * alone.voxel_size);
    for (int a = 0; a < 3; a++) {
        assert_int_equal(fit.first.dims[a], alone.dims[a]);
        assert_true(fabs(fit.first.origin[a] - alone.origin[a]) < 1e-6 * alone.voxel_size);
        assert_true(fit.largest[a] <= alone.dims[a] + 1); /* body-sized, not path-sized */
    }
    assert_int_equal(fit.far_count, 0);
    /* One frame alone is its own median. */
    assert_int_equal(mf_grid_fit_frames(lo, hi, 1, NULL, &options, &fit, &err), MF_OK);
}

/* The median of an even number of frames is the mean of the middle two:
 * cubes of edge 1, 1, 9 and 19 about one centre have the median diagonal of
 * edge 5, so the small ones stray 5x, within a ratio of 6, beyond one of 4. */
static void test_median_of_an_even_count_is_the_middle_mean(void **state)
{
    (void)state;
    const float edges[4] = {1, 1, 9, 19};
    float lo[12], hi[12];
    for (int i = 0; i < 4; i++)
        for (int a = 0; a < 3; a++) {
            lo[3 * i + a] = -0.5f * edges[i];
            hi[3 * i + a] = 0.5f * edges[i];
        }
    mf_grid_options options = {0};
    options.resolution = 64;
    options.outlier_ratio = 6;
    mf_sequence_grid grid;
    mf_error err;
    if (mf_grid_fit_frames(lo, hi, 4, frame_names, &options, &grid, &err) != MF_OK)
        fail_msg("ratio 6: %s", err.message);
    options.outlier_ratio = 4;
    assert_int_equal(mf_grid_fit_frames(lo, hi, 4, frame_names, &options, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "f0.ply: its bounding box (diagonal 1.73205) is 1/5 of the size of the median frame's");
}

static void test_frame_in_millimetres_is_named(void **state)
{
    (void)state;
    float lo[3 * FRAMES], hi[3 * FRAMES];
    walking_boxes(lo, hi);
    for (int a = 0; a < 3; a++) {
        lo[9 + a] *= 1000.0f; /* frame 3 in millimetres */
        hi[9 + a] *= 1000.0f;
    }
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.voxel_size = 0.01;
    mf_sequence_grid grid;
    mf_error err;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, &options, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "f3.ply: its bounding box (diagonal");
    expect_message(&err, "times the size of the median frame's");
    expect_message(&err, "different units");
    /* Without names the frame is numbered. */
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, NULL, &options, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "frame 3: its bounding box");
    /* Without the check, the frame's own window would be 1.8 km of
     * centimetre voxels: refused for its size, naming the frame. */
    options.outlier_ratio = -1;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, &options, &grid, &err), MF_ERROR_LIMIT);
    expect_message(&err, "f3.ply: grid:");
    /* With --resolution instead, the grid would fit but the body would be a
     * fraction of a voxel: the check is what catches it. */
    mf_grid_options defaults;
    mf_grid_options_default(&defaults);
    options.voxel_size = 0;
    options.outlier_ratio = defaults.outlier_ratio;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, &options, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "f3.ply");
}

static void test_tiny_frame_is_named_and_far_frame_listed(void **state)
{
    (void)state;
    float lo[3 * FRAMES], hi[3 * FRAMES];
    mf_sequence_grid grid;
    mf_error err;
    /* Frame 1 in kilometres: 1000 times smaller than the others. */
    walking_boxes(lo, hi);
    for (int a = 0; a < 3; a++) {
        lo[3 + a] /= 1000.0f;
        hi[3 + a] /= 1000.0f;
    }
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, NULL, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "f1.ply: its bounding box");
    /* Frame 5 of the right size, 500 m away (another coordinate system): not
     * refused, but listed, and the voxels are those of the body. */
    walking_boxes(lo, hi);
    lo[15] += 500.0f;
    hi[15] += 500.0f;
    if (mf_grid_fit_frames(lo, hi, FRAMES, frame_names, NULL, &grid, &err) != MF_OK)
        fail_msg("%s", err.message);
    assert_int_equal(grid.far_count, 1);
    assert_int_equal(grid.far_frames[0], 5);
    assert_true(grid.far_jumps[0] > 200 && grid.far_jumps[0] < 300); /* 500 m over a 2.01 m body */
    assert_true(fabs(grid.lattice.voxel_size - 1.8 / 112) < 1e-6);
    /* A larger ratio lets it pass unlisted. */
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.far_ratio = 1000;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, &options, &grid, &err), MF_OK);
    assert_int_equal(grid.far_count, 0);
}

static void test_empty_frame_in_a_sequence_is_named(void **state)
{
    (void)state;
    float lo[3 * FRAMES], hi[3 * FRAMES];
    walking_boxes(lo, hi);
    mf_mesh *empty = NULL;
    assert_int_equal(mf_mesh_create(0, 0, 0, &empty, NULL), MF_OK);
    mf_mesh_compute_bounds(empty, lo + 6, hi + 6); /* +inf / -inf */
    mf_mesh_free(empty);
    mf_sequence_grid grid;
    mf_error err;
    assert_int_equal(mf_grid_fit_frames(lo, hi, FRAMES, frame_names, NULL, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "f2.ply: no vertices to fit the grid around (an empty frame)");
}

static void test_memory_limit_is_refused_saying_how_much(void **state)
{
    (void)state;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 2, 1};
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.voxel_size = 0.005; /* 216 x 416 x 216 voxels with the margin */
    options.max_memory = 64.0 * 1048576.0;
    mf_grid grid;
    mf_error err;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &grid, &err), MF_ERROR_LIMIT);
    expect_message(&err, "216 x 416 x 216 voxels would need up to");
    expect_message(&err, "MiB per frame, above the limit of 64.0 MiB");
    options.max_memory = 1e12;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &grid, &err), MF_OK);
    /* A resolution beyond any machine, with the default limit (half the RAM):
     * refused at once rather than tried. */
    options.voxel_size = 1e-6;
    options.max_memory = 0;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &grid, &err), MF_ERROR_LIMIT);
}

/* ------------------------------------------------------------ degenerate meshes */

static mf_mesh *read_text_mesh(const char *text, mf_mesh_format format, mf_status expected, mf_error *err)
{
    mf_mesh *mesh = NULL;
    mf_status status = mf_mesh_read_memory(text, strlen(text), format, "hostile", &mesh, NULL, err);
    if (status != expected)
        fail_msg("status %s, expected %s: %s", mf_status_string(status), mf_status_string(expected), err->message);
    return mesh;
}

static void test_empty_mesh_reads_and_voxelizes_to_nothing(void **state)
{
    (void)state;
    mf_error err;
    mf_mesh *mesh = read_text_mesh("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                   "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
                                   "end_header\n",
                                   MF_MESH_FORMAT_PLY, MF_OK, &err);
    assert_int_equal(mesh->vertex_count, 0);
    assert_int_equal(mesh->triangle_count, 0);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "not finite (empty mesh?)");
    /* On a grid from elsewhere it is simply empty, and so is its distance field. */
    const float unit_lo[3] = {0, 0, 0}, unit_hi[3] = {1, 1, 1};
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.resolution = 24;
    assert_int_equal(mf_grid_fit(unit_lo, unit_hi, &options, &grid, &err), MF_OK);
    mf_volume *volume = NULL;
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &volume, &err), MF_OK);
    assert_int_equal(volume->occupied_count, 0);
    assert_int_equal(volume->surface_count, 0);
    mf_distance_field *field = NULL;
    assert_int_equal(mf_distance_build(volume, MF_DISTANCE_L1, &field, &err), MF_OK);
    assert_int_equal(field->l1[0], 65535);
    mf_distance_free(field);
    mf_volume_free(volume);
    mf_mesh_free(mesh);
    /* An empty OBJ is refused: OBJ has no header to say it is a mesh at all. */
    read_text_mesh("# nothing\n", MF_MESH_FORMAT_OBJ, MF_ERROR_PARSE, &err);
    expect_message(&err, "hostile: no faces");
    read_text_mesh("", MF_MESH_FORMAT_AUTO, MF_ERROR_PARSE, &err);
    expect_message(&err, "hostile: empty file");
}

static void test_single_triangle_gives_surface_voxels_only(void **state)
{
    (void)state;
    mf_error err;
    mf_mesh *mesh = read_text_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MF_MESH_FORMAT_OFF, MF_OK, &err);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.resolution = 32; /* flat in z: the grid still gets one inner voxel layer */
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &grid, &err), MF_OK);
    assert_int_equal(grid.dims[2], 1 + 2 * 8);
    mf_volume *volume = NULL;
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &volume, &err), MF_OK);
    assert_int_equal(volume->inside_count, 0); /* an open sheet encloses nothing */
    assert_true(volume->occupied_count > 0);
    assert_int_equal(volume->surface_count, volume->occupied_count);
    mf_volume_free(volume);
    mf_mesh_stats stats;
    assert_int_equal(mf_mesh_compute_stats(mesh, &stats, &err), MF_OK);
    assert_int_equal(stats.boundary_edge_count, 3);
    assert_false(stats.is_closed);
    mf_mesh_free(mesh);
}

static void test_all_vertices_identical(void **state)
{
    (void)state;
    mf_error err;
    mf_mesh *mesh = read_text_mesh("v 0.5 0.5 0.5\nv 0.5 0.5 0.5\nv 0.5 0.5 0.5\nf 1 2 3\n", MF_MESH_FORMAT_OBJ, MF_OK,
                                   &err);
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, &err), MF_ERROR_INVALID);
    expect_message(&err, "the bounding box is a single point; give a voxel size");
    mf_grid_options options;
    mf_grid_options_default(&options);
    options.voxel_size = 0.1;
    assert_int_equal(mf_grid_fit(lo, hi, &options, &grid, &err), MF_OK);
    mf_volume *volume = NULL;
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &volume, &err), MF_OK);
    assert_int_equal(volume->inside_count, 0);
    assert_true(volume->occupied_count <= 1); /* a point touches at most its own voxel */
    mf_volume_free(volume);
    /* The statistics count repeated indices as degenerate, not coincident positions. */
    mf_mesh_stats stats;
    assert_int_equal(mf_mesh_compute_stats(mesh, &stats, &err), MF_OK);
    assert_int_equal(stats.degenerate_triangle_count, 0); /* distinct indices, coincident positions */
    mf_mesh_free(mesh);
}

static void test_nan_in_one_vertex_is_refused_by_every_reader(void **state)
{
    (void)state;
    mf_error err;
    read_text_mesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n1 nan 0\n0 1 0\n",
                   MF_MESH_FORMAT_PLY, MF_ERROR_PARSE, &err);
    expect_message(&err, "hostile: line 9: vertex 1 has a non-finite y coordinate (nan)");
    read_text_mesh("v 0 0 0\nv 1 0 0\nv 0 0 NaN\nf 1 2 3\n", MF_MESH_FORMAT_OBJ, MF_ERROR_PARSE, &err);
    expect_message(&err, "hostile: line 3: vertex 2 has a non-finite z coordinate");
    read_text_mesh("OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MF_MESH_FORMAT_OFF, MF_ERROR_PARSE, &err);
    expect_message(&err, "hostile: line 3: vertex 0 has a non-finite x coordinate");
    /* Binary PLY: the byte offset of the value. */
    const char header[] = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n";
    unsigned char file[sizeof header - 1 + 24];
    memcpy(file, header, sizeof header - 1);
    float values[6] = {0, 0, 0, 1, 0, NAN};
    memcpy(file + sizeof header - 1, values, sizeof values);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_read_memory(file, sizeof file, MF_MESH_FORMAT_AUTO, "hostile", &mesh, NULL, &err),
                     MF_ERROR_PARSE);
    char expected[96];
    snprintf(expected, sizeof expected, "hostile: byte %zu: vertex 1 has a non-finite z coordinate",
             sizeof header - 1 + 20);
    expect_message(&err, expected);
    /* A mesh built by a caller with a NaN is refused by the voxelizer. */
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    mf_grid grid;
    assert_int_equal(mf_grid_fit(lo, hi, NULL, &grid, &err), MF_OK);
    mesh = mf_test_make_box(lo, hi);
    mesh->positions[4] = NAN;
    mf_volume *volume = NULL;
    assert_int_equal(mf_volume_build(mesh, &grid, NULL, &volume, &err), MF_ERROR_INVALID);
    assert_null(volume);
    mf_mesh_free(mesh);
}

static void test_two_billion_faces_in_a_tiny_file(void **state)
{
    (void)state;
    mf_error err;
    read_text_mesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 2147483648\nproperty list uchar int vertex_indices\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                   MF_MESH_FORMAT_PLY, MF_ERROR_PARSE, &err);
    /* 9 bytes: what the three vertex lines leave. */
    expect_message(&err, "hostile: line 7: element face declares 2147483648 records but only 9 bytes are left, "
                         "enough for at most 1");
    read_text_mesh("ply\nformat binary_big_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 2147483648\nproperty list uchar int vertex_indices\nend_header\n"
                   "\003\0\0\0\0\0\0\0\001\0\0\0\002",
                   MF_MESH_FORMAT_PLY, MF_ERROR_PARSE, &err);
    expect_message(&err, "element face declares 2147483648 records but only 1 bytes are left");
    read_text_mesh("OFF\n3 2147483648 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MF_MESH_FORMAT_OFF, MF_ERROR_PARSE, &err);
    expect_message(&err,
                   "hostile: line 2: 3 vertices and 2147483648 faces declared, more than the 26 bytes left can hold");
    /* 2^32 vertices cannot be indexed at all. */
    read_text_mesh("OFF\n4294967296 0 0\n", MF_MESH_FORMAT_OFF, MF_ERROR_LIMIT, &err);
    expect_message(&err, "4294967296 vertices (at most 4294967295 are supported)");
}

/* ------------------------------------------------------------ rig, labels, motion */

static const char *const rig_joints =
    "\"torso_center\":[0,1,0],\"neck\":[0,1.5,0],\"left_shoulder\":[0.2,1.4,0],\"left_elbow\":[0.45,1.4,0],"
    "\"right_shoulder\":[-0.2,1.4,0],\"right_elbow\":[-0.45,1.4,0],\"left_hip\":[0.1,0.9,0],"
    "\"left_knee\":[0.1,0.5,0],\"right_hip\":[-0.1,0.9,0],\"right_knee\":[-0.1,0.5,0]";

static mf_status read_rig_text(const char *joints, mf_rig *rig, mf_error *err)
{
    char text[2048];
    snprintf(text, sizeof text, "{\"format\":\"midframe-rig/1\",\"joints\":{%s}}", joints);
    return mf_rig_read_memory(text, strlen(text), "rig.json", rig, err);
}

static void test_rig_missing_a_joint_is_named(void **state)
{
    (void)state;
    mf_rig rig;
    mf_error err;
    assert_int_equal(read_rig_text(rig_joints, &rig, &err), MF_OK);
    for (int e = 0; e < MF_END_COUNT; e++)
        assert_int_equal(rig.has_end[e], 0); /* ends are optional */
    char joints[1024];
    snprintf(joints, sizeof joints, "%s", rig_joints);
    char *knee = strstr(joints, ",\"right_knee\"");
    *knee = '\0';
    assert_int_equal(read_rig_text(joints, &rig, &err), MF_ERROR_PARSE);
    expect_message(&err, "rig.json: missing joint \"right_knee\"");
    assert_int_equal(read_rig_text("\"neck\":[0,1.5,0]", &rig, &err), MF_ERROR_PARSE);
    expect_message(&err, "rig.json: missing joint \"torso_center\"");
}

static void test_rig_joint_outside_the_body_is_read_as_written(void **state)
{
    (void)state;
    /* The reader knows no body or grid: a far joint is read exactly, and the
     * checks against frame 0's voxels are the segmentation's
     * (mf_reference_build_from_rig names the rig point outside the grid). */
    char joints[1024];
    snprintf(joints, sizeof joints, "%s", rig_joints);
    char *elbow = strstr(joints, "[0.45,1.4,0]");
    memcpy(elbow, "[9e+5,-1,0]", 11);
    elbow[11] = ' ';
    mf_rig rig;
    mf_error err;
    assert_int_equal(read_rig_text(joints, &rig, &err), MF_OK);
    assert_true(rig.joints[MF_JOINT_LEFT_ELBOW][0] == 9e5);
    assert_true(rig.joints[MF_JOINT_LEFT_ELBOW][1] == -1);
    /* What the reader does refuse: a number that is not finite. */
    memcpy(elbow, "[1e999,-1,0", 11);
    assert_int_equal(read_rig_text(joints, &rig, &err), MF_ERROR_PARSE);
    expect_message(&err, "rig.json: line 1, column");
}

static void test_labels_unknown_segment_and_count(void **state)
{
    (void)state;
    uint8_t *labels = NULL;
    size_t count = 0;
    mf_error err;
    const char *text = "0\n1\n2\n3\n4\n5\n6\n7\n8\n9\n12\n";
    assert_int_equal(mf_labels_read_memory(text, strlen(text), "labels.txt", &labels, &count, &err), MF_ERROR_PARSE);
    expect_message(&err, "labels.txt: line 11 (byte 20): expected one segment index 0..9, got \"12\"");
    assert_null(labels);
    text = "0\nhead\n";
    assert_int_equal(mf_labels_read_memory(text, strlen(text), "labels.txt", &labels, &count, &err), MF_ERROR_PARSE);
    expect_message(&err, "labels.txt: line 2 (byte 2): expected one segment index 0..9, got \"head\"");
    /* Unprintable bytes are shown escaped; a leading UTF-8 BOM is skipped. */
    text = "0\n\x01\xff\n";
    assert_int_equal(mf_labels_read_memory(text, strlen(text), "labels.txt", &labels, &count, &err), MF_ERROR_PARSE);
    expect_message(&err, "labels.txt: line 2 (byte 2): expected one segment index 0..9, got \"\\x01\\xFF\"");
    text = "\xEF\xBB\xBF" "3\n4\n";
    assert_int_equal(mf_labels_read_memory(text, strlen(text), "labels.txt", &labels, &count, &err), MF_OK);
    assert_int_equal(count, 2);
    assert_int_equal(labels[0], 3);
    free(labels);
    labels = NULL;
    /* JSON files are refused by size before they are parsed (the text is not read). */
    mf_motion *motion = NULL;
    assert_int_equal(mf_motion_read_memory("{}", (size_t)513 << 20, "big.json", &motion, &err), MF_ERROR_LIMIT);
    expect_message(&err, "big.json: 513.0 MiB, above the limit of 512.0 MiB for a motion or joints file");
    mf_rig rig;
    assert_int_equal(mf_rig_read_memory("{}", (size_t)2 << 20, "rig.json", &rig, &err), MF_ERROR_LIMIT);
    expect_message(&err, "above the limit of 1.0 MiB for a rig file");
    /* The count is the file's: 7 labels for an 8-vertex frame are read as 7;
     * comparing with the mesh is the segmentation's job
     * (mf_reference_build_from_labels). */
    text = "0\n0\n0\n1\n1\n2\n2\n";
    assert_int_equal(mf_labels_read_memory(text, strlen(text), "labels.txt", &labels, &count, &err), MF_OK);
    assert_int_equal(count, 7);
    free(labels);
}

static void test_motion_frame_missing_a_joint_is_named(void **state)
{
    (void)state;
    const char *identity = "[1,0,0,0]";
    char rotations[1024] = "";
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        size_t used = strlen(rotations);
        snprintf(rotations + used, sizeof rotations - used, "%s\"%s\":%s", s ? "," : "", mf_segment_name(s), identity);
    }
    char text[8192];
    snprintf(text, sizeof text,
             "{\"format\":\"midframe-joints/1\",\"fps\":24,\"frames\":[\n"
             "{\"joints\":{%s},\"rotations\":{%s}},\n"
             "{\"joints\":{%s},\"rotations\":{%s}}]}\n",
             rig_joints, rotations, "\"torso_center\":[0,1,0]", rotations);
    mf_motion *motion = NULL;
    mf_error err;
    assert_int_equal(mf_motion_read_memory(text, strlen(text), "joints.json", &motion, &err), MF_ERROR_PARSE);
    expect_message(&err, "joints.json: frame 1: missing joint \"neck\"");
    assert_null(motion);
}

/* A rotation read from a file must be a unit quaternion to 1e-3 (a file
 * holds 6 decimals): length 1.0005 is read, 1.005 is refused by name. */
static void test_motion_rotation_must_be_nearly_unit(void **state)
{
    (void)state;
    const double lengths[2] = {1.0005, 1.005};
    for (int k = 0; k < 2; k++) {
        char rotations[1024] = "";
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            size_t used = strlen(rotations);
            if (s == MF_SEGMENT_LEFT_FOREARM)
                snprintf(rotations + used, sizeof rotations - used, ",\"%s\":[%.6f,0,0,0]", mf_segment_name(s),
                         lengths[k]);
            else
                snprintf(rotations + used, sizeof rotations - used, "%s\"%s\":[1,0,0,0]", s ? "," : "",
                         mf_segment_name(s));
        }
        char text[8192];
        snprintf(text, sizeof text,
                 "{\"format\":\"midframe-joints/1\",\"fps\":24,\"frames\":[\n"
                 "{\"joints\":{%s},\"rotations\":{%s}}]}\n",
                 rig_joints, rotations);
        mf_motion *motion = NULL;
        mf_error err;
        mf_status status = mf_motion_read_memory(text, strlen(text), "joints.json", &motion, &err);
        if (k == 0) {
            if (status != MF_OK)
                fail_msg("length %.4f refused: %s", lengths[k], err.message);
            mf_motion_free(motion);
        } else {
            assert_int_equal(status, MF_ERROR_INVALID);
            expect_message(&err, "rotation \"left_forearm\" is not a unit quaternion (length 1.005000)");
            assert_null(motion);
        }
    }
}

/* Found with the fuzz_motion target's checks: values the reader derives must
 * be finite too, not only the ones it reads. */
static void test_motion_derived_values_stay_finite(void **state)
{
    (void)state;
    static const char *const cases[][2] = {
        {"broken-fuzz-translation-overflow.json", "frame 1: torso_center is too far from frame 0's for a finite "
                                                  "translation"},
        {"broken-fuzz-time-overflow.json", "frame 1: index 2000000000 / fps 1e-300 is not a finite time"},
        {"broken-index-beyond-int32.json", "frame 1: \"index\" is not an integer in 0..2147483647"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char path[2048];
        snprintf(path, sizeof path, "%s/tests/corpus/motion/%s", MF_TEST_SOURCE_DIR, cases[i][0]);
        mf_motion *motion = NULL;
        mf_error err;
        assert_int_not_equal(mf_motion_read(path, &motion, &err), MF_OK);
        assert_null(motion);
        expect_message(&err, cases[i][1]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sequence_windows_follow_a_walk),
        cmocka_unit_test(test_median_of_an_even_count_is_the_middle_mean),
        cmocka_unit_test(test_frame_in_millimetres_is_named),
        cmocka_unit_test(test_tiny_frame_is_named_and_far_frame_listed),
        cmocka_unit_test(test_empty_frame_in_a_sequence_is_named),
        cmocka_unit_test(test_memory_limit_is_refused_saying_how_much),
        cmocka_unit_test(test_empty_mesh_reads_and_voxelizes_to_nothing),
        cmocka_unit_test(test_single_triangle_gives_surface_voxels_only),
        cmocka_unit_test(test_all_vertices_identical),
        cmocka_unit_test(test_nan_in_one_vertex_is_refused_by_every_reader),
        cmocka_unit_test(test_two_billion_faces_in_a_tiny_file),
        cmocka_unit_test(test_rig_missing_a_joint_is_named),
        cmocka_unit_test(test_rig_joint_outside_the_body_is_read_as_written),
        cmocka_unit_test(test_labels_unknown_segment_and_count),
        cmocka_unit_test(test_motion_frame_missing_a_joint_is_named),
        cmocka_unit_test(test_motion_rotation_must_be_nearly_unit),
        cmocka_unit_test(test_motion_derived_values_stay_finite),
    };
    return MF_TEST_RUN(tests);
}

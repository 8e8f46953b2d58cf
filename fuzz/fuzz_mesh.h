/* Shared checks of the mesh fuzz targets (fuzz_ply.c, fuzz_obj.c, fuzz_off.c).
 *
 * A mesh that a reader accepts must keep the reader's promises: every index
 * in range, every position finite. It must also survive a write and a read
 * back in the same format unchanged (the writers print %.9g, which gives
 * every float back exactly). A broken promise aborts, which libFuzzer
 * reports as a crash with the input that caused it. */
#ifndef MF_FUZZ_MESH_H
#define MF_FUZZ_MESH_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/mesh_formats.h"

static inline void fuzz_require(int condition, const char *what)
{
    if (!condition) {
        fprintf(stderr, "fuzz: broken promise: %s\n", what);
        abort();
    }
}

static inline void fuzz_check_mesh(const mf_mesh *mesh)
{
    fuzz_require(mesh->vertex_count == 0 || mesh->positions != NULL, "positions allocated");
    fuzz_require(mesh->triangle_count == 0 || mesh->triangles != NULL, "triangles allocated");
    for (size_t i = 0; i < 3 * (size_t)mesh->vertex_count; i++)
        fuzz_require(isfinite(mesh->positions[i]), "finite positions");
    for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
        fuzz_require(mesh->triangles[i] < mesh->vertex_count, "indices in range");
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    mf_mesh_stats stats;
    fuzz_require(mf_mesh_compute_stats(mesh, &stats, NULL) == MF_OK, "stats of a mesh read");
}

static inline void fuzz_check_same(const mf_mesh *a, const mf_mesh *b)
{
    fuzz_require(a->vertex_count == b->vertex_count, "round trip keeps the vertex count");
    fuzz_require(a->triangle_count == b->triangle_count, "round trip keeps the triangle count");
    fuzz_require((a->colors == NULL) == (b->colors == NULL), "round trip keeps the colours");
    for (size_t i = 0; i < 3 * (size_t)a->vertex_count; i++)
        fuzz_require(a->positions[i] == b->positions[i], "round trip keeps the positions");
    if (a->triangle_count)
        fuzz_require(memcmp(a->triangles, b->triangles, 3 * sizeof *a->triangles * a->triangle_count) == 0,
                     "round trip keeps the triangles");
    if (a->colors && a->vertex_count)
        fuzz_require(memcmp(a->colors, b->colors, 3 * (size_t)a->vertex_count) == 0, "round trip keeps the colours");
}

/* Writes mesh in format to memory and reads it back. An OBJ file needs faces,
 * so an OBJ mesh without triangles is not written. */
static inline void fuzz_round_trip(const mf_mesh *mesh, mf_mesh_format format)
{
    if (format == MF_MESH_FORMAT_OBJ && mesh->triangle_count == 0)
        return;
    char *text = NULL;
    size_t size = 0;
    FILE *stream = open_memstream(&text, &size);
    fuzz_require(stream != NULL, "open_memstream");
    mf_status status;
    if (format == MF_MESH_FORMAT_OBJ)
        status = mf__obj_write(stream, mesh, "round-trip", NULL);
    else if (format == MF_MESH_FORMAT_OFF)
        status = mf__off_write(stream, mesh, "round-trip", NULL);
    else
        status = mf__ply_write(stream, mesh, format, "round-trip", NULL);
    fuzz_require(fclose(stream) == 0 && status == MF_OK, "writing to memory");
    mf_mesh *back = NULL;
    mf_mesh_format found = MF_MESH_FORMAT_AUTO;
    mf_error err;
    status = mf_mesh_read_memory(text, size, format, "round-trip", &back, &found, &err);
    if (status != MF_OK)
        fprintf(stderr, "fuzz: reading back: %s\n", err.message);
    fuzz_require(status == MF_OK, "a written mesh reads back");
    fuzz_check_same(mesh, back);
    mf_mesh_free(back);
    free(text);
}

/* Reads data as format; an accepted mesh is checked and round-tripped in
 * the format the reader found (for PLY: the encoding of the input). */
static inline void fuzz_mesh_input(const uint8_t *data, size_t size, mf_mesh_format format)
{
    mf_mesh *mesh = NULL;
    mf_mesh_format found = MF_MESH_FORMAT_AUTO;
    mf_error err;
    memset(&err, 0, sizeof err);
    mf_status status = mf_mesh_read_memory(data, size, format, "fuzz", &mesh, &found, &err);
    if (status != MF_OK) {
        fuzz_require(mesh == NULL, "no mesh on failure");
        fuzz_require(err.status == status && err.message[0] != '\0', "a failure explains itself");
        return;
    }
    fuzz_require(mesh != NULL, "a mesh on success");
    fuzz_check_mesh(mesh);
    fuzz_round_trip(mesh, found);
    mf_mesh_free(mesh);
}

#endif

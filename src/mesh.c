/* The mesh model (mf_mesh): allocation, copies, bounds and edge statistics
 * (boundary / non-manifold / orientation figures for `midframe info`). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

mf_status mf_mesh_create(uint32_t vertex_count, uint32_t triangle_count, int with_colors,
                         mf_mesh **out_mesh, mf_error *err)
{
    *out_mesh = NULL;
    mf_mesh *mesh = calloc(1, sizeof *mesh);
    if (!mesh)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for a mesh");
    mesh->vertex_count = vertex_count;
    mesh->triangle_count = triangle_count;
    /* +1 so that empty meshes still get distinct, non-NULL arrays. */
    mesh->positions = malloc(((size_t)vertex_count * 3 + 1) * sizeof(float));
    mesh->triangles = malloc(((size_t)triangle_count * 3 + 1) * sizeof(uint32_t));
    if (with_colors)
        mesh->colors = malloc((size_t)vertex_count * 3 + 1);
    if (!mesh->positions || !mesh->triangles || (with_colors && !mesh->colors)) {
        mf_mesh_free(mesh);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for a mesh of %u vertices and %u triangles",
                             vertex_count, triangle_count);
    }
    *out_mesh = mesh;
    return MF_OK;
}

mf_status mf_mesh_copy(const mf_mesh *mesh, mf_mesh **out_copy, mf_error *err)
{
    mf_status status = mf_mesh_create(mesh->vertex_count, mesh->triangle_count, mesh->colors != NULL,
                                      out_copy, err);
    if (status != MF_OK)
        return status;
    mf_mesh *copy = *out_copy;
    memcpy(copy->positions, mesh->positions, (size_t)mesh->vertex_count * 3 * sizeof(float));
    memcpy(copy->triangles, mesh->triangles, (size_t)mesh->triangle_count * 3 * sizeof(uint32_t));
    if (mesh->colors)
        memcpy(copy->colors, mesh->colors, (size_t)mesh->vertex_count * 3);
    return MF_OK;
}

void mf_mesh_free(mf_mesh *mesh)
{
    if (!mesh)
        return;
    free(mesh->positions);
    free(mesh->colors);
    free(mesh->triangles);
    free(mesh);
}

void mf_mesh_compute_bounds(const mf_mesh *mesh, float out_min[3], float out_max[3])
{
    for (int a = 0; a < 3; a++) {
        out_min[a] = INFINITY;
        out_max[a] = -INFINITY;
    }
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        for (int a = 0; a < 3; a++) {
            if (p[a] < out_min[a])
                out_min[a] = p[a];
            if (p[a] > out_max[a])
                out_max[a] = p[a];
        }
    }
}

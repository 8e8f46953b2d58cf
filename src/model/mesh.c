/* The mesh model (mf_mesh): allocation, copies, bounds and edge statistics
 * (boundary / non-manifold / orientation figures for `midframe info`).
 * Edge uses are grouped by a stable radix sort (base/radix_sort.c) of
 * (high, low) vertex-pair keys, and connected components come from
 * union-find (Tarjan 1975) with path halving and union by rank: both
 * deterministic, with no hashing of pointers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/radix_sort.h"
#include "model/model_internal.h"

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

/* ---------------------------------------------------------------------
 * Edge statistics: every non-degenerate triangle contributes its three
 * undirected edges (low, high, direction); sorting them brings the uses of
 * one edge together. Components come from union-find over the triangles.
 * ------------------------------------------------------------------- */

static uint32_t find_root(uint32_t *parent, uint32_t v)
{
    while (parent[v] != v) {
        parent[v] = parent[parent[v]]; /* path halving */
        v = parent[v];
    }
    return v;
}

static void unite(uint32_t *parent, uint32_t *rank, uint32_t a, uint32_t b)
{
    a = find_root(parent, a);
    b = find_root(parent, b);
    if (a == b)
        return;
    if (rank[a] < rank[b]) {
        uint32_t t = a;
        a = b;
        b = t;
    }
    parent[b] = a;
    if (rank[a] == rank[b])
        rank[a]++;
}

static int triangle_is_degenerate(const uint32_t *t)
{
    return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

static void tally_edges(const uint64_t *keys, const uint32_t *forward, size_t n, mf_mesh_stats *stats)
{
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && keys[j] == keys[i])
            j++;
        size_t uses = j - i;
        stats->edge_count++;
        if (uses == 1)
            stats->boundary_edge_count++;
        else if (uses >= 3)
            stats->nonmanifold_edge_count++;
        else if (forward[i] == forward[i + 1])
            stats->misoriented_edge_count++;
        i = j;
    }
}

/* Components over the vertices that triangles use; unused vertices are not counted. */
static uint32_t count_components(const mf_mesh *mesh, uint32_t *parent, uint32_t *rank)
{
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        parent[v] = v;
        rank[v] = 0; /* reused below as the "used by a triangle" mark */
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        unite(parent, rank, tri[0], tri[1]);
        unite(parent, rank, tri[1], tri[2]);
    }
    /* rank is free now: mark the used vertices, then count used roots. */
    memset(rank, 0, (size_t)mesh->vertex_count * sizeof *rank);
    for (size_t i = 0; i < (size_t)mesh->triangle_count * 3; i++)
        rank[mesh->triangles[i]] = 1;
    uint32_t components = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++)
        components += rank[v] && find_root(parent, v) == v;
    return components;
}

mf_status mf_mesh_compute_stats(const mf_mesh *mesh, mf_mesh_stats *out_stats, mf_error *err)
{
    memset(out_stats, 0, sizeof *out_stats);
    const size_t corners = (size_t)mesh->triangle_count * 3;
    for (size_t i = 0; i < corners; i++) {
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID, "triangle %zu has index %u but the mesh has %u vertices",
                                 i / 3, mesh->triangles[i], mesh->vertex_count);
    }
    mf_status status = MF_OK;
    uint64_t *keys = malloc((corners + 1) * sizeof *keys);
    uint64_t *key_scratch = malloc((corners + 1) * sizeof *key_scratch);
    uint32_t *forward = malloc((corners + 1) * sizeof *forward);
    uint32_t *forward_scratch = malloc((corners + 1) * sizeof *forward_scratch);
    uint32_t *parent = malloc(((size_t)mesh->vertex_count + 1) * sizeof *parent);
    uint32_t *rank = malloc(((size_t)mesh->vertex_count + 1) * sizeof *rank);
    if (!keys || !key_scratch || !forward || !forward_scratch || !parent || !rank) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory for the edges of %u triangles",
                               mesh->triangle_count);
        goto cleanup;
    }
    /* Key: (high << bits) | low, where bits is the width of the largest index. */
    int bits = 1;
    while (bits < 32 && ((uint64_t)mesh->vertex_count - 1) >> bits)
        bits++;
    size_t n = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        if (triangle_is_degenerate(tri)) {
            out_stats->degenerate_triangle_count++;
            continue;
        }
        for (int k = 0; k < 3; k++) {
            uint32_t a = tri[k], b = tri[(k + 1) % 3];
            uint64_t low = a < b ? a : b, high = a < b ? b : a;
            keys[n] = high << bits | low;
            forward[n] = a < b;
            n++;
        }
    }
    mf__radix_sort(keys, forward, n, key_scratch, forward_scratch);
    tally_edges(keys, forward, n, out_stats);
    out_stats->component_count = count_components(mesh, parent, rank);
    out_stats->is_closed = n > 0 && out_stats->boundary_edge_count == 0 && out_stats->nonmanifold_edge_count == 0;
cleanup:
    free(keys);
    free(key_scratch);
    free(forward);
    free(forward_scratch);
    free(parent);
    free(rank);
    return status;
}

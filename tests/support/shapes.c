/* Analytic test meshes for the volume, tracking and metrics tests. */
#include "shapes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model/model_internal.h"

#define SHAPES_PI 3.14159265358979323846

static mf_mesh *new_mesh(uint32_t vertices, uint32_t triangles)
{
    mf_mesh *mesh = NULL;
    if (mf_mesh_create(vertices, triangles, 0, &mesh, NULL) != MF_OK)
        return NULL;
    return mesh;
}

static void set_vertex(mf_mesh *m, uint32_t i, double x, double y, double z)
{
    m->positions[3 * (size_t)i] = (float)x;
    m->positions[3 * (size_t)i + 1] = (float)y;
    m->positions[3 * (size_t)i + 2] = (float)z;
}

static void set_triangle(mf_mesh *m, uint32_t t, uint32_t a, uint32_t b, uint32_t c)
{
    m->triangles[3 * (size_t)t] = a;
    m->triangles[3 * (size_t)t + 1] = b;
    m->triangles[3 * (size_t)t + 2] = c;
}

/* lo..hi in d steps, with both ends exact so that faces meet bit-exactly. */
static double lattice(double lo, double hi, int i, int d)
{
    return i == 0 ? lo : i == d ? hi : lo + (hi - lo) * i / d;
}

typedef struct keyed_vertex {
    float p[3];
    uint32_t index;
} keyed_vertex;

static int compare_positions(const void *pa, const void *pb)
{
    const keyed_vertex *a = pa, *b = pb;
    for (int k = 0; k < 3; k++)
        if (a->p[k] != b->p[k])
            return a->p[k] < b->p[k] ? -1 : 1;
    return 0;
}

/* Merges vertices with identical positions (exact); returns a new mesh. */
static mf_mesh *weld(const mf_mesh *mesh)
{
    uint32_t n = mesh->vertex_count;
    keyed_vertex *order = malloc((size_t)n * sizeof *order + 1);
    uint32_t *remap = malloc((size_t)n * sizeof *remap + 1);
    mf_mesh *out = NULL;
    if (!order || !remap)
        goto done;
    for (uint32_t i = 0; i < n; i++) {
        memcpy(order[i].p, mesh->positions + 3 * (size_t)i, sizeof order[i].p);
        order[i].index = i;
    }
    qsort(order, n, sizeof *order, compare_positions);
    uint32_t unique = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (i == 0 || compare_positions(&order[i - 1], &order[i]) != 0)
            unique++;
        remap[order[i].index] = unique - 1;
    }
    out = new_mesh(unique, mesh->triangle_count);
    if (!out)
        goto done;
    for (uint32_t i = 0; i < n; i++)
        memcpy(out->positions + 3 * (size_t)remap[i], mesh->positions + 3 * (size_t)i, 3 * sizeof(float));
    for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
        out->triangles[i] = remap[mesh->triangles[i]];
done:
    free(order);
    free(remap);
    return out;
}

mf_mesh *mf_shape_box(const double min[3], const double max[3], int divisions)
{
    int d = divisions < 1 ? 1 : divisions;
    uint32_t per_face = (uint32_t)((d + 1) * (d + 1));
    mf_mesh *raw = new_mesh(6 * per_face, (uint32_t)(12 * d * d));
    if (!raw)
        return NULL;
    uint32_t t = 0;
    for (int face = 0; face < 6; face++) {
        int a = face / 2, high = face % 2;
        int b = (a + 1) % 3, c = (a + 2) % 3;
        uint32_t base = (uint32_t)face * per_face;
        for (int j = 0; j <= d; j++)
            for (int i = 0; i <= d; i++) {
                double p[3];
                p[a] = high ? max[a] : min[a];
                p[b] = lattice(min[b], max[b], i, d);
                p[c] = lattice(min[c], max[c], j, d);
                set_vertex(raw, base + (uint32_t)(j * (d + 1) + i), p[0], p[1], p[2]);
            }
        for (int j = 0; j < d; j++)
            for (int i = 0; i < d; i++) {
                uint32_t v00 = base + (uint32_t)(j * (d + 1) + i), v10 = v00 + 1;
                uint32_t v01 = v00 + (uint32_t)(d + 1), v11 = v01 + 1;
                /* (b, c) quads face +a (b x c = a); reversed on the low face. */
                if (high) {
                    set_triangle(raw, t++, v00, v10, v11);
                    set_triangle(raw, t++, v00, v11, v01);
                } else {
                    set_triangle(raw, t++, v00, v11, v10);
                    set_triangle(raw, t++, v00, v01, v11);
                }
            }
    }
    mf_mesh *out = weld(raw);
    mf_mesh_free(raw);
    return out;
}

mf_mesh *mf_shape_uv_sphere(const double centre[3], double radius, int slices, int stacks)
{
    if (slices < 3 || stacks < 2)
        return NULL;
    uint32_t rings = (uint32_t)(stacks - 1), s = (uint32_t)slices;
    mf_mesh *m = new_mesh(2 + rings * s, 2 * s * (uint32_t)(stacks - 1));
    if (!m)
        return NULL;
    set_vertex(m, 0, centre[0], centre[1], centre[2] + radius);
    for (uint32_t r = 0; r < rings; r++) {
        double theta = SHAPES_PI * (r + 1) / stacks;
        for (uint32_t i = 0; i < s; i++) {
            double phi = 2 * SHAPES_PI * i / slices;
            set_vertex(m, 1 + r * s + i, centre[0] + radius * sin(theta) * cos(phi),
                       centre[1] + radius * sin(theta) * sin(phi), centre[2] + radius * cos(theta));
        }
    }
    uint32_t south = 1 + rings * s, t = 0;
    set_vertex(m, south, centre[0], centre[1], centre[2] - radius);
    for (uint32_t i = 0; i < s; i++) {
        uint32_t i1 = (i + 1) % s;
        set_triangle(m, t++, 0, 1 + i, 1 + i1);
        for (uint32_t r = 0; r + 1 < rings; r++) {
            uint32_t a = 1 + r * s + i, b = 1 + (r + 1) * s + i, c = 1 + (r + 1) * s + i1, d = 1 + r * s + i1;
            set_triangle(m, t++, a, b, c);
            set_triangle(m, t++, a, c, d);
        }
        set_triangle(m, t++, 1 + (rings - 1) * s + i, south, 1 + (rings - 1) * s + i1);
    }
    return m;
}

mf_mesh *mf_shape_ico_sphere(const double centre[3], double radius, int subdivisions)
{
    static const double g = 1.6180339887498948482;
    static const double corners[12][3] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                                          {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    static const uint32_t faces[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                          {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                          {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                          {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    mf_mesh *m = new_mesh(12, 20);
    if (!m)
        return NULL;
    for (uint32_t i = 0; i < 12; i++)
        set_vertex(m, i, corners[i][0], corners[i][1], corners[i][2]);
    for (uint32_t t = 0; t < 20; t++)
        set_triangle(m, t, faces[t][0], faces[t][1], faces[t][2]);
    for (int s = 0; s < subdivisions && m; s++) {
        mf_mesh *finer = mf_shape_subdivide(m);
        mf_mesh_free(m);
        m = finer;
    }
    if (!m)
        return NULL;
    for (uint32_t i = 0; i < m->vertex_count; i++) {
        float *p = m->positions + 3 * (size_t)i;
        double len = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
        set_vertex(m, i, centre[0] + radius * p[0] / len, centre[1] + radius * p[1] / len,
                   centre[2] + radius * p[2] / len);
    }
    return m;
}

mf_mesh *mf_shape_torus(const double centre[3], double major_radius, double minor_radius, int major_segments,
                        int minor_segments)
{
    if (major_segments < 3 || minor_segments < 3)
        return NULL;
    uint32_t nu = (uint32_t)major_segments, nv = (uint32_t)minor_segments;
    mf_mesh *m = new_mesh(nu * nv, 2 * nu * nv);
    if (!m)
        return NULL;
    for (uint32_t i = 0; i < nu; i++) {
        double u = 2 * SHAPES_PI * i / nu;
        for (uint32_t j = 0; j < nv; j++) {
            double v = 2 * SHAPES_PI * j / nv, ring = major_radius + minor_radius * cos(v);
            set_vertex(m, i * nv + j, centre[0] + ring * cos(u), centre[1] + ring * sin(u),
                       centre[2] + minor_radius * sin(v));
        }
    }
    uint32_t t = 0;
    for (uint32_t i = 0; i < nu; i++)
        for (uint32_t j = 0; j < nv; j++) {
            uint32_t i1 = (i + 1) % nu, j1 = (j + 1) % nv;
            uint32_t a = i * nv + j, b = i1 * nv + j, c = i1 * nv + j1, d = i * nv + j1;
            set_triangle(m, t++, a, b, c);
            set_triangle(m, t++, a, c, d);
        }
    return m;
}

mf_mesh *mf_shape_sheet(const double corner[3], const double edge_u[3], const double edge_v[3], int divisions,
                        double wave)
{
    int d = divisions < 1 ? 1 : divisions;
    uint32_t side = (uint32_t)d + 1;
    mf_mesh *m = new_mesh(side * side, (uint32_t)(2 * d * d));
    if (!m)
        return NULL;
    double n[3] = {edge_u[1] * edge_v[2] - edge_u[2] * edge_v[1], edge_u[2] * edge_v[0] - edge_u[0] * edge_v[2],
                   edge_u[0] * edge_v[1] - edge_u[1] * edge_v[0]};
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (uint32_t j = 0; j < side; j++)
        for (uint32_t i = 0; i < side; i++) {
            double s = (double)i / d, t = (double)j / d, h = wave * sin(SHAPES_PI * s) * sin(SHAPES_PI * t) / len;
            double p[3];
            for (int a = 0; a < 3; a++)
                p[a] = corner[a] + s * edge_u[a] + t * edge_v[a] + h * n[a];
            set_vertex(m, j * side + i, p[0], p[1], p[2]);
        }
    uint32_t t = 0;
    for (uint32_t j = 0; j < (uint32_t)d; j++)
        for (uint32_t i = 0; i < (uint32_t)d; i++) {
            uint32_t a = j * side + i, b = a + 1, c = a + side + 1, e = a + side;
            set_triangle(m, t++, a, b, c);
            set_triangle(m, t++, a, c, e);
        }
    return m;
}

mf_mesh *mf_shape_merge(const mf_mesh *a, const mf_mesh *b)
{
    mf_mesh *m = new_mesh(a->vertex_count + b->vertex_count, a->triangle_count + b->triangle_count);
    if (!m)
        return NULL;
    memcpy(m->positions, a->positions, 3 * (size_t)a->vertex_count * sizeof(float));
    memcpy(m->positions + 3 * (size_t)a->vertex_count, b->positions, 3 * (size_t)b->vertex_count * sizeof(float));
    memcpy(m->triangles, a->triangles, 3 * (size_t)a->triangle_count * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * (size_t)b->triangle_count; i++)
        m->triangles[3 * (size_t)a->triangle_count + i] = b->triangles[i] + a->vertex_count;
    return m;
}

/* Open-addressing map from an undirected edge to its midpoint vertex. */
typedef struct edge_map {
    uint64_t *keys;
    uint32_t *values;
    size_t mask;
} edge_map;

static uint32_t midpoint(edge_map *map, mf_mesh *m, uint32_t *next, uint32_t a, uint32_t b)
{
    uint64_t lo = a < b ? a : b, hi = a < b ? b : a, key = (lo << 32 | hi) + 1;
    size_t slot = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 20) & map->mask;
    while (map->keys[slot] && map->keys[slot] != key)
        slot = (slot + 1) & map->mask;
    if (map->keys[slot])
        return map->values[slot];
    map->keys[slot] = key;
    map->values[slot] = *next;
    const float *pa = m->positions + 3 * (size_t)a, *pb = m->positions + 3 * (size_t)b;
    float *p = m->positions + 3 * (size_t)*next;
    for (int k = 0; k < 3; k++)
        p[k] = (float)(0.5 * ((double)pa[k] + (double)pb[k]));
    return (*next)++;
}

mf_mesh *mf_shape_subdivide(const mf_mesh *mesh)
{
    size_t edges_max = 3 * (size_t)mesh->triangle_count;
    mf_mesh *m = new_mesh(mesh->vertex_count + (uint32_t)edges_max, 4 * mesh->triangle_count);
    size_t size = 1;
    while (size < 2 * edges_max + 2)
        size *= 2;
    edge_map map = {calloc(size, sizeof(uint64_t)), malloc(size * sizeof(uint32_t)), size - 1};
    if (!m || !map.keys || !map.values) {
        mf_mesh_free(m);
        m = NULL;
        goto done;
    }
    memcpy(m->positions, mesh->positions, 3 * (size_t)mesh->vertex_count * sizeof(float));
    uint32_t next = mesh->vertex_count;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *v = mesh->triangles + 3 * (size_t)t;
        uint32_t ab = midpoint(&map, m, &next, v[0], v[1]);
        uint32_t bc = midpoint(&map, m, &next, v[1], v[2]);
        uint32_t ca = midpoint(&map, m, &next, v[2], v[0]);
        set_triangle(m, 4 * t, v[0], ab, ca);
        set_triangle(m, 4 * t + 1, ab, v[1], bc);
        set_triangle(m, 4 * t + 2, ca, bc, v[2]);
        set_triangle(m, 4 * t + 3, ab, bc, ca);
    }
    m->vertex_count = next; /* the arrays stay larger than needed; harmless */
done:
    free(map.keys);
    free(map.values);
    return m;
}

mf_mesh *mf_shape_split_centroids(const mf_mesh *mesh)
{
    mf_mesh *m = new_mesh(mesh->vertex_count + mesh->triangle_count, 3 * mesh->triangle_count);
    if (!m)
        return NULL;
    memcpy(m->positions, mesh->positions, 3 * (size_t)mesh->vertex_count * sizeof(float));
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *v = mesh->triangles + 3 * (size_t)t;
        uint32_t c = mesh->vertex_count + t;
        double p[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++)
                p[a] += mesh->positions[3 * (size_t)v[k] + a] / 3.0;
        set_vertex(m, c, p[0], p[1], p[2]);
        set_triangle(m, 3 * t, v[0], v[1], c);
        set_triangle(m, 3 * t + 1, v[1], v[2], c);
        set_triangle(m, 3 * t + 2, v[2], v[0], c);
    }
    return m;
}

mf_mesh *mf_shape_remove_triangle(const mf_mesh *mesh, uint32_t triangle)
{
    mf_mesh *m = new_mesh(mesh->vertex_count, mesh->triangle_count - 1);
    if (!m)
        return NULL;
    memcpy(m->positions, mesh->positions, 3 * (size_t)mesh->vertex_count * sizeof(float));
    size_t before = 3 * (size_t)triangle, after = 3 * ((size_t)mesh->triangle_count - triangle - 1);
    memcpy(m->triangles, mesh->triangles, before * sizeof(uint32_t));
    memcpy(m->triangles + before, mesh->triangles + before + 3, after * sizeof(uint32_t));
    return m;
}

mf_mesh *mf_shape_duplicate_shell(const mf_mesh *mesh)
{
    mf_mesh *m = mf_shape_merge(mesh, mesh);
    if (!m)
        return NULL;
    uint32_t *second = m->triangles + 3 * (size_t)mesh->triangle_count;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        uint32_t *v = second + 3 * (size_t)t, first = v[0];
        v[0] = v[1];
        v[1] = v[2];
        v[2] = first;
    }
    return m;
}

mf_mesh *mf_shape_transform(const mf_mesh *mesh, const double scale[3], const double offset[3])
{
    mf_mesh *m = NULL;
    if (mf_mesh_copy(mesh, &m, NULL) != MF_OK)
        return NULL;
    for (uint32_t i = 0; i < m->vertex_count; i++)
        for (int a = 0; a < 3; a++) {
            float *p = m->positions + 3 * (size_t)i + a;
            *p = (float)((double)*p * scale[a] + offset[a]);
        }
    return m;
}

double mf_shape_signed_volume(const mf_mesh *mesh)
{
    double volume = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const float *p[3];
        for (int c = 0; c < 3; c++)
            p[c] = mesh->positions + 3 * (size_t)mesh->triangles[3 * (size_t)t + c];
        double cx = (double)p[1][1] * p[2][2] - (double)p[1][2] * p[2][1];
        double cy = (double)p[1][2] * p[2][0] - (double)p[1][0] * p[2][2];
        double cz = (double)p[1][0] * p[2][1] - (double)p[1][1] * p[2][0];
        volume += (p[0][0] * cx + p[0][1] * cy + p[0][2] * cz) / 6.0;
    }
    return volume;
}

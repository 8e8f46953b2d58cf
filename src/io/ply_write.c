/* PLY writer (Stanford polygon file format, Greg Turk 1994): ascii,
 * binary_little_endian and binary_big_endian, float x/y/z, uchar
 * red/green/blue when the mesh has colours, uchar/int vertex_indices. */
#include <inttypes.h>
#include <string.h>

#include "io/mesh_formats.h"

static void store_u32(uint8_t *p, uint32_t v, int big_endian)
{
    for (int i = 0; i < 4; i++)
        p[big_endian ? 3 - i : i] = (uint8_t)(v >> (8 * i));
}

static void store_float(uint8_t *p, float f, int big_endian)
{
    uint32_t bits;
    memcpy(&bits, &f, 4);
    store_u32(p, bits, big_endian);
}

static void write_header(FILE *file, const mf_mesh *mesh, const char *encoding)
{
    fprintf(file, "ply\nformat %s 1.0\ncomment written by midframe %s\n", encoding, mf_version_string());
    fprintf(file, "element vertex %u\nproperty float x\nproperty float y\nproperty float z\n", mesh->vertex_count);
    if (mesh->colors)
        fputs("property uchar red\nproperty uchar green\nproperty uchar blue\n", file);
    /* A point cloud (no triangles) gets no face element at all. */
    if (mesh->triangle_count)
        fprintf(file, "element face %u\nproperty list uchar %s vertex_indices\n", mesh->triangle_count,
                mesh->vertex_count > INT32_MAX ? "uint" : "int");
    fputs("end_header\n", file);
}

static void write_binary_body(FILE *file, const mf_mesh *mesh, int big_endian)
{
    enum { CHUNK = 4096 };
    uint8_t buffer[CHUNK * 15];
    size_t used = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        uint8_t *out = buffer + used;
        store_float(out, p[0], big_endian);
        store_float(out + 4, p[1], big_endian);
        store_float(out + 8, p[2], big_endian);
        used += 12;
        if (mesh->colors) {
            memcpy(buffer + used, mesh->colors + 3 * (size_t)v, 3);
            used += 3;
        }
        if (used > sizeof buffer - 15) {
            fwrite(buffer, 1, used, file);
            used = 0;
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        uint8_t *out = buffer + used;
        out[0] = 3;
        store_u32(out + 1, tri[0], big_endian);
        store_u32(out + 5, tri[1], big_endian);
        store_u32(out + 9, tri[2], big_endian);
        used += 13;
        if (used > sizeof buffer - 15) {
            fwrite(buffer, 1, used, file);
            used = 0;
        }
    }
    if (used)
        fwrite(buffer, 1, used, file);
}

static void write_ascii_body(FILE *file, const mf_mesh *mesh)
{
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        /* %.9g round-trips every float exactly. */
        if (mesh->colors) {
            const uint8_t *c = mesh->colors + 3 * (size_t)v;
            fprintf(file, "%.9g %.9g %.9g %u %u %u\n", p[0], p[1], p[2], c[0], c[1], c[2]);
        } else {
            fprintf(file, "%.9g %.9g %.9g\n", p[0], p[1], p[2]);
        }
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        fprintf(file, "3 %u %u %u\n", tri[0], tri[1], tri[2]);
    }
}

mf_status mf__ply_write(FILE *file, const mf_mesh *mesh, mf_mesh_format format, const char *name, mf_error *err)
{
    (void)name;
    (void)err;
    if (format == MF_MESH_FORMAT_PLY_ASCII) {
        write_header(file, mesh, "ascii");
        write_ascii_body(file, mesh);
    } else {
        int big_endian = format == MF_MESH_FORMAT_PLY_BIG_ENDIAN;
        write_header(file, mesh, big_endian ? "binary_big_endian" : "binary_little_endian");
        write_binary_body(file, mesh, big_endian);
    }
    return MF_OK;
}

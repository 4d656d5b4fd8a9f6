/* tds_rd: the .3ds reader's own header, shared by its files only (not
 * part of tds.h's contract).
 *
 * Contract: the reader is split by chunk family: tds_read.c holds the core
 * (bounded primitive reads, chunk iteration, linking names, the entry
 * points), tds_mat.c the material chunks (colours, percentages, maps),
 * tds_obj.c the object chunks (meshes, cameras, lights, the MDATA block),
 * tds_kfdata.c the keyframer's chunks (nodes and tracks).  Every read is
 * bounds-checked against the end of the chunk that holds it (tds_need);
 * every error goes through r->e with the file's name and the byte offset,
 * and the first error wins.  All of it returns 0, or -1 with r->e set;
 * nothing prints. */
#ifndef TDS_RD_H
#define TDS_RD_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "mx.h"
#include "tds.h"
#include "tds_chunks.h"

/* the reader's state over one file */
typedef struct {
    const uint8_t *d;
    size_t size;
    const char *name;
    err_ctx *e;
    tds_file *f;
    uint8_t warned[8192]; /* one bit per chunk id: unknown id warned about */
    /* material names of face groups, resolved once the file is read */
    char (*gname)[TDS_NAME_MAX];
    int ngname;
    size_t capgname;
    size_t cap_mat, cap_mesh, cap_cam, cap_light, cap_node;
    int scanning; /* a first look over chunks that are read again: no warnings */
} tds_rdr;


/* one chunk: its id, where its header starts, where its data starts and
 * where it ends (the next sibling's header) */
typedef struct {
    uint16_t id;
    size_t at, body, end;
} tds_chunk;

/* an id that tds_chunks.h lacks: warned about once per file */
void tds_skip_chunk(tds_rdr *r, uint16_t id, size_t at);

/* bounded reads: n bytes at pos must lie before end (tds_need); the rd*
 * functions read at *pos and move it past what they read.  tds_rdf and
 * tds_rdvec refuse a float that is not finite or beyond 1e15 (MAX_COORD);
 * tds_rdstr reads a NUL-ended string, cut (with a warning) to cap - 1. */
int tds_need(tds_rdr *r, size_t pos, size_t end, size_t n, const char *what);
uint16_t tds_get16(const tds_rdr *r, size_t p);
uint32_t tds_get32(const tds_rdr *r, size_t p);
int tds_rd16(tds_rdr *r, size_t *pos, size_t end, uint16_t *v, const char *what);
int tds_rd32(tds_rdr *r, size_t *pos, size_t end, uint32_t *v, const char *what);
int tds_rdf(tds_rdr *r, size_t *pos, size_t end, double *v, const char *what);
int tds_rdvec(tds_rdr *r, size_t *pos, size_t end, mx_vec3 *v, const char *what);
int tds_rdstr(tds_rdr *r, size_t *pos, size_t end, char *out, size_t cap, const char *what);

/* Next chunk in [*pos, end): 1 when one was found, 0 at the end, -1 on
 * damage; a chunk is at least its header, so every walk ends */
int tds_next_chunk(tds_rdr *r, size_t *pos, size_t end, tds_chunk *c);
/* -1 when chunks nest deeper than the reader follows */
int tds_deep(tds_rdr *r, const tds_chunk *c, int depth);
/* arr (n elements of size bytes, *cap of room) grown to hold n + 1, the
 * new elements zeroed; NULL with the error set when memory runs out */
void *tds_grow(tds_rdr *r, void *arr, int n, size_t *cap, size_t size);

/* the chunk families: a colour chunk (tds_mat.c), a material block
 * (tds_mat.c), the MDATA block (tds_obj.c), the KFDATA block
 * (tds_kfdata.c) */
int tds_read_color(tds_rdr *r, const tds_chunk *pc, int depth, double rgb[3]);
int tds_read_material(tds_rdr *r, const tds_chunk *pc, int depth);
int tds_read_mdata(tds_rdr *r, const tds_chunk *pc, int depth);
int tds_read_kfdata(tds_rdr *r, const tds_chunk *pc, int depth);

#endif

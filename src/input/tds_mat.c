/* The .3ds reader's material chunks (tds_rd.h): colours, percentages,
 * texture maps, materials. */
#include "tds_rd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- colours and percentages ---------------------------------------- */

/* A colour chunk's sub-chunks: the gamma-corrected (linear) forms 0x0012 and
 * 0x0013 win over 0x0011 and 0x0010 when both are present, as in lib3ds. */
int tds_read_color(tds_rdr *r, const tds_chunk *pc, int depth, double rgb[3])
{
    size_t pos = pc->body;
    tds_chunk c;
    int k, have_lin = 0, found = 0;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        double v[3];
        int i;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_COLOR_F:
        case TDS_LIN_COLOR_F:
            for (i = 0; i < 3; i++)
                if (tds_rdf(r, &p, c.end, &v[i], "colour component"))
                    return -1;
            break;
        case TDS_COLOR_24:
        case TDS_LIN_COLOR_24:
            if (tds_need(r, p, c.end, 3, "24-bit colour"))
                return -1;
            for (i = 0; i < 3; i++)
                v[i] = r->d[p + i] / 255.0;
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
            continue;
        }
        if (c.id == TDS_LIN_COLOR_24 || c.id == TDS_LIN_COLOR_F) {
            have_lin = 1;
        } else if (have_lin) {
            continue;
        }
        for (i = 0; i < 3; i++)
            rgb[i] = v[i];
        found = 1;
    }
    if (k < 0)
        return -1;
    if (!found)
        err_warn(r->e, "%s: byte %zu: colour chunk 0x%04X holds no colour", r->name, pc->at,
                 pc->id);
    return 0;
}

/* 0x0030 (int percent) or 0x0031 (float percent), returned as a fraction */
static int read_pct(tds_rdr *r, const tds_chunk *pc, int depth, double *out)
{
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        if (tds_deep(r, &c, depth))
            return -1;
        if (c.id == TDS_INT_PERCENTAGE) {
            uint16_t v;
            if (tds_rd16(r, &p, c.end, &v, "percentage"))
                return -1;
            *out = (int16_t)v / 100.0;
        } else if (c.id == TDS_FLOAT_PERCENTAGE) {
            double v;
            if (tds_rdf(r, &p, c.end, &v, "percentage"))
                return -1;
            *out = v / 100.0;
        } else {
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

static int read_map(tds_rdr *r, const tds_chunk *pc, int depth, tds_map *m)
{
    size_t pos = pc->body;
    tds_chunk c;
    int k;
    m->present = 1;
    m->amount = 1.0;
    m->u_scale = m->v_scale = 1.0;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t p = c.body;
        uint16_t w;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_INT_PERCENTAGE:
            if (tds_rd16(r, &p, c.end, &w, "map amount"))
                return -1;
            m->amount = (int16_t)w / 100.0;
            break;
        case TDS_FLOAT_PERCENTAGE:
            if (tds_rdf(r, &p, c.end, &m->amount, "map amount"))
                return -1;
            m->amount /= 100.0;
            break;
        case TDS_MAT_MAPNAME:
            if (tds_rdstr(r, &p, c.end, m->file, sizeof m->file, "map file name"))
                return -1;
            break;
        case TDS_MAT_MAP_TILING:
            if (tds_rd16(r, &p, c.end, &w, "map tiling"))
                return -1;
            m->tiling = w;
            break;
        case TDS_MAT_MAP_TEXBLUR:
            if (tds_rdf(r, &p, c.end, &m->blur, "map blur"))
                return -1;
            break;
        case TDS_MAT_MAP_USCALE:
            if (tds_rdf(r, &p, c.end, &m->u_scale, "map u scale"))
                return -1;
            break;
        case TDS_MAT_MAP_VSCALE:
            if (tds_rdf(r, &p, c.end, &m->v_scale, "map v scale"))
                return -1;
            break;
        case TDS_MAT_MAP_UOFFSET:
            if (tds_rdf(r, &p, c.end, &m->u_offset, "map u offset"))
                return -1;
            break;
        case TDS_MAT_MAP_VOFFSET:
            if (tds_rdf(r, &p, c.end, &m->v_offset, "map v offset"))
                return -1;
            break;
        case TDS_MAT_MAP_ANG:
            if (tds_rdf(r, &p, c.end, &m->rotation, "map rotation"))
                return -1;
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    return k < 0 ? -1 : 0;
}

/* ---- materials ---------------------------------------------------------- */

int tds_read_material(tds_rdr *r, const tds_chunk *pc, int depth)
{
    tds_file *f = r->f;
    tds_material *m;
    size_t pos = pc->body;
    tds_chunk c;
    int k, have_selfpct = 0, selfflag = 0;
    void *p = tds_grow(r, f->materials, f->nmaterials, &r->cap_mat, sizeof *f->materials);
    if (!p)
        return -1;
    f->materials = p;
    m = &f->materials[f->nmaterials++];
    memset(m, 0, sizeof *m);
    /* 3D Studio's defaults for a new material */
    m->ambient[0] = m->ambient[1] = m->ambient[2] = 0.588235;
    m->diffuse[0] = m->diffuse[1] = m->diffuse[2] = 0.588235;
    m->specular[0] = m->specular[1] = m->specular[2] = 0.898039;
    while ((k = tds_next_chunk(r, &pos, pc->end, &c)) > 0) {
        size_t q = c.body;
        uint16_t w;
        if (tds_deep(r, &c, depth))
            return -1;
        switch (c.id) {
        case TDS_MAT_NAME:
            if (tds_rdstr(r, &q, c.end, m->name, sizeof m->name, "material name"))
                return -1;
            break;
        case TDS_MAT_AMBIENT:
            if (tds_read_color(r, &c, depth + 1, m->ambient))
                return -1;
            break;
        case TDS_MAT_DIFFUSE:
            if (tds_read_color(r, &c, depth + 1, m->diffuse))
                return -1;
            break;
        case TDS_MAT_SPECULAR:
            if (tds_read_color(r, &c, depth + 1, m->specular))
                return -1;
            break;
        case TDS_MAT_SHININESS:
            if (read_pct(r, &c, depth + 1, &m->shininess))
                return -1;
            break;
        case TDS_MAT_SHIN2PCT:
            if (read_pct(r, &c, depth + 1, &m->shin_strength))
                return -1;
            break;
        case TDS_MAT_TRANSPARENCY:
            if (read_pct(r, &c, depth + 1, &m->transparency))
                return -1;
            break;
        case TDS_MAT_SELF_ILLUM:
            selfflag = 1;
            break;
        case TDS_MAT_SELF_ILPCT:
            if (read_pct(r, &c, depth + 1, &m->self_illum))
                return -1;
            have_selfpct = 1;
            break;
        case TDS_MAT_TWO_SIDE:
            m->two_sided = 1;
            break;
        case TDS_MAT_SHADING:
            if (tds_rd16(r, &q, c.end, &w, "shading"))
                return -1;
            m->shading = w;
            break;
        case TDS_MAT_TEXMAP:
            if (read_map(r, &c, depth + 1, &m->tex1))
                return -1;
            break;
        case TDS_MAT_REFLMAP:
            if (read_map(r, &c, depth + 1, &m->refl))
                return -1;
            break;
        case TDS_MAT_SPECMAP:
        case TDS_MAT_OPACMAP:
        case TDS_MAT_BUMPMAP:
        case TDS_MAT_TEX2MAP:
        case TDS_MAT_SHINMAP:
        case TDS_MAT_SELFIMAP:
            if (read_map(r, &c, depth + 1,
                         c.id == TDS_MAT_SPECMAP   ? &m->spec
                         : c.id == TDS_MAT_OPACMAP ? &m->opac
                         : c.id == TDS_MAT_BUMPMAP ? &m->bump
                         : c.id == TDS_MAT_TEX2MAP ? &m->tex2
                         : c.id == TDS_MAT_SHINMAP ? &m->shin
                                                   : &m->selfi))
                return -1;
            break;
        case TDS_MAT_TEXMASK:
        case TDS_MAT_TEX2MASK:
        case TDS_MAT_OPACMASK:
        case TDS_MAT_BUMPMASK:
        case TDS_MAT_SHINMASK:
        case TDS_MAT_SPECMASK:
        case TDS_MAT_SELFIMASK:
        case TDS_MAT_REFLMASK:
            m->masks++;
            break;
        default:
            tds_skip_chunk(r, c.id, c.at);
        }
    }
    if (k < 0)
        return -1;
    if (selfflag && !have_selfpct)
        m->self_illum = 1.0;
    if (!m->name[0])
        err_warn(r->e, "%s: byte %zu: material without a name", r->name, pc->at);
    return 0;
}

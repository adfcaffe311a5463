/* driver_csv.c -- see driver_csv.h */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "driver_csv.h"

#define MAX_FIELDS 64

typedef struct {
    char *buf;
    size_t cap;
} LineBuf;

/* Read one line (without the newline) of any length; returns 0 at EOF with
 * nothing read, 1 with a line, -1 when out of memory. */
static int read_line(FILE *f, LineBuf *lb)
{
    size_t len = 0;
    int ch, any = 0;
    while ((ch = fgetc(f)) != EOF) {
        any = 1;
        if (ch == '\n') break;
        if (len + 2 > lb->cap) {
            size_t cap = lb->cap ? 2 * lb->cap : 256;
            char *p = (char *)realloc(lb->buf, cap);
            if (!p) return -1;
            lb->buf = p;
            lb->cap = cap;
        }
        lb->buf[len++] = (char)ch;
    }
    if (!any) return 0;
    if (!lb->buf) {
        lb->buf = (char *)malloc(256);
        if (!lb->buf) return -1;
        lb->cap = 256;
    }
    if (len > 0 && lb->buf[len - 1] == '\r') len--;
    lb->buf[len] = '\0';
    return 1;
}

static char *trim(char *s)
{
    char *e;
    while (*s && isspace((unsigned char)*s)) s++;
    e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) *--e = '\0';
    return s;
}

/* Split s in place at commas; returns the number of fields (at most max,
 * or max + 1 to tell that there were more). */
static int split(char *s, char **fields, int max)
{
    int n = 0;
    char *p = s;
    for (;;) {
        char *comma = strchr(p, ',');
        if (n == max) return max + 1;
        if (comma) *comma = '\0';
        fields[n++] = trim(p);
        if (!comma) break;
        p = comma + 1;
    }
    return n;
}

static int blank_or_comment(const char *s)
{
    while (*s && isspace((unsigned char)*s)) s++;
    return *s == '\0' || *s == '#';
}

void drv_csv_free(DrvTable *t)
{
    int j;
    for (j = 0; j < DRV_CSV_MAX_COLS; j++) {
        free(t->col[j]);
        t->col[j] = NULL;
    }
    free(t->row_line);
    t->row_line = NULL;
    memset(t->present, 0, sizeof t->present);
    t->nrows = 0;
    t->ncols = 0;
}

static int fail(FILE *f, LineBuf *lb, DrvTable *t, char *err, size_t errlen, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;

static int fail(FILE *f, LineBuf *lb, DrvTable *t, char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
    if (f) fclose(f);
    free(lb->buf);
    lb->buf = NULL;
    drv_csv_free(t);
    return -1;
}

static int grow(DrvTable *t, int *cap)
{
    int j, ncap = *cap ? 2 * *cap : 64;
    int *rl = (int *)realloc(t->row_line, (size_t)ncap * sizeof *rl);
    if (!rl) return -1;
    t->row_line = rl;
    for (j = 0; j < t->ncols; j++) {
        double *p = (double *)realloc(t->col[j], (size_t)ncap * sizeof *p);
        if (!p) return -1;
        t->col[j] = p;
    }
    *cap = ncap;
    return 0;
}

int drv_csv_load(const char *path, const char *const *names, int ncols, DrvTable *t, char *err,
                 size_t errlen)
{
    return drv_csv_load_optional(path, names, ncols, ncols, t, err, errlen);
}

int drv_csv_load_optional(const char *path, const char *const *names, int ncols, int nrequired, DrvTable *t,
                          char *err, size_t errlen)
{
    FILE *f;
    LineBuf lb = {NULL, 0};
    char *fields[MAX_FIELDS + 1];
    int index[DRV_CSV_MAX_COLS];
    int nfields = 0, lineno = 0, cap = 0, j, k, r;

    drv_csv_free(t);
    if (ncols < 1 || ncols > DRV_CSV_MAX_COLS || nrequired < 1 || nrequired > ncols)
        return fail(NULL, &lb, t, err, errlen, "internal: %d columns (%d required) asked for", ncols,
                    nrequired);
    f = fopen(path, "r");
    if (!f) return fail(NULL, &lb, t, err, errlen, "cannot open the file (%s)", strerror(errno));

    /* header */
    do {
        r = read_line(f, &lb);
        lineno++;
        if (r < 0) return fail(f, &lb, t, err, errlen, "line %d: out of memory", lineno);
        if (r == 0) return fail(f, &lb, t, err, errlen, "the file is empty (no header line)");
    } while (blank_or_comment(lb.buf));
    nfields = split(lb.buf, fields, MAX_FIELDS);
    if (nfields > MAX_FIELDS)
        return fail(f, &lb, t, err, errlen, "line %d (header): more than %d columns", lineno,
                    MAX_FIELDS);
    for (j = 0; j < ncols; j++) {
        index[j] = -1;
        for (k = 0; k < nfields; k++) {
            if (strcmp(fields[k], names[j]) == 0) {
                if (index[j] >= 0)
                    return fail(f, &lb, t, err, errlen,
                                "line %d (header): column '%s' appears twice", lineno, names[j]);
                index[j] = k;
            }
        }
        t->present[j] = index[j] >= 0;
        if (index[j] < 0 && j >= nrequired) continue;     /* optional: reads as 0 */
        if (index[j] < 0) {
            char want[256];
            size_t used = 0;
            int q;
            want[0] = '\0';
            for (q = 0; q < nrequired && used < sizeof want; q++)
                used += (size_t)snprintf(want + used, sizeof want - used, "%s%s", q ? "," : "",
                                         names[q]);
            return fail(f, &lb, t, err, errlen,
                        "line %d (header): column '%s' is missing (the header must name the "
                        "columns %s)", lineno, names[j], want);
        }
    }
    t->ncols = ncols;

    /* rows */
    for (;;) {
        int n;
        r = read_line(f, &lb);
        lineno++;
        if (r < 0) return fail(f, &lb, t, err, errlen, "line %d: out of memory", lineno);
        if (r == 0) break;
        if (blank_or_comment(lb.buf)) continue;
        n = split(lb.buf, fields, MAX_FIELDS);
        if (n != nfields)
            return fail(f, &lb, t, err, errlen, "line %d: %d cells where the header has %d",
                        lineno, n > MAX_FIELDS ? MAX_FIELDS + 1 : n, nfields);
        if (t->nrows == cap && grow(t, &cap) != 0)
            return fail(f, &lb, t, err, errlen, "line %d: out of memory", lineno);
        for (j = 0; j < ncols; j++) {
            const char *cell;
            char *end;
            double v;
            if (index[j] < 0) {
                t->col[j][t->nrows] = 0.0;
                continue;
            }
            cell = fields[index[j]];
            errno = 0;
            v = strtod(cell, &end);
            if (cell[0] == '\0')
                return fail(f, &lb, t, err, errlen, "line %d, column '%s': the cell is empty",
                            lineno, names[j]);
            if (*end != '\0' || end == cell)
                return fail(f, &lb, t, err, errlen, "line %d, column '%s': '%s' is not a number",
                            lineno, names[j], cell);
            if (!isfinite(v) || errno == ERANGE)
                return fail(f, &lb, t, err, errlen,
                            "line %d, column '%s': '%s' is not a finite number", lineno, names[j],
                            cell);
            t->col[j][t->nrows] = v;
        }
        t->row_line[t->nrows] = lineno;
        t->nrows++;
    }
    if (t->nrows == 0) return fail(f, &lb, t, err, errlen, "no data rows after the header");
    fclose(f);
    free(lb.buf);
    return 0;
}

int drv_csv_check_increasing(const DrvTable *t, int j, const char *name, char *err, size_t errlen)
{
    int k;
    for (k = 1; k < t->nrows; k++) {
        if (!(t->col[j][k] > t->col[j][k - 1])) {
            snprintf(err, errlen,
                     "line %d, column '%s': %.10g does not increase on the previous row's %.10g "
                     "(must be strictly increasing)", t->row_line[k], name, t->col[j][k],
                     t->col[j][k - 1]);
            return -1;
        }
    }
    return 0;
}

int drv_csv_check_range(const DrvTable *t, int j, const char *name, double lo, double hi, char *err,
                        size_t errlen)
{
    int k;
    for (k = 0; k < t->nrows; k++) {
        double v = t->col[j][k];
        if (v < lo || v > hi) {
            snprintf(err, errlen, "line %d, column '%s': %.10g is outside [%g, %g]",
                     t->row_line[k], name, v, lo, hi);
            return -1;
        }
    }
    return 0;
}

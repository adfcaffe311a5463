/* driver_csv.h -- numeric CSV tables for the Driver FMU: a header line of
 * column names, then rows of plain numbers separated by commas.  Blank lines
 * and lines starting with '#' are skipped; spaces around cells are ignored;
 * columns not asked for are ignored.  Every failure is reported as a message
 * naming the line (and the column), never by printing or exiting. */
#ifndef DRIVER_CSV_H
#define DRIVER_CSV_H

#include <stddef.h>

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define DRV_CSV_MAX_COLS 8

typedef struct {
    int nrows;                       /* rows of data */
    int ncols;                       /* columns kept (those asked for, in that order) */
    double *col[DRV_CSV_MAX_COLS];   /* col[j][k]: column j at row k (malloc'd) */
    int present[DRV_CSV_MAX_COLS];   /* 0 for an optional column the file does not have (read as 0) */
    int *row_line;                   /* file line number of each row (malloc'd) */
} DrvTable;

/* Read the columns `names[0..ncols-1]` of the CSV file `path` into t (which
 * must be zero-initialised or freed).  Returns 0 on success; otherwise frees
 * whatever it allocated, writes a message into err (size errlen, e.g.
 * "line 3, column 'vx_target': 'abc' is not a number") and returns -1. */
int drv_csv_load(const char *path, const char *const *names, int ncols, DrvTable *t, char *err,
                 size_t errlen);

/* As drv_csv_load, but only the first nrequired columns must be in the file;
 * an optional column (j >= nrequired) that is missing reads as 0 in every row
 * and has present[j] == 0. */
int drv_csv_load_optional(const char *path, const char *const *names, int ncols, int nrequired, DrvTable *t,
                          char *err, size_t errlen);

/* Check that column j is strictly increasing; on failure write a message
 * naming the line into err and return -1. */
int drv_csv_check_increasing(const DrvTable *t, int j, const char *name, char *err, size_t errlen);

/* Check that column j lies in [lo, hi]; on failure write a message naming the
 * line into err and return -1. */
int drv_csv_check_range(const DrvTable *t, int j, const char *name, double lo, double hi, char *err,
                        size_t errlen);

/* Free the columns; safe on a zero-initialised or already freed table. */
void drv_csv_free(DrvTable *t);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif

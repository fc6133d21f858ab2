/* mat_formats.c -- the write time of one Test 1-sized results set (35 double
 * columns of 200 001 rows, 56 MB) as MAT v5 uncompressed, MAT v7.3 (HDF5)
 * uncompressed and MAT v5 zlib, through libmatio, to decide whether a v7.3
 * option pays (bench/README.md).  Built and run by `bench/output.sh
 * --formats`; prints one line per format: seconds (best of N) and bytes.
 *   usage: mat_formats DIR [N]
 */
#include <matio.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <time.h>

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: mat_formats DIR [N]\n");
    return 2;
  }
  const int reps = argc > 2 ? atoi(argv[2]) : 3;
  enum { NCOL = 35 };
  const size_t n = 200001;
  double* d = malloc(sizeof(double) * n * NCOL);
  if (!d) return 1;
  /* smooth signals with noise in the low digits, like a simulation's */
  for (size_t k = 0; k < NCOL; ++k)
    for (size_t i = 0; i < n; ++i)
      d[k * n + i] = 300.0 + 20.0 * sin(1e-4 * (double)i * (double)(k + 1)) + 1e-9 * (double)(i % 97);
  const struct {
    const char* name;
    enum mat_ft ver;
    enum matio_compression z;
  } f[] = {{"v5", MAT_FT_MAT5, MAT_COMPRESSION_NONE},
           {"v7.3", MAT_FT_MAT73, MAT_COMPRESSION_NONE},
           {"v5+zlib", MAT_FT_MAT5, MAT_COMPRESSION_ZLIB}};
  for (size_t j = 0; j < sizeof f / sizeof f[0]; ++j) {
    char path[4096];
    snprintf(path, sizeof path, "%s/fmt_%zu.mat", argv[1], j);
    double best = INFINITY;
    for (int r = 0; r < reps; ++r) {
      const double t0 = now_s();
      mat_t* m = Mat_CreateVer(path, NULL, f[j].ver);
      if (!m) {
        printf("%-8s cannot create (this libmatio has no %s support)\n", f[j].name, f[j].name);
        break;
      }
      for (int k = 0; k < NCOL; ++k) {
        char name[16];
        snprintf(name, sizeof name, "c%d", k);
        size_t dims[2] = {n, 1};
        matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, d + (size_t)k * n,
                                    MAT_F_DONT_COPY_DATA);
        Mat_VarWrite(m, v, f[j].z);
        Mat_VarFree(v);
      }
      Mat_Close(m);
      const double dt = now_s() - t0;
      if (dt < best) best = dt;
    }
    struct stat st;
    if (isfinite(best) && stat(path, &st) == 0)
      printf("%-8s %7.3f s  %10lld bytes\n", f[j].name, best, (long long)st.st_size);
    remove(path);
  }
  free(d);
  return 0;
}

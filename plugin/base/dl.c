/* dl.c -- a shared library opened at its first use (dlopen), for the
 * libraries only one feature needs: libmatio (MAT files) and libmicrohttpd
 * (the bench console).  Linked normally, they and what they bring (HDF5,
 * curl, GnuTLS: 40 of the program's 64 libraries) cost every start of the
 * program about 16 ms of the dynamic loader's work; opened here, only a run
 * that writes a MAT file or serves --view pays it.  The stubs that call
 * through this are in plugin/dl/. */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>

#include "ht_base.h"

static pthread_mutex_t g_dl_lock = PTHREAD_MUTEX_INITIALIZER;

/* Opens the library once; on failure says once on stderr which library,
 * which feature needs it and why it did not load.  Called with g_dl_lock. */
static int dl_open_locked(ht_dl_lib* lib) {
  if (!lib->tried) {
    lib->tried = 1;
    lib->handle = dlopen(lib->soname, RTLD_NOW | RTLD_LOCAL);
    if (!lib->handle) {
      const char* why = dlerror();
      fprintf(stderr, "hydrotherm: %s needs %s, which could not be loaded: %s\n", lib->feature, lib->soname,
              why ? why : "unknown error");
    }
  }
  return lib->handle != NULL;
}

int ht_dl_open(ht_dl_lib* lib) {
  pthread_mutex_lock(&g_dl_lock);
  const int ok = dl_open_locked(lib);
  pthread_mutex_unlock(&g_dl_lock);
  return ok;
}

void* ht_dl_sym(ht_dl_lib* lib, const char* name) {
  void* f = NULL;
  pthread_mutex_lock(&g_dl_lock);
  if (dl_open_locked(lib)) {
    f = dlsym(lib->handle, name);
    if (!f) fprintf(stderr, "hydrotherm: %s: %s has no function %s\n", lib->feature, lib->soname, name);
  }
  pthread_mutex_unlock(&g_dl_lock);
  return f;
}

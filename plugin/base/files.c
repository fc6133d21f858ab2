/* files.c -- the rules for input files, output files and names
 * (hydrotherm_files.h). */
#define _GNU_SOURCE /* O_CLOEXEC, getline */
#include "hydrotherm/hydrotherm_files.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hydrotherm/hydrotherm_base.h"
#include "ht_base.h"

/*------------------------------------------------------------ noted inputs */

enum { MAX_NOTED = 512 };
typedef struct noted {
  dev_t dev;
  ino_t ino;
  char what[64];
  char path[512];
} noted;
static noted g_noted[MAX_NOTED];
static int g_nnoted = 0;
static pthread_mutex_t g_noted_lock = PTHREAD_MUTEX_INITIALIZER;

static void note_stat(const struct stat* st, const char* path, const char* what) {
  pthread_mutex_lock(&g_noted_lock);
  int i = 0;
  while (i < g_nnoted && !(g_noted[i].dev == st->st_dev && g_noted[i].ino == st->st_ino)) ++i;
  if (i == g_nnoted && g_nnoted < MAX_NOTED) {
    g_noted[i].dev = st->st_dev;
    g_noted[i].ino = st->st_ino;
    snprintf(g_noted[i].what, sizeof g_noted[i].what, "%s", what ? what : "an input");
    snprintf(g_noted[i].path, sizeof g_noted[i].path, "%s", path);
    ++g_nnoted;
  }
  pthread_mutex_unlock(&g_noted_lock);
}

int ht_input_note(const char* path, const char* what) {
  struct stat st;
  if (!path || stat(path, &st) != 0) return -1;
  note_stat(&st, path, what);
  return 0;
}

int ht_input_find(const char* path, char* what, size_t n) {
  struct stat st;
  if (!path || stat(path, &st) != 0) return 0;
  int found = 0;
  pthread_mutex_lock(&g_noted_lock);
  for (int i = 0; i < g_nnoted; ++i)
    if (g_noted[i].dev == st.st_dev && g_noted[i].ino == st.st_ino) {
      if (what && n) snprintf(what, n, "%s '%s'", g_noted[i].what, g_noted[i].path);
      found = 1;
      break;
    }
  pthread_mutex_unlock(&g_noted_lock);
  return found;
}

void ht_input_forget_all(void) {
  pthread_mutex_lock(&g_noted_lock);
  g_nnoted = 0;
  pthread_mutex_unlock(&g_noted_lock);
}

/*------------------------------------------------------------ reading */

static const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "a special file";
}

FILE* ht_input_open(const char* path, const char* what, long long max_bytes, char* err,
                    size_t errlen) {
  if (!what) what = "an input file";
  if (!path || !*path) {
    ht_format_error(err, errlen, "expected a file name (%s)", what);
    errno = EINVAL;
    return NULL;
  }
  /* O_NONBLOCK: opening a FIFO nobody writes returns at once instead of
   * blocking; the file is refused below anyway. */
  const int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    ht_format_error(err, errlen, "%s: cannot open: %s", path, strerror(errno));
    return NULL;
  }
  struct stat st;
  if (fstat(fd, &st) != 0) {
    const int e = errno;
    close(fd);
    ht_format_error(err, errlen, "%s: cannot open: %s", path, strerror(e));
    errno = e;
    return NULL;
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    ht_format_error(err, errlen, "%s: is %s: expected a regular file (%s)", path,
                    kind_of(st.st_mode), what);
    errno = EINVAL;
    return NULL;
  }
  if (max_bytes > 0 && (long long)st.st_size > max_bytes) {
    close(fd);
    ht_format_error(err, errlen, "%s: %lld bytes: expected at most %lld (%s)", path,
                    (long long)st.st_size, max_bytes, what);
    errno = EFBIG;
    return NULL;
  }
  const int fl = fcntl(fd, F_GETFL);
  if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
  FILE* f = fdopen(fd, "r");
  if (!f) {
    const int e = errno;
    close(fd);
    ht_format_error(err, errlen, "%s: cannot open: %s", path, strerror(e));
    errno = e;
    return NULL;
  }
  note_stat(&st, path, what);
  return f;
}

/* Line and column (1-based) of byte i of buf. */
static void line_col(const char* buf, size_t i, long* line, long* col) {
  long l = 1;
  size_t start = 0;
  for (size_t k = 0; k < i; ++k)
    if (buf[k] == '\n') {
      ++l;
      start = k + 1;
    }
  *line = l;
  *col = (long)(i - start) + 1;
}

int ht_input_read(const char* path, const char* what, long long max_bytes, char** buf,
                  size_t* len, char* err, size_t errlen) {
  *buf = NULL;
  *len = 0;
  FILE* f = ht_input_open(path, what, max_bytes, err, errlen);
  if (!f) return errno == ENOMEM ? HT_ENOMEM : HT_EFILE;
  struct stat st;
  size_t cap = 0;
  if (fstat(fileno(f), &st) == 0 && st.st_size > 0) cap = (size_t)st.st_size;
  /* the file may grow while it is read: never past the limit */
  const size_t limit = max_bytes > 0 ? (size_t)max_bytes : (size_t)-2;
  size_t n = 0;
  char* b = malloc(cap + 1 > 4096 ? cap + 1 : 4096);
  cap = cap + 1 > 4096 ? cap + 1 : 4096;
  int rc = b ? HT_OK : HT_ENOMEM;
  while (rc == HT_OK) {
    if (n + 1 >= cap) {
      if (cap - 1 >= limit) {
        rc = HT_EFILE;
        ht_format_error(err, errlen, "%s: more than %lld bytes: expected at most that (%s)", path,
                        max_bytes, what);
        break;
      }
      size_t nc = cap * 2;
      if (nc - 1 > limit) nc = limit + 1;
      char* nb = realloc(b, nc);
      if (!nb) {
        rc = HT_ENOMEM;
        break;
      }
      b = nb;
      cap = nc;
    }
    const size_t got = fread(b + n, 1, cap - 1 - n, f);
    n += got;
    if (got == 0) {
      if (ferror(f)) {
        rc = HT_EFILE;
        ht_format_error(err, errlen, "%s: cannot read: %s", path, strerror(errno));
      }
      break;
    }
  }
  fclose(f);
  if (rc == HT_ENOMEM) ht_format_error(err, errlen, "%s: out of memory", path);
  if (rc == HT_OK) {
    const char* z = memchr(b, '\0', n);
    if (z) {
      long line, col;
      line_col(b, (size_t)(z - b), &line, &col);
      ht_format_error(err, errlen, "%s:%ld: column %ld: a NUL byte: expected text (%s)", path, line,
                      col, what ? what : "an input file");
      rc = HT_EPARSE;
    }
  }
  if (rc != HT_OK) {
    free(b);
    return rc;
  }
  b[n] = '\0';
  *buf = b;
  *len = n;
  return HT_OK;
}

ssize_t ht_input_getline(FILE* f, const char* path, char** line, size_t* cap, long* lineno,
                         char* err, size_t errlen) {
  errno = 0;
  const ssize_t n = getline(line, cap, f);
  if (n < 0) {
    if (ferror(f)) {
      ht_format_error(err, errlen, "%s: cannot read: %s", path, strerror(errno ? errno : EIO));
      return -1;
    }
    return 0;
  }
  ++*lineno;
  const char* z = memchr(*line, '\0', (size_t)n);
  if (z) {
    ht_format_error(err, errlen, "%s:%ld: column %ld: a NUL byte: expected text", path, *lineno,
                    (long)(z - *line) + 1);
    return -1;
  }
  if (n > HT_INPUT_MAX_LINE) {
    ht_format_error(err, errlen, "%s:%ld: a line of %ld bytes: expected at most %ld", path,
                    *lineno, (long)n, HT_INPUT_MAX_LINE);
    return -1;
  }
  return n;
}

/*------------------------------------------------------------ writing */

int ht_output_resolve(const char* path, int allow_stream, char* target, size_t n, int* stream,
                      char* err, size_t errlen) {
  if (stream) *stream = 0;
  if (!path || !*path || !target || n == 0) {
    ht_format_error(err, errlen, "output file: expected a file name");
    return HT_EINVAL;
  }
  if (strlen(path) >= n) {
    ht_format_error(err, errlen, "output file '%s': path too long", path);
    return HT_EINVAL;
  }
  struct stat st;
  if (stat(path, &st) == 0) { /* follows symlinks */
    if (S_ISDIR(st.st_mode)) {
      ht_format_error(err, errlen, "output file '%s' is a directory: expected a file name", path);
      return HT_EINVAL;
    }
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      if (!allow_stream) {
        ht_format_error(err, errlen, "output file '%s' is a %s: expected a regular file", path,
                        S_ISCHR(st.st_mode) ? "character device" : "FIFO");
        return HT_EINVAL;
      }
      snprintf(target, n, "%s", path);
      if (stream) *stream = 1;
      return HT_OK;
    }
    if (!S_ISREG(st.st_mode)) {
      ht_format_error(err, errlen, "output file '%s' is a %s: expected a regular file", path,
                      S_ISBLK(st.st_mode) ? "block device" : S_ISSOCK(st.st_mode) ? "socket"
                                                                                 : "special file");
      return HT_EINVAL;
    }
    struct stat lst;
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
      /* a symlink to a regular file: the file it points at is replaced, the
       * link stays */
      char real[PATH_MAX];
      if (!realpath(path, real) || strlen(real) >= n) {
        ht_format_error(err, errlen, "output file '%s': cannot resolve the symlink: %s", path,
                        strerror(errno ? errno : ENAMETOOLONG));
        return HT_EINVAL;
      }
      snprintf(target, n, "%s", real);
    } else {
      snprintf(target, n, "%s", path);
    }
  } else if (errno == ENOENT) {
    struct stat lst;
    if (lstat(path, &lst) == 0) {
      ht_format_error(err, errlen,
                      "output file '%s' is a symlink to a missing file: expected a file name or a "
                      "link to an existing file",
                      path);
      return HT_EINVAL;
    }
    snprintf(target, n, "%s", path);
  } else {
    ht_format_error(err, errlen, "output file '%s': %s", path, strerror(errno));
    return HT_EINVAL;
  }
  /* a regular file, new or replaced: not an input of this run */
  char input[700];
  if (ht_input_find(target, input, sizeof input)) {
    ht_format_error(err, errlen, "output file '%s' is %s read by this run: expected another name",
                    path, input);
    return HT_EINVAL;
  }
  /* its directory must take a new file */
  char dir[PATH_MAX];
  const char* slash = strrchr(target, '/');
  if (!slash)
    snprintf(dir, sizeof dir, ".");
  else
    snprintf(dir, sizeof dir, "%.*s", (int)(slash == target ? 1 : slash - target), target);
  if (access(dir, W_OK | X_OK) != 0) {
    ht_format_error(err, errlen, "cannot create '%s': %s: %s", path, dir, strerror(errno));
    return HT_EFILE;
  }
  return HT_OK;
}



int ht_path_has_ext(const char* path, const char* exts) {
  if (!path) return 0;
  if (!exts) return 1;
  const char* slash = strrchr(path, '/');
  const char* base = slash ? slash + 1 : path;
  const size_t bl = strlen(base);
  for (const char* a = exts; *a;) {
    while (*a == ' ') ++a;
    const char* e = strchr(a, ' ');
    const size_t al = e ? (size_t)(e - a) : strlen(a);
    if (al && bl > al + 1 && base[bl - al - 1] == '.' && strncasecmp(base + bl - al, a, al) == 0)
      return 1;
    a += al;
  }
  return 0;
}

/* Removes target.tmp.PID.XXXXXX files whose PID no longer runs. */
static void remove_stale(const char* target) {
  char dir[PATH_MAX];
  const char* slash = strrchr(target, '/');
  const char* base = slash ? slash + 1 : target;
  if (!slash)
    snprintf(dir, sizeof dir, ".");
  else
    snprintf(dir, sizeof dir, "%.*s", (int)(slash == target ? 1 : slash - target), target);
  char prefix[NAME_MAX + 16];
  if (snprintf(prefix, sizeof prefix, "%s.tmp.", base) >= (int)sizeof prefix) return;
  const size_t pl = strlen(prefix);
  DIR* d = opendir(dir);
  if (!d) return;
  struct dirent* e;
  while ((e = readdir(d))) {
    if (strncmp(e->d_name, prefix, pl) != 0) continue;
    const char* p = e->d_name + pl;
    char* end = NULL;
    errno = 0;
    const long pid = strtol(p, &end, 10);
    if (end == p || errno || pid <= 0 || pid > INT_MAX || *end != '.' || strlen(end + 1) != 6)
      continue;
    if (pid == (long)getpid()) continue;
    if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* it runs (or is not ours) */
    char full[PATH_MAX + NAME_MAX + 2];
    snprintf(full, sizeof full, "%s/%s", dir, e->d_name);
    struct stat st;
    if (lstat(full, &st) == 0 && S_ISREG(st.st_mode)) unlink(full);
  }
  closedir(d);
}

int ht_output_temp(const char* target, char* tmp, size_t n) {
  if (!target || !tmp || snprintf(tmp, n, "%s.tmp.%ld.XXXXXX", target, (long)getpid()) >= (int)n) {
    errno = ENAMETOOLONG;
    return -1;
  }
  remove_stale(target);
  return ht_file_create_temp(tmp);
}

/* ht_outfile_check's rules, with the file that is replaced in target and
 * whether it is a stream (for ht_outfile_open, which then resolves nothing
 * again). */
static int check_output(const char* path, const char* what, const char* exts, int allow_stream,
                        char* target, size_t n, int* stream, char* err, size_t errlen) {
  char e[1024];
  const int rc = ht_output_resolve(path, allow_stream, target, n, stream, e, sizeof e);
  if (rc != HT_OK) {
    if (what)
      ht_format_error(err, errlen, "%s: %s", what, e);
    else
      ht_format_error(err, errlen, "%s", e);
    return rc;
  }
  if (!what) what = "output file";
  if (!*stream && exts && !ht_path_has_ext(path, exts)) {
    char list[256];
    size_t k = 0;
    list[0] = '\0';
    for (const char* a = exts; *a && k < sizeof list - 8;) {
      while (*a == ' ') ++a;
      const char* sp = strchr(a, ' ');
      const size_t al = sp ? (size_t)(sp - a) : strlen(a);
      if (al) k += (size_t)snprintf(list + k, sizeof list - k, "%s.%.*s", k ? " or " : "", (int)al, a);
      a += al;
    }
    ht_format_error(err, errlen, "%s '%s': unknown file type: expected a name ending in %s", what,
                    path, list);
    return HT_EINVAL;
  }
  return HT_OK;
}

int ht_outfile_check(const char* path, const char* what, const char* exts, int allow_stream,
                     char* err, size_t errlen) {
  char target[4096];
  int stream = 0;
  return check_output(path, what, exts, allow_stream, target, sizeof target, &stream, err, errlen);
}

int ht_outfile_open(ht_outfile* o, const char* path, const char* what, const char* exts,
                    int flags, char* err, size_t errlen) {
  memset(o, 0, sizeof *o);
  const int rc = check_output(path, what, exts, (flags & HT_OUT_STREAM) != 0, o->path,
                              sizeof o->path, &o->stream, err, errlen);
  if (rc != HT_OK) return rc;
  if (o->stream) {
    const int fd = open(o->path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    o->f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!o->f) {
      ht_format_error(err, errlen, "cannot open '%s': %s", path, strerror(errno));
      if (fd >= 0) close(fd);
      return HT_EFILE;
    }
    return HT_OK;
  }
  if (flags & HT_OUT_IN_PLACE) {
    o->in_place = 1;
    const int fd = open(o->path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOCTTY, 0666);
    o->f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!o->f) {
      ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
      if (fd >= 0) close(fd);
      return HT_EFILE;
    }
    return HT_OK;
  }
  const int fd = ht_output_temp(o->path, o->tmp, sizeof o->tmp);
  if (fd < 0) {
    ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
    return HT_EFILE;
  }
  o->f = fdopen(fd, "w");
  if (!o->f) {
    ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
    close(fd);
    unlink(o->tmp);
    return HT_EFILE;
  }
  return HT_OK;
}

int ht_outfile_printf(ht_outfile* o, const char* fmt, ...) {
  if (!o || !o->f) return -1;
  if (o->failed) return -1;
  va_list ap;
  va_start(ap, fmt);
  const int n = vfprintf(o->f, fmt, ap);
  va_end(ap);
  if (n < 0 || ferror(o->f)) {
    o->failed = 1;
    return -1;
  }
  return 0;
}

int ht_outfile_commit(ht_outfile* o, char* err, size_t errlen) {
  if (!o || !o->f) {
    ht_format_error(err, errlen, "output file: not open");
    return HT_ESTATE;
  }
  const int flushed = fflush(o->f);
  const int e1 = errno;
  const int bad = ferror(o->f) || o->failed;
  int synced = 0;
  const int direct = o->stream || o->in_place; /* nothing to rename */
  if (!o->stream && flushed == 0 && !bad) synced = fsync(fileno(o->f));
  const int e2 = errno;
  const int closed = fclose(o->f);
  const int e3 = errno;
  o->f = NULL;
  if (flushed != 0 || bad || synced != 0 || closed != 0) {
    const int e = flushed != 0 ? e1 : synced != 0 ? e2 : closed != 0 ? e3 : EIO;
    ht_format_error(err, errlen, "writing '%s' failed: %s%s", o->path, strerror(e ? e : EIO),
                    direct ? "" : "; it is not written (an existing file is left as it was)");
    if (!direct) unlink(o->tmp);
    return HT_EIO;
  }
  if (!direct && rename(o->tmp, o->path) != 0) {
    ht_format_error(err, errlen, "cannot rename '%s' to '%s': %s", o->tmp, o->path,
                    strerror(errno));
    unlink(o->tmp);
    return HT_EIO;
  }
  return HT_OK;
}

void ht_outfile_abort(ht_outfile* o) {
  if (!o || !o->f) return;
  fclose(o->f);
  o->f = NULL;
  if (!o->stream && !o->in_place) unlink(o->tmp);
}

/*------------------------------------------------------------ names */

static int name_char_ok(unsigned char ch) {
  if ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9')) return 1;
  return ch && strchr(" _-.+:()[],=@%", ch) != NULL;
}

int ht_name_check(const char* what, const char* name, char* err, size_t errlen) {
  if (!what) what = "name";
  if (!name || !*name) {
    ht_format_error(err, errlen, "%s is empty: expected 1 to %d characters", what, HT_NAME_MAX);
    return HT_EINVAL;
  }
  const size_t n = strlen(name);
  char shown[64];
  ht_printable(shown, sizeof shown, name);
  if (n > HT_NAME_MAX) {
    ht_format_error(err, errlen, "%s '%s...' has %zu characters: expected at most %d", what, shown,
                    n, HT_NAME_MAX);
    return HT_EINVAL;
  }
  for (size_t i = 0; i < n; ++i) {
    const unsigned char ch = (unsigned char)name[i];
    if (!name_char_ok(ch)) {
      char c[16];
      if (ch >= 0x20 && ch < 0x7f)
        snprintf(c, sizeof c, "'%c'", ch);
      else
        snprintf(c, sizeof c, "byte 0x%02x", ch);
      ht_format_error(err, errlen,
                      "%s '%s': %s at character %zu: expected letters, digits, space and "
                      "_ - . + : ( ) [ ] , = @ %% only",
                      what, shown, c, i + 1);
      return HT_EINVAL;
    }
  }
  if (name[0] == ' ' || name[0] == '.' || name[0] == '-') {
    ht_format_error(err, errlen, "%s '%s' starts with '%c': expected a letter, digit or another "
                    "character first", what, shown, name[0]);
    return HT_EINVAL;
  }
  return HT_OK;
}

void ht_name_sanitize(char* name) {
  if (!name) return;
  const size_t n = strlen(name);
  for (size_t i = 0; i < n; ++i)
    if (!name_char_ok((unsigned char)name[i])) name[i] = '_';
  if (name[0] == ' ' || name[0] == '.' || name[0] == '-') name[0] = '_';
}

void ht_quote_yaml(FILE* f, const char* s) {
  fputc('"', f);
  for (const unsigned char* p = (const unsigned char*)(s ? s : ""); *p; ++p) {
    if (*p == '"' || *p == '\\')
      fprintf(f, "\\%c", *p);
    else if (*p < 0x20 || *p == 0x7f)
      fprintf(f, "\\x%02x", *p);
    else
      fputc(*p, f);
  }
  fputc('"', f);
}

void ht_quote_gnuplot(FILE* f, const char* s) {
  fputc('\'', f);
  for (const unsigned char* p = (const unsigned char*)(s ? s : ""); *p; ++p) {
    if (*p == '\'')
      fputs("''", f);
    else if (*p < 0x20 || *p == 0x7f)
      fputc(' ', f);
    else
      fputc(*p, f);
  }
  fputc('\'', f);
}

void ht_printable(char* out, size_t n, const char* s) {
  if (!out || !n) return;
  size_t k = 0;
  for (const unsigned char* p = (const unsigned char*)(s ? s : ""); *p && k + 1 < n; ++p)
    out[k++] = (*p >= 0x20 && *p < 0x7f) ? (char)*p : '?';
  out[k] = '\0';
}

/* view.c -- the view's HTTP server (libmicrohttpd, a thread per connection,
 * at most max_connections) and its collector thread.
 *
 * The collector drains the ring every 10 ms (it is the ring's one consumer)
 * into the store (store.h: the live buffer, the history, the jitter window,
 * fixed arrays written once at the start; nothing is allocated per sample).
 * Connections only read the store under the mutex; a connection's own memory
 * is one formatted chunk, so a client that stops reading holds one chunk and
 * then is closed by the connection timeout, never grows anything.  Nothing
 * here touches the control loop except through the ring and the on_action
 * callback.  The collector's and the server's threads have 256 KiB stacks:
 * under the loop's mlockall each locks that much, not the default 8 MiB.
 */
#define _GNU_SOURCE
#include "hydrotherm/hydrotherm_view.h"
#include "hydrotherm/hydrotherm_base.h" /* ht_monotonic_s */

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <microhttpd.h>
#include <netdb.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "view_page.h" /* k_view_page, k_view_page_len (generated from page.html) */

#include "store.h"

#define CHUNK 16384  /* one formatted chunk of a connection */
#define THREAD_STACK (256 * 1024) /* the collector's and the server's threads */

struct ht_view {
  ht_view_options o;
  char title[256], controller[128], params[256], source[64];
  char url[128], self[96], token[33];
  ht_view_ring* ring;
  struct MHD_Daemon* d;
  int fd;
  pthread_t collector;
  int collector_started;
  atomic_int quit;
  atomic_uint_least64_t lost;
  atomic_int clients;
  pthread_mutex_t mu;
  pthread_cond_t cv;
  ht_view_store st; /* under mu */
};

void ht_view_options_default(ht_view_options* o) {
  memset(o, 0, sizeof *o);
  o->host = "127.0.0.1";
  o->max_connections = 16;
  o->max_per_ip = 6;
  o->timeout_s = 30;
}

/* the ring's one consumer: every 10 ms it drains the ring into the store */
static void* collect(void* arg) {
  ht_view* v = arg;
  double next_live = 0, next_stats = 0;
  ht_view_sample s;
  while (!atomic_load(&v->quit)) {
    uint64_t lost = 0;
    int any = 0;
    pthread_mutex_lock(&v->mu);
    while (ht_view_ring_pop(v->ring, &s, &lost)) {
      any = 1;
      ht_view_store_take(&v->st, &s);
    }
    const double now = ht_monotonic_s();
    if (now >= next_live && ht_view_store_live(&v->st)) {
      next_live = now + 0.05;
      any = 1;
    }
    if (now >= next_stats) {
      ht_view_store_stats(&v->st);
      next_stats = now + 1.0;
    }
    if (any) pthread_cond_broadcast(&v->cv);
    pthread_mutex_unlock(&v->mu);
    if (lost) atomic_fetch_add(&v->lost, lost);
    const struct timespec ts = {0, 10 * 1000 * 1000};
    nanosleep(&ts, NULL);
  }
  return NULL;
}

/*------------------------------------------------------------------------------
 * Server-Sent Events
 *----------------------------------------------------------------------------*/
typedef struct sse {
  ht_view* v;
  int stage;          /* 0 meta, 1 history, 2 live */
  uint64_t hist_pos;  /* next history entry */
  uint64_t live_pos;  /* next live entry */
  double t_hist_end;  /* live entries after the history start here */
  double next_status;
  char buf[CHUNK];
  size_t len, off;
} sse;

static size_t put_sample(char* b, size_t n, const ht_view_sample* s) {
  const double* f = (const double*)s;
  size_t o = 0;
  for (int k = 0; k < HT_VIEW_NFIELDS && o < n; ++k) {
    const char* sep = k ? "," : "[";
    int w;
    if (!isfinite(f[k]))
      w = snprintf(b + o, n - o, "%snull", sep);
    else if (k == 0)
      w = snprintf(b + o, n - o, "%s%.6f", sep, f[k]);
    else
      w = snprintf(b + o, n - o, "%s%.6g", sep, f[k]);
    if (w < 0) return n;
    o += (size_t)w;
  }
  if (o < n) {
    int w = snprintf(b + o, n - o, "]");
    o += w > 0 ? (size_t)w : 0;
  }
  return o;
}

/* JSON string of a printable text (quotes and backslashes escaped, control
 * characters dropped) */
static size_t put_str(char* b, size_t n, const char* s) {
  size_t o = 0;
  if (n < 3) return n;
  b[o++] = '"';
  for (; s && *s && o + 3 < n; ++s) {
    const unsigned char c = (unsigned char)*s;
    if (c < 0x20) continue;
    if (c == '"' || c == '\\' || c == '<') {
      if (c == '<') {
        if (o + 7 >= n) break;
        memcpy(b + o, "\\u003c", 6);
        o += 6;
        continue;
      }
      b[o++] = '\\';
    }
    b[o++] = (char)c;
  }
  b[o++] = '"';
  b[o] = '\0';
  return o;
}

/* fills c->buf with the next chunk; 0 when there is nothing to send yet */
static void sse_fill(sse* c) {
  ht_view* v = c->v;
  char* b = c->buf;
  const size_t n = sizeof c->buf;
  size_t o = 0;
  c->off = 0;
  if (c->stage == 0) {
    o += (size_t)snprintf(b + o, n - o, "retry: 1000\nevent: meta\ndata: {\"title\":");
    o += put_str(b + o, n - o, v->title);
    o += (size_t)snprintf(b + o, n - o, ",\"controller\":");
    o += put_str(b + o, n - o, v->controller);
    o += (size_t)snprintf(b + o, n - o, ",\"params\":");
    o += put_str(b + o, n - o, v->params);
    o += (size_t)snprintf(b + o, n - o, ",\"source\":");
    o += put_str(b + o, n - o, v->source);
    o += (size_t)snprintf(b + o, n - o, ",\"control\":%s}\n\n", v->o.control ? "true" : "false");
    c->len = o;
    c->stage = 1;
    pthread_mutex_lock(&v->mu);
    c->hist_pos = v->st.hist_seq > HT_VIEW_HIST_N ? v->st.hist_seq - HT_VIEW_HIST_N : 0;
    pthread_mutex_unlock(&v->mu);
    return;
  }
  pthread_mutex_lock(&v->mu);
  if (c->stage == 1) {
    if (c->hist_pos < (v->st.hist_seq > HT_VIEW_HIST_N ? v->st.hist_seq - HT_VIEW_HIST_N : 0))
      c->hist_pos = v->st.hist_seq - HT_VIEW_HIST_N; /* overwritten while sent */
    if (c->hist_pos >= v->st.hist_seq) {
      c->stage = 2;
      c->live_pos = v->st.live_seq > HT_VIEW_LIVE_N ? v->st.live_seq - HT_VIEW_LIVE_N : 0;
      /* live entries already covered by the history are skipped */
      c->t_hist_end = v->st.hist_seq ? v->st.hist[(v->st.hist_seq - 1) % HT_VIEW_HIST_N].t_s : -INFINITY;
      o += (size_t)snprintf(b + o, n - o, "event: histend\ndata: {}\n\n");
    } else {
      o += (size_t)snprintf(b + o, n - o, "event: hist\ndata: [");
      int k = 0;
      while (c->hist_pos < v->st.hist_seq && o + 600 < n) {
        if (k++) b[o++] = ',';
        o += put_sample(b + o, n - o, &v->st.hist[c->hist_pos % HT_VIEW_HIST_N]);
        ++c->hist_pos;
      }
      o += (size_t)snprintf(b + o, n - o, "]\n\n");
    }
    pthread_mutex_unlock(&v->mu);
    c->len = o;
    return;
  }
  /* live: wait up to half a second for something new */
  if (c->live_pos >= v->st.live_seq) {
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += 500 * 1000 * 1000;
    if (until.tv_nsec >= 1000000000L) {
      until.tv_sec += 1;
      until.tv_nsec -= 1000000000L;
    }
    while (c->live_pos >= v->st.live_seq && !atomic_load(&v->quit))
      if (pthread_cond_timedwait(&v->cv, &v->mu, &until) == ETIMEDOUT) break;
  }
  if (v->st.live_seq > HT_VIEW_LIVE_N && c->live_pos < v->st.live_seq - HT_VIEW_LIVE_N)
    c->live_pos = v->st.live_seq - HT_VIEW_LIVE_N;
  int k = 0;
  while (c->live_pos < v->st.live_seq && o + 700 < n) {
    const ht_view_sample* s = &v->st.live[c->live_pos % HT_VIEW_LIVE_N];
    ++c->live_pos;
    if (s->t_s <= c->t_hist_end) continue;
    o += (size_t)snprintf(b + o, n - o, "%s", k++ ? "" : "event: live\ndata: [");
    if (k > 1) b[o++] = ',';
    o += put_sample(b + o, n - o, s);
  }
  if (k) o += (size_t)snprintf(b + o, n - o, "]\n\n");
  const double now = ht_monotonic_s();
  if (now >= c->next_status) {
    c->next_status = now + 1.0;
    o += (size_t)snprintf(b + o, n - o,
                          "event: status\ndata: {\"p50_us\":%.1f,\"p99_us\":%.1f,\"lost\":%llu,"
                          "\"seen\":%llu,\"clients\":%d}\n\n",
                          v->st.p50_us, v->st.p99_us, (unsigned long long)atomic_load(&v->lost),
                          (unsigned long long)v->st.seen, atomic_load(&v->clients));
  }
  pthread_mutex_unlock(&v->mu);
  if (!o) o = (size_t)snprintf(b, n, ":\n\n"); /* keep-alive: finds a closed client */
  c->len = o;
}

static ssize_t sse_read(void* cls, uint64_t pos, char* buf, size_t max) {
  (void)pos;
  sse* c = cls;
  if (atomic_load(&c->v->quit)) return MHD_CONTENT_READER_END_OF_STREAM;
  if (c->off >= c->len) sse_fill(c);
  size_t k = c->len - c->off;
  if (k > max) k = max;
  memcpy(buf, c->buf + c->off, k);
  c->off += k;
  return (ssize_t)k;
}

static void sse_free(void* cls) {
  sse* c = cls;
  atomic_fetch_sub(&c->v->clients, 1);
  free(c);
}

/*------------------------------------------------------------------------------
 * Requests
 *----------------------------------------------------------------------------*/
static enum MHD_Result reply(struct MHD_Connection* conn, unsigned code, const char* type, const char* body) {
  struct MHD_Response* r = MHD_create_response_from_buffer(strlen(body), (void*)body, MHD_RESPMEM_MUST_COPY);
  if (!r) return MHD_NO;
  MHD_add_response_header(r, "Content-Type", type);
  MHD_add_response_header(r, "Cache-Control", "no-store");
  const enum MHD_Result ret = MHD_queue_response(conn, code, r);
  MHD_destroy_response(r);
  return ret;
}

static int g_body_marker;

static enum MHD_Result on_request(void* cls, struct MHD_Connection* conn, const char* url, const char* method,
                                  const char* version, const char* upload, size_t* upload_size, void** con_cls) {
  (void)version;
  (void)upload;
  ht_view* v = cls;
  if (!*con_cls) { /* headers only so far */
    *con_cls = &g_body_marker;
    return MHD_YES;
  }
  if (*upload_size) { /* a body: not used (the token is a header); at most 1 KiB read */
    if (*upload_size > 1024) return MHD_NO;
    *upload_size = 0;
    return MHD_YES;
  }
  const ht_view_request q = {
      .method = method,
      .url = url,
      .host = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Host"),
      .origin = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Origin"),
      .token = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "X-HT-Token"),
  };
  int act = 0;
  switch (ht_view_decide(&q, v->self, v->o.control ? v->token : NULL, &act)) {
  case HT_VIEW_REQ_PAGE: {
    struct MHD_Response* r =
        MHD_create_response_from_buffer(k_view_page_len, (void*)k_view_page, MHD_RESPMEM_PERSISTENT);
    if (!r) return MHD_NO;
    MHD_add_response_header(r, "Content-Type", "text/html; charset=utf-8");
    MHD_add_response_header(r, "Cache-Control", "no-store");
    MHD_add_response_header(r, "X-Frame-Options", "DENY");
    MHD_add_response_header(r, "Content-Security-Policy",
                            "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                            "connect-src 'self'; img-src data:; frame-ancestors 'none'");
    const enum MHD_Result ret = MHD_queue_response(conn, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
  }
  case HT_VIEW_REQ_EVENTS: {
    sse* c = calloc(1, sizeof *c);
    if (!c) return MHD_NO;
    c->v = v;
    atomic_fetch_add(&v->clients, 1);
    struct MHD_Response* r = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 4096, sse_read, c, sse_free);
    if (!r) {
      sse_free(c);
      return MHD_NO;
    }
    MHD_add_response_header(r, "Content-Type", "text/event-stream");
    MHD_add_response_header(r, "Cache-Control", "no-store");
    const enum MHD_Result ret = MHD_queue_response(conn, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
  }
  case HT_VIEW_REQ_ACTION: {
    const union MHD_ConnectionInfo* ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    char who[INET6_ADDRSTRLEN] = "?";
    if (ci && ci->client_addr) {
      if (ci->client_addr->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in*)ci->client_addr)->sin_addr, who, sizeof who);
      else if (ci->client_addr->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6*)ci->client_addr)->sin6_addr, who, sizeof who);
    }
    fprintf(stderr, "hydrotherm: view: %s requested from %s\n",
            act == HT_VIEW_ACT_SAFE ? "safe state" : "watchdog reset", who);
    if (v->o.on_action) v->o.on_action(act, v->o.user);
    return reply(conn, MHD_HTTP_OK, "application/json", "{\"ok\":true}\n");
  }
  case HT_VIEW_REQ_FORBIDDEN:
    return reply(conn, MHD_HTTP_FORBIDDEN, "text/plain", "forbidden\n");
  case HT_VIEW_REQ_BAD_METHOD:
    return reply(conn, MHD_HTTP_METHOD_NOT_ALLOWED, "text/plain", "method not allowed\n");
  case HT_VIEW_REQ_TOO_LONG:
    return reply(conn, MHD_HTTP_URI_TOO_LONG, "text/plain", "URL too long\n");
  default:
    return reply(conn, MHD_HTTP_NOT_FOUND, "text/plain", "not found\n");
  }
}

/* the listening socket, made here so that a failure says why */
static int listen_on(const char* host, int port, int allow_remote, int* fd, char* self, size_t sn, char* err,
                     size_t n) {
  struct addrinfo hints, *ai = NULL;
  memset(&hints, 0, sizeof hints);
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
  hints.ai_socktype = SOCK_STREAM;
  char ps[16];
  snprintf(ps, sizeof ps, "%d", port);
  if (port < 1 || port > 65535 || getaddrinfo(host, ps, &hints, &ai) != 0 || !ai) {
    snprintf(err, n, "view: '%s' port %d is not a numeric address and port", host, port);
    return HT_EINVAL;
  }
  int loop = 0;
  if (ai->ai_family == AF_INET)
    loop = (ntohl(((struct sockaddr_in*)ai->ai_addr)->sin_addr.s_addr) >> 24) == 127;
  else if (ai->ai_family == AF_INET6)
    loop = IN6_IS_ADDR_LOOPBACK(&((struct sockaddr_in6*)ai->ai_addr)->sin6_addr);
  if (!loop && !allow_remote) {
    snprintf(err, n, "view: %s is not a loopback address: other hosts could reach the view (give --allow-remote "
                     "to mean it)", host);
    freeaddrinfo(ai);
    return HT_EINVAL;
  }
  if (ai->ai_family == AF_INET6)
    snprintf(self, sn, "[%s]:%d", host, port);
  else
    snprintf(self, sn, "%s:%d", host, port);
  const int s = socket(ai->ai_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  if (s < 0 || setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
      bind(s, ai->ai_addr, ai->ai_addrlen) != 0 || listen(s, 16) != 0) {
    snprintf(err, n, "view: cannot listen on %s: %s%s", self, strerror(errno),
             errno == EADDRINUSE ? " (another program has this port: choose another with --view)" : "");
    if (s >= 0) close(s);
    freeaddrinfo(ai);
    return HT_EIO;
  }
  freeaddrinfo(ai);
  *fd = s;
  return HT_OK;
}

int ht_view_start(const ht_view_options* o, ht_view_ring* ring, ht_view** out, char* err, size_t n) {
  if (!o || !ring || !out) return HT_EINVAL;
  *out = NULL;
  ht_view* v = calloc(1, sizeof *v);
  if (!v) return HT_ENOMEM;
  v->o = *o;
  v->ring = ring;
  v->fd = -1;
  snprintf(v->title, sizeof v->title, "%s", o->title ? o->title : "hydrotherm");
  snprintf(v->controller, sizeof v->controller, "%s", o->controller ? o->controller : "?");
  snprintf(v->params, sizeof v->params, "%s", o->params ? o->params : "");
  snprintf(v->source, sizeof v->source, "%s", o->source ? o->source : "bench");
  const char* host = o->host ? o->host : "127.0.0.1";
  int rc = listen_on(host, o->port, o->allow_remote, &v->fd, v->self, sizeof v->self, err, n);
  if (rc) {
    free(v);
    return rc;
  }
  snprintf(v->url, sizeof v->url, "http://%s/", v->self);
  if (o->control) {
    unsigned char rnd[16];
    if (getrandom(rnd, sizeof rnd, 0) != (ssize_t)sizeof rnd) {
      snprintf(err, n, "view: no random bytes for the control token: %s", strerror(errno));
      close(v->fd);
      free(v);
      return HT_EIO;
    }
    for (int i = 0; i < 16; ++i) snprintf(v->token + 2 * i, 3, "%02x", rnd[i]);
  }
  pthread_mutex_init(&v->mu, NULL);
  pthread_condattr_t ca;
  pthread_condattr_init(&ca);
  pthread_cond_init(&v->cv, &ca);
  pthread_condattr_destroy(&ca);
  atomic_init(&v->quit, 0);
  atomic_init(&v->lost, 0);
  atomic_init(&v->clients, 0);
  ht_view_store_init(&v->st);
  pthread_attr_t ta;
  pthread_attr_init(&ta);
  pthread_attr_setstacksize(&ta, THREAD_STACK);
  const int tc = pthread_create(&v->collector, &ta, collect, v);
  pthread_attr_destroy(&ta);
  if (tc != 0) {
    snprintf(err, n, "view: cannot start the collector thread");
    close(v->fd);
    free(v);
    return HT_EIO;
  }
  v->collector_started = 1;
  const unsigned lim = (unsigned)(o->max_connections > 0 ? o->max_connections : 16);
  const unsigned per_ip = (unsigned)(o->max_per_ip > 0 ? o->max_per_ip : 6);
  const unsigned tmo = (unsigned)(o->timeout_s > 0 ? o->timeout_s : 30);
  v->d = MHD_start_daemon(MHD_USE_THREAD_PER_CONNECTION | MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_ITC, 0,
                          NULL, NULL, on_request, v, MHD_OPTION_LISTEN_SOCKET, v->fd,
                          MHD_OPTION_CONNECTION_LIMIT, lim, MHD_OPTION_PER_IP_CONNECTION_LIMIT, per_ip,
                          MHD_OPTION_CONNECTION_TIMEOUT, tmo, MHD_OPTION_CONNECTION_MEMORY_LIMIT,
                          (size_t)32768, MHD_OPTION_THREAD_STACK_SIZE, (size_t)THREAD_STACK, MHD_OPTION_END);
  if (v->d) v->fd = -1; /* the daemon closes its listening socket when it stops */
  if (!v->d) {
    snprintf(err, n, "view: libmicrohttpd could not start on %s", v->self);
    ht_view_stop(&v);
    return HT_EIO;
  }
  *out = v;
  return HT_OK;
}

const char* ht_view_url(const ht_view* v) { return v ? v->url : ""; }
const char* ht_view_token(const ht_view* v) { return v ? v->token : ""; }
uint64_t ht_view_lost(const ht_view* v) { return v ? atomic_load(&((ht_view*)v)->lost) : 0; }

void ht_view_stop(ht_view** pv) {
  if (!pv || !*pv) return;
  ht_view* v = *pv;
  atomic_store(&v->quit, 1);
  pthread_mutex_lock(&v->mu);
  pthread_cond_broadcast(&v->cv);
  pthread_mutex_unlock(&v->mu);
  if (v->d) MHD_stop_daemon(v->d);
  if (v->fd >= 0) close(v->fd);
  if (v->collector_started) pthread_join(v->collector, NULL);
  pthread_cond_destroy(&v->cv);
  pthread_mutex_destroy(&v->mu);
  free(v);
  *pv = NULL;
}

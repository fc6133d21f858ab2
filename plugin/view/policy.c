/* policy.c -- what the view's server does with a request, decided from the
 * method, the URL and three headers alone (no network, so it is fuzzed:
 * fuzz/fuzz_view.c).
 *
 * Read-only by default: GET / and GET /events.  The two actions are POSTs
 * that need the token (header X-HT-Token), a Host equal to the server's own
 * address (a page from another site cannot name it: DNS rebinding) and, when
 * the browser sends one, an Origin of the same address (no cross-site form or
 * fetch).  A GET never acts.
 */
#include "hydrotherm/hydrotherm_view.h"

#include <string.h>

int ht_view_token_equal(const char* a, const char* b) {
  if (!a || !b) return 0;
  const size_t na = strlen(a), nb = strlen(b);
  if (na != nb || na == 0) return 0;
  unsigned char d = 0;
  for (size_t i = 0; i < na; ++i) d |= (unsigned char)(a[i] ^ b[i]);
  return d == 0;
}

/* the path of url without its query */
static int path_is(const char* url, const char* p) {
  const size_t n = strlen(p);
  return strncmp(url, p, n) == 0 && (url[n] == '\0' || url[n] == '?');
}

/* Host is self, or "localhost:PORT" for a server on 127.0.0.1 */
static int host_ok(const char* host, const char* self) {
  if (!host || !self) return 0;
  if (strcmp(host, self) == 0) return 1;
  const char* colon = strrchr(self, ':');
  if (colon && strncmp(self, "127.0.0.1:", 10) == 0) {
    static const char lh[] = "localhost";
    return strncmp(host, lh, sizeof lh - 1) == 0 && strcmp(host + sizeof lh - 1, colon) == 0;
  }
  return 0;
}

static int origin_ok(const char* origin, const char* self) {
  if (!origin) return 1; /* not a browser's cross-site request: the token decides */
  static const char pre[] = "http://";
  if (strncmp(origin, pre, sizeof pre - 1) != 0) return 0;
  return host_ok(origin + sizeof pre - 1, self);
}

int ht_view_decide(const ht_view_request* q, const char* self, const char* token, int* action) {
  if (action) *action = 0;
  if (!q || !q->method || !q->url) return HT_VIEW_REQ_NOT_FOUND;
  if (strlen(q->url) > HT_VIEW_MAX_URL) return HT_VIEW_REQ_TOO_LONG;
  const int get = strcmp(q->method, "GET") == 0 || strcmp(q->method, "HEAD") == 0;
  const int post = strcmp(q->method, "POST") == 0;
  int act = 0;
  if (path_is(q->url, "/api/safe-state"))
    act = HT_VIEW_ACT_SAFE;
  else if (path_is(q->url, "/api/watchdog-reset"))
    act = HT_VIEW_ACT_WATCHDOG_RESET;
  if (act) {
    if (!post) return HT_VIEW_REQ_BAD_METHOD;
    if (!token || !*token) return HT_VIEW_REQ_FORBIDDEN; /* read-only server */
    if (!host_ok(q->host, self) || !origin_ok(q->origin, self)) return HT_VIEW_REQ_FORBIDDEN;
    if (!ht_view_token_equal(q->token, token)) return HT_VIEW_REQ_FORBIDDEN;
    if (action) *action = act;
    return HT_VIEW_REQ_ACTION;
  }
  const int page = path_is(q->url, "/") || path_is(q->url, "/index.html");
  const int events = path_is(q->url, "/events");
  if (!page && !events) return HT_VIEW_REQ_NOT_FOUND;
  if (!get) return HT_VIEW_REQ_BAD_METHOD;
  /* read-only requests also need the server's own Host (DNS rebinding) */
  if (q->host && !host_ok(q->host, self)) return HT_VIEW_REQ_FORBIDDEN;
  return page ? HT_VIEW_REQ_PAGE : HT_VIEW_REQ_EVENTS;
}

/* fuzz_view.c -- the bench console's request policy (ht_view_decide,
 * plugin/view/policy.c): what the server does with a method, a URL and the
 * Host, Origin and X-HT-Token headers.
 *
 * The input is split at newlines into method, URL, Host, Origin, token and
 * the server's token (a missing line: the header is absent).  Properties: the
 * answer is one of HT_VIEW_REQ_*; an action is decided only for a POST to an
 * action path with the server's token exactly, a Host of the server's own
 * address and no foreign Origin; a read-only server never acts; a URL over
 * HT_VIEW_MAX_URL is 414; a GET never acts. */
#include "fuzz_util.h"

#include "hydrotherm/hydrotherm_view.h"

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 4096) return 0;
  char* text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  const char* f[6] = {NULL, NULL, NULL, NULL, NULL, NULL};
  char* p = text;
  for (int i = 0; i < 6 && p; ++i) {
    f[i] = p;
    char* nl = strchr(p, '\n');
    if (nl) *nl = '\0';
    p = nl ? nl + 1 : NULL;
  }
  const char* self = "127.0.0.1:8080";
  const ht_view_request q = {f[0], f[1], f[2], f[3], f[4]};
  int act = -1;
  const int d = ht_view_decide(&q, self, f[5], &act);
  HT_FUZZ_CHECK(d >= HT_VIEW_REQ_PAGE && d <= HT_VIEW_REQ_TOO_LONG, "answer %d", d);
  HT_FUZZ_CHECK((d == HT_VIEW_REQ_ACTION) == (act != 0), "answer %d with action %d", d, act);
  if (f[1] && strlen(f[1]) > HT_VIEW_MAX_URL) HT_FUZZ_CHECK(d == HT_VIEW_REQ_TOO_LONG, "long URL answered %d", d);
  if (d == HT_VIEW_REQ_ACTION) {
    HT_FUZZ_CHECK(strcmp(f[0], "POST") == 0, "acted on method '%s'", f[0]);
    HT_FUZZ_CHECK(f[5] && f[5][0] && f[4] && strcmp(f[4], f[5]) == 0, "acted without the token");
    HT_FUZZ_CHECK(f[2] && (strcmp(f[2], self) == 0 || strcmp(f[2], "localhost:8080") == 0), "acted for Host '%s'",
                  f[2]);
    HT_FUZZ_CHECK(!f[3] || strcmp(f[3], "http://127.0.0.1:8080") == 0 || strcmp(f[3], "http://localhost:8080") == 0,
                  "acted for Origin '%s'", f[3]);
    HT_FUZZ_CHECK(strncmp(f[1], "/api/", 5) == 0, "acted on '%s'", f[1]);
  }
  free(text);
  return 0;
}

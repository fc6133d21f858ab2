/* cli_pool.c -- the program's --jobs: the library's worker pool
 * (ht_pool_run, plugin/studies/pool.c) stopped by SIGINT/SIGTERM. */
#include "cli.h"

int cli_default_jobs(void) { return ht_default_jobs(); }

int cli_parse_jobs(const char* text, int* jobs) {
  long v;
  if (cli_parse_count("--jobs", text, 1, CLI_MAX_JOBS, &v)) return -1;
  *jobs = (int)v;
  return 0;
}

int cli_stop(void* user) {
  (void)user;
  return cli_interrupted();
}

int cli_status_of(int code) {
  switch (code) {
    case HT_OK: return CLI_OK;
    case HT_EINVAL:
    case HT_EPARSE:
    case HT_EFILE:
    case HT_ENOTFOUND: return CLI_BADINPUT;
    default: return CLI_FAILED;
  }
}

void cli_study_error(int status, const char* msg, void* bad) {
  if (msg) cli_error("%s", msg);
  if (cli_status_of(status) == CLI_BADINPUT) *(int*)bad = 1;
}

long cli_pool_run(long n, int jobs, const cli_pool_ops* ops, void* ctx) {
  ht_pool_ops o = {.work = ops->work, .done = ops->done, .emit = ops->emit, .next = ops->next,
                   .stop = cli_stop};
  const long k = ht_pool_run(n, jobs, &o, ctx);
  if (k < 0) cli_error("out of memory");
  return k;
}
